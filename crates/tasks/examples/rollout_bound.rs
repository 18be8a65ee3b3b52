//! The privileged one-step lookahead over nearest-frontier: at every decision each of the
//! `K` cheapest candidates is tried on a copy of the task (the true world), nearest-frontier
//! finishes the episode, and the candidate with the fewest total steps is taken. It is not a
//! possible policy (it sees the world through its rollouts); it bounds what one step of policy
//! improvement over nearest-frontier (the improvement stage of `train frontier`) could gain
//! with a perfect cost-to-go estimate, and it is a second full-knowledge yardstick beside the
//! oracle's tour planner.
//!
//!
//! With `HORIZON` > 0 each rollout stops after `HORIZON` low-level steps, and its label is
//! the steps taken plus `alpha` times the reachable cells still unseen, where `alpha` is
//! nearest-frontier's own steps per reachable cell on that map (privileged, constant per
//! episode). That is a truncated rollout with a crude estimate of the rest: whether a label
//! that does not run to the end of a long episode (and so does not carry its chaos) still
//! carries the improvement.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example rollout_bound -- MiniGrid-FourRooms-v0 100 8
//! # ENV EPISODES K [FIRST_SEED=100000] [HORIZON=0: to the end]; on-change, budget 200000
//! ```

use fnav_mapping::Replan;
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, returns_to_go};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: rollout_bound ENV EPISODES K [FIRST_SEED] [HORIZON]");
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
    let horizon = args.get(5).map_or(0, |s| parse(s, "HORIZON")) as u32;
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
            let reachable = nf.executor().coverage().reachable_cells().max(1) as f64;
            let alpha = nf.steps() as f64 / reachable;
            let mut labels = Vec::new();
            while !t.done() {
                if horizon == 0 {
                    returns_to_go(&t, k_max, &mut |_| 0, &mut scratch, &mut q);
                    labels.clear();
                    labels.extend(q.iter().map(|&x| x as f64));
                } else {
                    truncated(&t, k_max, horizon, alpha, &mut labels);
                }
                let best = (0..labels.len())
                    .min_by(|&a, &b| labels[a].total_cmp(&labels[b]).then(a.cmp(&b)))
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
         \"horizon\": {horizon}, \"covered\": {}, \"nearest_frontier\": {nf:.1}, \"lookahead\": {la:.1}, \
         \"ratio\": {:.4}, \"seconds\": {:.1}}}",
        args[1],
        runs.iter().filter(|r| r.2).count(),
        la / nf,
        t0.elapsed().as_secs_f64()
    );
}

/// The truncated labels of the module docs: each candidate `k` (of the first `k_max`) is
/// picked on a copy, nearest-frontier continues for `horizon` low-level steps, and the label
/// is the steps taken plus `alpha` per reachable cell left unseen.
fn truncated(task: &FrontierTask, k_max: usize, horizon: u32, alpha: f64, out: &mut Vec<f64>) {
    out.clear();
    let now = task.steps();
    for k in 0..task.count().min(k_max) {
        let mut copy = task.clone();
        let mut pick = k;
        while !copy.done() && copy.steps() - now < horizon {
            copy.step(pick)
                .expect("a candidate of the current decision");
            pick = 0;
        }
        let c = copy.executor().coverage();
        let unseen = (c.reachable_cells() - c.seen_cells()) as f64;
        out.push((copy.steps() - now) as f64 + alpha * unseen);
    }
}
