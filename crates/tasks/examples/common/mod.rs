//! Pieces the diagnostics (`label_noise`, `label_bias`, `rollout_bound`, `value_tail`,
//! `maze_bound`) share; each uses part of them.
#![allow(dead_code)]

use fnav_mapping::Replan;
use fnav_tasks::frontier_task::{
    FrontierTask, FrontierTaskConfig, mean_returns_to_go, randomised_expert,
};

/// Argument `i` of `args` as a `T`; one that does not parse is an error naming `what`, exit 2.
pub fn number<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> T {
    args[i].parse().unwrap_or_else(|_| {
        eprintln!("{what} = {:?} is not a number", args[i]);
        std::process::exit(2)
    })
}

/// The diagnostics' task on `env`: on-change, budget 200000, default candidates. An env that
/// cannot be built is an error naming it, exit 2.
pub fn diagnostic_config(env: &str) -> FrontierTaskConfig {
    let cfg = FrontierTaskConfig {
        env: env.to_string(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        ..Default::default()
    };
    if let Err(e) = FrontierTask::new(cfg.clone()) {
        eprintln!("{env}: {e}");
        std::process::exit(2);
    }
    cfg
}

/// The randomised nearest-frontier of the label diagnostics ([`randomised_expert`]), rollout
/// `s` at decision `d` of episode `seed` drawing from a stream of its own.
pub fn randomised_base(
    seed: u64,
    d: u32,
    s: usize,
    eps: f64,
) -> impl FnMut(&FrontierTask) -> usize {
    randomised_expert(seed << 24 ^ (d as u64) << 8 ^ s as u64, eps)
}

/// Each of the first `k_max` candidates' mean cost-to-go over `s_n` rollouts that
/// [`randomised_base`] finishes (`label_bias`'s reference; [`mean_returns_to_go`]).
pub fn randomised_mean(
    t: &FrontierTask,
    k_max: usize,
    s_n: usize,
    eps: f64,
    seed: u64,
    scratch: &mut Option<FrontierTask>,
    q: &mut Vec<u32>,
) -> Vec<f64> {
    let d = t.decisions() as u64;
    let mut mean = Vec::new();
    mean_returns_to_go(
        t,
        k_max,
        s_n,
        eps,
        |s| seed << 24 ^ d << 8 ^ s as u64,
        scratch,
        q,
        &mut mean,
    );
    mean
}

/// Pearson correlation of `a` and `b`.
pub fn corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Nearest-frontier's steps to finish `t`'s episode from where it is (on a copy).
pub fn nearest_frontier_steps(t: &FrontierTask) -> u32 {
    let mut nf = t.clone();
    while !nf.done() {
        nf.step(0).expect("a candidate");
    }
    nf.steps()
}
