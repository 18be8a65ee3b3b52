//! How noisy is a cost-to-go label? At every `EVERY`-th decision of nearest-frontier episodes,
//! each of the `K` cheapest candidates is rolled out `S` times to the end of the episode on
//! the true world, with a *randomised* nearest-frontier after it (at each later decision, with
//! probability `EPS`, one of its three cheapest candidates uniformly instead of the cheapest),
//! each rollout from its own seeded stream. The labels of the improvement stage
//! (`train frontier`'s `[improve]`) are one deterministic rollout each; how much of a label's
//! spread between candidates survives a second, independent rollout is what a regression can
//! learn from it.
//!
//! Printed, over decisions with at least two candidates (relative labels: a candidate's label
//! minus the decision's mean over candidates):
//! - `split_r1`: correlation of two single rollouts' relative labels (rollouts 0 and 1): the
//!   reliability of one label;
//! - `split_half`: correlation of the means of the first and second halves of the rollouts,
//!   and `reliability_s`, its Spearman-Brown step-up to all `S` (the reliability of an average
//!   of `S` rollouts);
//! - `within_sd`: the mean standard deviation of one candidate's rollouts (steps), beside
//!   `between_sd`, the standard deviation of the candidates' means around the decision's mean;
//! - `best_agrees`: how often the two halves' cheapest candidates coincide.
//!
//! With `HORIZON` > 0 the rollouts are truncated ([`truncated_returns_to_go`]): each stops
//! after `HORIZON` low-level steps and adds the full-knowledge oracle's tour of the rest
//! ([`OracleTail`]), scaled by nearest-frontier's steps over the oracle's tour from the start
//! of that map. Such a label carries the chaos of `HORIZON` steps of continuation only.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example label_noise -- FrontierNav-Floorplan-32x32-v0 40 8 8 0.2
//! # ENV EPISODES K S EPS [EVERY=4] [FIRST_SEED=90000] [HORIZON=0: to the end]
//! # on-change, budget 200000
//! ```

use fnav_tasks::frontier_task::{FrontierTask, OracleTail, returns_to_go, truncated_returns_to_go};
use rayon::prelude::*;

mod common;
use common::{corr, diagnostic_config, nearest_frontier_steps, randomised_base};

/// One decision's labels: `q[s][k]`.
type Labels = Vec<Vec<f64>>;

/// The relative labels (minus the mean over candidates) of the mean over rollouts `rs`.
fn relative(q: &Labels, rs: std::ops::Range<usize>) -> Vec<f64> {
    let k = q[0].len();
    let n = rs.len() as f64;
    let m: Vec<f64> = (0..k)
        .map(|j| rs.clone().map(|s| q[s][j]).sum::<f64>() / n)
        .collect();
    let mean = m.iter().sum::<f64>() / k as f64;
    m.into_iter().map(|x| x - mean).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        eprintln!("usage: label_noise ENV EPISODES K S EPS [EVERY] [FIRST_SEED] [HORIZON]");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str, default: f64| -> f64 {
        args.get(i).map_or(default, |s| {
            s.parse().unwrap_or_else(|_| {
                eprintln!("{what} = {s:?} is not a number");
                std::process::exit(2)
            })
        })
    };
    let n = num(2, "EPISODES", 0.0) as u64;
    let k_max = num(3, "K", 0.0) as usize;
    let s_n = num(4, "S", 0.0) as usize;
    let eps = num(5, "EPS", 0.0);
    let every = num(6, "EVERY", 4.0) as u32;
    let first = num(7, "FIRST_SEED", 90000.0) as u64;
    let horizon = num(8, "HORIZON", 0.0) as u32;
    if s_n < 2 || k_max < 2 || every == 0 || !(0.0..=1.0).contains(&eps) {
        eprintln!("need S >= 2, K >= 2, EVERY >= 1 and EPS in [0, 1]");
        std::process::exit(2);
    }
    let cfg = diagnostic_config(&args[1]);
    let t0 = std::time::Instant::now();
    let decisions: Vec<Labels> = (0..n)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(first + i);
            let (mut scratch, mut q) = (None, Vec::new());
            let mut qf = Vec::new();
            let mut out = Vec::new();
            // The oracle tail's scale: nearest-frontier's steps over the oracle's tour, here.
            let mut oracle = (horizon > 0).then(|| OracleTail::new(&t));
            let beta = match &mut oracle {
                Some(o) => o.scale(&t, nearest_frontier_steps(&t)),
                None => 1.0,
            };
            while !t.done() {
                let d = t.decisions();
                if d.is_multiple_of(every) && t.count() >= 2 {
                    let mut labels = Vec::with_capacity(s_n);
                    for s in 0..s_n {
                        let mut base = randomised_base(first + i, d, s, eps);
                        match &mut oracle {
                            None => {
                                returns_to_go(&t, k_max, &mut base, &mut scratch, &mut q);
                                labels.push(q.iter().map(|&x| x as f64).collect::<Vec<_>>());
                            }
                            Some(o) => {
                                let mut tail = |c: &FrontierTask| beta * o.cost(c) as f64;
                                truncated_returns_to_go(
                                    &t,
                                    k_max,
                                    horizon,
                                    &mut base,
                                    &mut tail,
                                    &mut scratch,
                                    &mut qf,
                                );
                                labels.push(qf.clone());
                            }
                        }
                    }
                    out.push(labels);
                }
                t.step(0).expect("a candidate");
            }
            out
        })
        .collect();
    let flat =
        |f: &dyn Fn(&Labels) -> Vec<f64>| -> Vec<f64> { decisions.iter().flat_map(f).collect() };
    let half = s_n / 2;
    let r1 = corr(&flat(&|q| relative(q, 0..1)), &flat(&|q| relative(q, 1..2)));
    let rh = corr(
        &flat(&|q| relative(q, 0..half)),
        &flat(&|q| relative(q, half..2 * half)),
    );
    // Spearman-Brown from a half (S/2 rollouts) to all S.
    let rel_s = 2.0 * rh / (1.0 + rh);
    let (mut within, mut between, mut cells) = (0.0, 0.0, 0usize);
    let mut agree = 0usize;
    for q in &decisions {
        let k = q[0].len();
        for j in 0..k {
            let m = q.iter().map(|r| r[j]).sum::<f64>() / s_n as f64;
            let v = q.iter().map(|r| (r[j] - m).powi(2)).sum::<f64>() / (s_n - 1) as f64;
            within += v.sqrt();
        }
        let rel = relative(q, 0..s_n);
        between += (rel.iter().map(|x| x * x).sum::<f64>() / k as f64).sqrt();
        cells += k;
        let argmin = |v: Vec<f64>| {
            (0..v.len())
                .min_by(|&a, &b| v[a].total_cmp(&v[b]))
                .expect("candidates")
        };
        agree += (argmin(relative(q, 0..half)) == argmin(relative(q, half..2 * half))) as usize;
    }
    let d = decisions.len().max(1) as f64;
    println!(
        "{{\"env\": \"{}\", \"episodes\": {n}, \"horizon\": {horizon}, \"decisions\": {}, \"k\": {k_max}, \"s\": {s_n}, \
         \"eps\": {eps}, \"split_r1\": {r1:.3}, \"split_half\": {rh:.3}, \"reliability_s\": \
         {rel_s:.3}, \"within_sd\": {:.2}, \"between_sd\": {:.2}, \"best_agrees\": {:.3}, \
         \"seconds\": {:.1}}}",
        args[1],
        decisions.len(),
        within / cells.max(1) as f64,
        between / d,
        agree as f64 / d,
        t0.elapsed().as_secs_f64()
    );
}
