//! Does a label point where nearest-frontier's cost-to-go does? At every `EVERY`-th decision of
//! nearest-frontier episodes, the `K` cheapest candidates get three labels:
//! - a reference: the mean of `S` full rollouts with a randomised nearest-frontier after the
//!   candidate (with probability `EPS` per later decision, one of its three cheapest
//!   candidates), an estimate of nearest-frontier's cost-to-go with its chaos averaged;
//! - the stage's full label: one deterministic full rollout ([`returns_to_go`]);
//! - the stage's truncated label: `HORIZON` steps, then the oracle's tour of the rest scaled by
//!   nearest-frontier's steps over the oracle's tour from the start ([`OracleTail`],
//!   [`truncated_returns_to_go`]);
//! - the coupled label: full rollouts whose continuations keep the tour of nearest-frontier's
//!   own pick ([`coupled_returns_to_go`]).
//!
//! Printed, over decisions with at least two candidates, for each label:
//! the correlation of its relative values (minus the decision's mean) with the reference's,
//! how often its best candidate is the reference's, and its pick's mean regret: the
//! reference's steps at the label's pick minus the reference's best. A label that is reliable
//! (`label_noise`) but biased shows a low correlation and a large regret here.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example label_bias -- FrontierNav-Floorplan-64x64-v0 4 8 8 0.02 32 90000 50
//! # ENV EPISODES K S EPS EVERY FIRST_SEED HORIZON; on-change, budget 200000
//! ```

use fnav_tasks::frontier_task::{
    FrontierTask, OracleTail, coupled_returns_to_go, returns_to_go, truncated_returns_to_go,
};
use rayon::prelude::*;

mod common;
use common::{corr, diagnostic_config, nearest_frontier_steps, number, randomised_mean};

/// One decision: the reference, the full label, the truncated label and the coupled label, per
/// candidate.
type Decision = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn relative(v: &[f64]) -> Vec<f64> {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| x - m).collect()
}

fn argmin(v: &[f64]) -> usize {
    (0..v.len())
        .min_by(|&a, &b| v[a].total_cmp(&v[b]))
        .expect("candidates")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 9 {
        eprintln!("usage: label_bias ENV EPISODES K S EPS EVERY FIRST_SEED HORIZON");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str| -> f64 { number(&args, i, what) };
    let n = num(2, "EPISODES") as u64;
    let k_max = num(3, "K") as usize;
    let s_n = num(4, "S") as usize;
    let eps = num(5, "EPS");
    let every = num(6, "EVERY") as u32;
    let first = num(7, "FIRST_SEED") as u64;
    let horizon = num(8, "HORIZON") as u32;
    if s_n < 1 || k_max < 2 || every == 0 || horizon == 0 || !(0.0..=1.0).contains(&eps) {
        eprintln!("need S >= 1, K >= 2, EVERY >= 1, HORIZON >= 1 and EPS in [0, 1]");
        std::process::exit(2);
    }
    let cfg = diagnostic_config(&args[1]);
    let t0 = std::time::Instant::now();
    let decisions: Vec<Decision> = (0..n)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(first + i);
            let (mut scratch, mut q, mut qf) = (None, Vec::new(), Vec::new());
            let mut order = Vec::new();
            let mut oracle = OracleTail::new(&t);
            let beta = oracle.scale(&t, nearest_frontier_steps(&t));
            let mut out = Vec::new();
            while !t.done() {
                let d = t.decisions();
                if d.is_multiple_of(every) && t.count() >= 2 {
                    let reference =
                        randomised_mean(&t, k_max, s_n, eps, first + i, &mut scratch, &mut q);
                    returns_to_go(&t, k_max, &mut |_| 0, &mut scratch, &mut q);
                    let full: Vec<f64> = q.iter().map(|&x| x as f64).collect();
                    let mut tail = |c: &FrontierTask| beta * oracle.cost(c) as f64;
                    truncated_returns_to_go(
                        &t,
                        k_max,
                        horizon,
                        &mut |_| 0,
                        &mut tail,
                        &mut scratch,
                        &mut qf,
                    );
                    coupled_returns_to_go(&t, k_max, &mut scratch, &mut order, &mut q);
                    let coupled = q.iter().map(|&x| x as f64).collect();
                    out.push((reference, full, qf.clone(), coupled));
                }
                t.step(0).expect("a candidate");
            }
            out
        })
        .collect();
    let report = |pick: &dyn Fn(&Decision) -> &Vec<f64>| -> (f64, f64, f64) {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let (mut agree, mut regret) = (0usize, 0.0);
        for dcs in &decisions {
            let (reference, label) = (&dcs.0, pick(dcs));
            a.extend(relative(label));
            b.extend(relative(reference));
            let best = argmin(reference);
            let mine = argmin(label);
            agree += (best == mine) as usize;
            regret += reference[mine] - reference[best];
        }
        let d = decisions.len().max(1) as f64;
        (corr(&a, &b), agree as f64 / d, regret / d)
    };
    let (cf, af, rf) = report(&|d| &d.1);
    let (ct, at, rt) = report(&|d| &d.2);
    let (cc, ac, rc) = report(&|d| &d.3);
    println!(
        "{{\"env\": \"{}\", \"episodes\": {n}, \"decisions\": {}, \"k\": {k_max}, \"s\": {s_n}, \
         \"eps\": {eps}, \"horizon\": {horizon}, \"full_corr\": {cf:.3}, \"full_best_agrees\": \
         {af:.3}, \"full_regret\": {rf:.2}, \"truncated_corr\": {ct:.3}, \
         \"truncated_best_agrees\": {at:.3}, \"truncated_regret\": {rt:.2}, \"coupled_corr\": \
         {cc:.3}, \"coupled_best_agrees\": {ac:.3}, \"coupled_regret\": {rc:.2}, \"seconds\": \
         {:.1}}}",
        args[1],
        decisions.len(),
        t0.elapsed().as_secs_f64()
    );
}
