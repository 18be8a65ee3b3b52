//! A proven lower bound on the steps of *any* explorer on a perfect maze, with the map known
//! ([`tree_cover_bound`], tested against the exhaustive optimum on small trees), against
//! nearest-frontier's steps on the same seeds: how far below nearest-frontier full coverage
//! can be there at all.
//!
//! Prints, per seed and in the mean, nearest-frontier's steps, the bound, and their ratio.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example maze_bound -- FrontierNav-Maze-63x63-v0 30 100000
//! # ENV EPISODES FIRST_SEED; on-change, budget 200000
//! ```

use fnav_mapping::{Replan, TourPlanner, tree_cover_bound};
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig};
use rayon::prelude::*;

mod common;
use common::number;

/// One seed: nearest-frontier's steps, the bound, and how many cells' `p(c)` is a common
/// ancestor outside `V(c)` (MiniGrid's view leaks diagonally past wall corners, so a cell can
/// be seen from another corridor).
struct Bound {
    seed: u64,
    nf: u32,
    bound: u32,
    outside: usize,
}

fn bound(cfg: &FrontierTaskConfig, seed: u64) -> Result<Bound, String> {
    let mut t = FrontierTask::new(cfg.clone()).map_err(|e| e.to_string())?;
    t.reset(seed);
    let env = t.executor().env();
    let start = env.agent_pos();
    let mut planner = TourPlanner::new(cfg.view_size);
    planner.load(env.grid(), env.see_through_walls(), start);
    let b = tree_cover_bound(&planner, start).ok_or_else(|| {
        format!("seed {seed}: the reachable cells are not a tree (a braided maze?)")
    })?;
    let mut nf = t.clone();
    while !nf.done() {
        nf.step(0).map_err(|e| e.to_string())?;
    }
    if !nf.covered() {
        return Err(format!(
            "seed {seed}: nearest-frontier did not cover the maze"
        ));
    }
    Ok(Bound {
        seed,
        nf: nf.steps(),
        bound: b.steps,
        outside: b.seen_from_beyond,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: maze_bound ENV EPISODES FIRST_SEED");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str| -> u64 { number(&args, i, what) };
    let (n, first) = (num(2, "EPISODES"), num(3, "FIRST_SEED"));
    let cfg = FrontierTaskConfig {
        env: args[1].clone(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        ..Default::default()
    };
    let runs: Result<Vec<Bound>, String> = (0..n)
        .into_par_iter()
        .map(|i| bound(&cfg, first + i))
        .collect();
    let runs = runs.unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    for b in &runs {
        println!(
            "seed {}: nearest-frontier {} steps, bound {} steps ({:.3}), {} cells seen from \
             beyond their common ancestor",
            b.seed,
            b.nf,
            b.bound,
            b.bound as f64 / b.nf as f64,
            b.outside
        );
    }
    let mean = |f: &dyn Fn(&Bound) -> u32| {
        runs.iter().map(|b| f(b) as f64).sum::<f64>() / runs.len().max(1) as f64
    };
    let (nf, lb) = (mean(&|b| b.nf), mean(&|b| b.bound));
    println!(
        "{{\"env\": \"{}\", \"episodes\": {n}, \"first_seed\": {first}, \"nearest_frontier\": \
         {nf:.1}, \"bound\": {lb:.1}, \"ratio\": {:.4}, \"cells_seen_from_beyond\": {}}}",
        args[1],
        lb / nf,
        runs.iter().map(|b| b.outside).sum::<usize>()
    );
}
