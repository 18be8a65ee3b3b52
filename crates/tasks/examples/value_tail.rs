//! Does a *fitted* value of nearest-frontier's cost-to-go make a label that keeps its gain on
//! large maps? A linear value `V(s) = w . phi(s)` is fitted by least squares to the exact
//! remaining steps of nearest-frontier episodes (training seeds from 0, every `EVERY`-th
//! decision): the chaos of a long continuation is averaged over many states instead of over
//! rollouts of one state. `phi` is cheap and smooth: the reachable cells still unseen
//! (privileged, like every label), the frontier clusters, their reach costs (sum, min, max) and
//! their cells, with a bias.
//!
//! Prints the fit's R^2 on held-out training episodes, then the privileged lookahead of
//! `rollout_bound` with the label "this candidate's decision, nearest-frontier until `HORIZON`
//! steps have passed (0: none), then `V`" on validation seeds
//! from 90000, against nearest-frontier on the same seeds.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example value_tail -- FrontierNav-Floorplan-64x64-v0 200 6 8 4
//! # ENV TRAIN_EPISODES EVAL_EPISODES K EVERY [HORIZON=0]; on-change, budget 200000
//! ```

use fnav_tasks::frontier_task::FrontierTask;
use rayon::prelude::*;

mod common;
use common::{diagnostic_config, number};

const FEATURES: usize = 7;

fn phi(t: &FrontierTask) -> [f64; FEATURES] {
    let cov = t.executor().coverage();
    let unseen = (cov.reachable_cells() - cov.seen_cells()) as f64;
    let (mut n, mut sum, mut lo, mut hi, mut cells) = (0.0, 0.0, f64::MAX, 0.0f64, 0.0);
    for c in t.frontiers().clusters() {
        if c.reach.is_none() {
            continue;
        }
        let r = c.reach_cost as f64;
        n += 1.0;
        sum += r;
        lo = lo.min(r);
        hi = hi.max(r);
        cells += c.size as f64;
    }
    if n == 0.0 {
        lo = 0.0;
    }
    [1.0, unseen, n, sum / 10.0, lo, hi, cells]
}

/// Solves `a x = b` (symmetric positive definite, small) by Gaussian elimination with partial
/// pivoting.
fn solve(mut a: [[f64; FEATURES]; FEATURES], mut b: [f64; FEATURES]) -> [f64; FEATURES] {
    for i in 0..FEATURES {
        let p = (i..FEATURES)
            .max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs()))
            .expect("rows");
        a.swap(i, p);
        b.swap(i, p);
        for r in i + 1..FEATURES {
            let f = a[r][i] / a[i][i];
            for c in i..FEATURES {
                a[r][c] -= f * a[i][c];
            }
            b[r] -= f * b[i];
        }
    }
    let mut x = [0.0; FEATURES];
    for i in (0..FEATURES).rev() {
        let s: f64 = (i + 1..FEATURES).map(|c| a[i][c] * x[c]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        eprintln!("usage: value_tail ENV TRAIN_EPISODES EVAL_EPISODES K EVERY");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str| -> u64 { number(&args, i, what) };
    let (n_train, n_eval) = (num(2, "TRAIN_EPISODES"), num(3, "EVAL_EPISODES"));
    let (k_max, every) = (num(4, "K") as usize, num(5, "EVERY") as u32);
    let horizon = if args.len() > 6 {
        num(6, "HORIZON") as u32
    } else {
        0
    };
    if n_train < 5 || k_max < 2 || every == 0 {
        eprintln!("need TRAIN_EPISODES >= 5, K >= 2 and EVERY >= 1");
        std::process::exit(2);
    }
    let cfg = diagnostic_config(&args[1]);
    let t0 = std::time::Instant::now();
    // (episode, features, remaining steps) at every EVERY-th decision of NF episodes.
    let samples: Vec<(u64, [f64; FEATURES], f64)> = (0..n_train)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(i);
            let mut at = Vec::new();
            while !t.done() {
                if t.decisions().is_multiple_of(every) {
                    at.push((phi(&t), t.steps()));
                }
                t.step(0).expect("a candidate");
            }
            let end = t.steps() as f64;
            at.into_iter().map(move |(f, s)| (i, f, end - s as f64))
        })
        .collect();
    let fit_on = |keep: &dyn Fn(u64) -> bool| {
        let (mut a, mut b) = ([[0.0; FEATURES]; FEATURES], [0.0; FEATURES]);
        for (_, f, y) in samples.iter().filter(|s| keep(s.0)) {
            for r in 0..FEATURES {
                b[r] += f[r] * y;
                for c in 0..FEATURES {
                    a[r][c] += f[r] * f[c];
                }
            }
        }
        for (r, row) in a.iter_mut().enumerate() {
            row[r] += 1e-6 * (1.0 + row[r]);
        }
        solve(a, b)
    };
    let value = |w: &[f64; FEATURES], f: &[f64; FEATURES]| -> f64 {
        w.iter().zip(f).map(|(a, b)| a * b).sum()
    };
    // R^2 on the last fifth of the training episodes, fitted on the rest.
    let cut = n_train * 4 / 5;
    let w_fit = fit_on(&|e| e < cut);
    let held: Vec<&(u64, [f64; FEATURES], f64)> = samples.iter().filter(|s| s.0 >= cut).collect();
    let mean = held.iter().map(|s| s.2).sum::<f64>() / held.len().max(1) as f64;
    let (mut ss_res, mut ss_tot) = (0.0, 0.0);
    for (_, f, y) in &held {
        ss_res += (y - value(&w_fit, f)).powi(2);
        ss_tot += (y - mean).powi(2);
    }
    let w = fit_on(&|_| true);
    let fit_s = t0.elapsed().as_secs_f64();
    // The lookahead on validation seeds.
    let runs: Vec<(u32, u32, bool)> = (0..n_eval)
        .into_par_iter()
        .map(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(90_000 + i);
            let mut nf = t.clone();
            while !nf.done() {
                nf.step(0).expect("a candidate");
            }
            let mut copy = t.clone();
            while !t.done() {
                let now = t.steps();
                let best = (0..t.count().min(k_max))
                    .map(|k| {
                        copy.clone_from(&t);
                        copy.step(k).expect("a candidate");
                        while !copy.done() && copy.steps() - now < horizon {
                            copy.step(0).expect("a candidate");
                        }
                        let rest = if copy.done() {
                            0.0
                        } else {
                            value(&w, &phi(&copy))
                        };
                        ((copy.steps() - now) as f64 + rest, k)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                    .expect("a candidate")
                    .1;
                t.step(best).expect("a candidate");
            }
            (nf.steps(), t.steps(), nf.covered() && t.covered())
        })
        .collect();
    let m = |f: &dyn Fn(&(u32, u32, bool)) -> u32| {
        runs.iter().map(|r| f(r) as f64).sum::<f64>() / runs.len().max(1) as f64
    };
    let (nf, la) = (m(&|r| r.0), m(&|r| r.1));
    println!(
        "{{\"env\": \"{}\", \"train_episodes\": {n_train}, \"samples\": {}, \"held_out_r2\": \
         {:.3}, \"weights\": {:?}, \"fit_seconds\": {fit_s:.1}, \"eval_episodes\": {n_eval}, \"horizon\": {horizon}, \
         \"covered\": {}, \"nearest_frontier\": {nf:.1}, \"lookahead\": {la:.1}, \"ratio\": \
         {:.4}, \"seconds\": {:.1}}}",
        args[1],
        samples.len(),
        1.0 - ss_res / ss_tot.max(1e-9),
        w.map(|x| (x * 1000.0).round() / 1000.0),
        runs.iter().filter(|r| r.2).count(),
        la / nf,
        t0.elapsed().as_secs_f64()
    );
}
