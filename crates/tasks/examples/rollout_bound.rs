//! The privileged one-step lookahead over nearest-frontier: at every decision each of the
//! `K` cheapest candidates is tried on a copy of the task (the true world), nearest-frontier
//! finishes the episode, and the candidate with the fewest total steps is taken. It is not a
//! possible policy (it sees the world through its rollouts); it bounds what one step of policy
//! improvement over nearest-frontier (the improvement stage of `train frontier`) could gain
//! with a perfect cost-to-go estimate, and it is a second full-knowledge yardstick beside the
//! oracle's tour planner.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example rollout_bound -- MiniGrid-FourRooms-v0 100 8
//! # ENV EPISODES K [FIRST_SEED=100000]; on-change, budget 200000
//! ```

use fnav_mapping::Replan;
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, returns_to_go};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: rollout_bound ENV EPISODES K [FIRST_SEED]");
        std::process::exit(2);
    }
    let parse = |s: &str, what: &str| -> u64 {
        s.parse().unwrap_or_else(|_| {
            eprintln!("{what} = {s:?} is not a number");
            std::process::exit(2)
        })
    };
    let (n, k_max) = (parse(&args[2], "EPISODES"), parse(&args[3], "K") as usize);
    let first = args.get(4).map_or(100_000, |s| parse(s, "FIRST_SEED"));
    let cfg = FrontierTaskConfig {
        env: args[1].clone(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        ..Default::default()
    };
    if let Err(e) = FrontierTask::new(cfg.clone()) {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2);
    }
    let t0 = std::time::Instant::now();
    let runs: Vec<(u32, u32, bool)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(first + i);
            let mut nf = t.clone();
            while !nf.done() {
                nf.step(0).expect("a candidate");
            }
            let (mut scratch, mut q) = (None, Vec::new());
            while !t.done() {
                returns_to_go(&t, k_max, &mut |_| 0, &mut scratch, &mut q);
                let best = (0..q.len())
                    .min_by_key(|&k| (q[k], k))
                    .expect("a candidate");
                t.step(best).expect("a candidate");
            }
            (nf.steps(), t.steps(), nf.covered() && t.covered())
        })
        .collect();
    let mean = |f: &dyn Fn(&(u32, u32, bool)) -> u32| {
        runs.iter().map(|r| f(r) as f64).sum::<f64>() / runs.len().max(1) as f64
    };
    let (nf, la) = (mean(&|r| r.0), mean(&|r| r.1));
    println!(
        "{{\"env\": \"{}\", \"episodes\": {n}, \"first_seed\": {first}, \"k\": {k_max}, \
         \"covered\": {}, \"nearest_frontier\": {nf:.1}, \"lookahead\": {la:.1}, \
         \"ratio\": {:.4}, \"seconds\": {:.1}}}",
        args[1],
        runs.iter().filter(|r| r.2).count(),
        la / nf,
        t0.elapsed().as_secs_f64()
    );
}
