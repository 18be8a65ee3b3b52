//! A bare stepping loop for profilers (`valgrind --tool=callgrind`, `perf record`): random
//! actions, reset on episode end, an observation every step — what `bench env` times.
//!
//! `cargo run --release -p fnav-world --example step_loop -- 1000000`

use fnav_world::{Action, Env, make};

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut env = Env::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
    let mut seed = 100_000;
    env.reset(seed);
    let mut obs = [0u8; 147];
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let mut sum = 0u64;
    for _ in 0..steps {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        if env.step(Action::ALL[(x % 7) as usize]).done() {
            seed += 1;
            env.reset(seed);
        }
        env.observe(&mut obs);
        sum = sum.wrapping_add(obs[(x % 147) as usize] as u64);
    }
    println!("{steps} steps, checksum {sum}");
}
