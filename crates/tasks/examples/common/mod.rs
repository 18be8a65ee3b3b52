//! Pieces the label diagnostics (`label_noise`, `label_bias`, `rollout_bound`) share; each uses
//! part of them.
#![allow(dead_code)]

use fnav_tasks::frontier_task::{FrontierTask, returns_to_go};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The randomised nearest-frontier of the label diagnostics: at each decision, with
/// probability `eps` one of its three cheapest candidates, else its pick. Rollout `s` at
/// decision `d` of episode `seed` draws from a stream of its own.
pub fn randomised_base(
    seed: u64,
    d: u32,
    s: usize,
    eps: f64,
) -> impl FnMut(&FrontierTask) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed << 24 ^ (d as u64) << 8 ^ s as u64);
    move |c: &FrontierTask| {
        if rng.random::<f64>() < eps {
            rng.random_range(0..c.count().min(3))
        } else {
            0
        }
    }
}

/// Each of the first `k_max` candidates' mean cost-to-go over `s_n` rollouts that
/// [`randomised_base`] finishes (`label_bias`'s reference): nearest-frontier's cost-to-go with
/// its chaos averaged.
pub fn randomised_mean(
    t: &FrontierTask,
    k_max: usize,
    s_n: usize,
    eps: f64,
    seed: u64,
    scratch: &mut Option<FrontierTask>,
    q: &mut Vec<u32>,
) -> Vec<f64> {
    let mut mean = vec![0.0; t.count().min(k_max)];
    for s in 0..s_n {
        let mut base = randomised_base(seed, t.decisions(), s, eps);
        returns_to_go(t, k_max, &mut base, scratch, q);
        for (m, &x) in mean.iter_mut().zip(q.iter()) {
            *m += x as f64 / s_n as f64;
        }
    }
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
