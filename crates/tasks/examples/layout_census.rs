//! How many distinct map structures an env's seeds hold, and how many are held out of training
//! (`crates/tasks/src/seeds.rs`): `cargo run --release -p fnav-tasks --example layout_census --
//! MiniGrid-FourRooms-v0 90000`.

use std::collections::HashSet;

use fnav_tasks::seeds::HELD_OUT_EVERY;

fn main() {
    let mut args = std::env::args().skip(1);
    let id = args
        .next()
        .unwrap_or_else(|| "MiniGrid-FourRooms-v0".into());
    let n: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(90_000);
    let layout = match fnav_world::make(&id) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{id}: {e}");
            std::process::exit(2);
        }
    };
    let mut env = fnav_world::Env::new(layout, 7).expect("a registered layout builds");
    let (mut all, mut held) = (HashSet::new(), HashSet::new());
    let mut held_seeds = 0u64;
    for s in 0..n {
        env.reset(s);
        let h = env.grid().structure_hash();
        all.insert(h);
        if h.is_multiple_of(HELD_OUT_EVERY) {
            held.insert(h);
            held_seeds += 1;
        }
    }
    println!(
        "{id}: seeds 0..{n} hold {} distinct structures; {} of them held out ({:.1}%), on {} \
         seeds ({:.1}%), which training and validation skip",
        all.len(),
        held.len(),
        100.0 * held.len() as f64 / all.len() as f64,
        held_seeds,
        100.0 * held_seeds as f64 / n as f64
    );
}
