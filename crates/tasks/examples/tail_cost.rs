//! Times the oracle tail ([`OracleTail::cost`], one full-knowledge tour plan) at every
//! `EVERY`-th decision of nearest-frontier episodes, single thread, against the same tail with
//! the plain planner ([`OracleTail::plain`]: no caches) on the same states, and checks that
//! both give the same cost. Prints each episode's tails and the mean time per plan of each.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example tail_cost -- FrontierNav-Floorplan-64x64-v0 2 10
//! # ENV EPISODES EVERY [FIRST_SEED=90000]
//! ```

use fnav_mapping::Replan;
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, OracleTail};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: tail_cost ENV EPISODES EVERY [FIRST_SEED]");
        std::process::exit(2);
    }
    let n: u64 = args[2].parse().expect("EPISODES");
    let every: u32 = args[3].parse().expect("EVERY");
    let first: u64 = args
        .get(4)
        .map_or(90000, |s| s.parse().expect("FIRST_SEED"));
    let cfg = FrontierTaskConfig {
        env: args[1].clone(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        ..Default::default()
    };
    let (mut plans, mut secs, mut plain_secs, mut sum) = (0u64, 0f64, 0f64, 0u64);
    for i in 0..n {
        let mut t = FrontierTask::new(cfg.clone()).unwrap_or_else(|e| {
            eprintln!("{}: {e}", args[1]);
            std::process::exit(2)
        });
        t.reset(first + i);
        let mut o = OracleTail::new(&t);
        let mut p = OracleTail::plain(&t);
        let mut tails = Vec::new();
        while !t.done() {
            if t.decisions().is_multiple_of(every) {
                let t0 = std::time::Instant::now();
                let c = o.cost(&t);
                secs += t0.elapsed().as_secs_f64();
                let t0 = std::time::Instant::now();
                let want = p.cost(&t);
                plain_secs += t0.elapsed().as_secs_f64();
                assert_eq!(c, want, "seed {}: the caches changed the tour", first + i);
                plans += 1;
                sum += c as u64;
                tails.push(c);
            }
            t.step(0).expect("a candidate");
        }
        println!("seed {} steps {} tails {:?}", first + i, t.steps(), tails);
    }
    let n = plans.max(1) as f64;
    println!(
        "{plans} plans, {:.4} s each, plain planner {:.4} s ({:.1}x), tail sum {sum}",
        secs / n,
        plain_secs / n,
        plain_secs / secs
    );
}
