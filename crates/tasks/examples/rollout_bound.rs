//! The privileged one-step lookahead over nearest-frontier: at every decision each of the
//! `K` cheapest candidates is tried on a copy of the task (the true world), nearest-frontier
//! finishes the episode, and the candidate with the fewest total steps is taken. It is not a
//! possible policy (it sees the world through its rollouts); it bounds what one step of policy
//! improvement over nearest-frontier (the improvement stage of `train frontier`) could gain
//! with a perfect cost-to-go estimate, and it is a second full-knowledge yardstick beside the
//! oracle's tour planner.
//!
//!
//! With `HORIZON` > 0 each rollout stops after `HORIZON` low-level steps (at the end of the
//! decision that crosses it), and its label is the steps taken plus an estimate of the rest
//! (`TAIL`, privileged like the rollouts): `count` is `alpha` times the reachable cells still
//! unseen, `alpha` being nearest-frontier's own steps per reachable cell on that map; `oracle`
//! is `beta` times the length of the full-knowledge oracle's tour of the rest
//! (`OracleTail`), `beta` being nearest-frontier's steps over the oracle's tour from the
//! start on that map (`oracle1`: the tour unscaled, so that with a short `HORIZON` the pick
//! is the candidate the oracle would take next). Both constants are per episode. Whether a label that does not run to the
//! end of a long episode (and so does not carry the rest's chaos) still carries the
//! improvement.
//!
//! With `TAIL` = `mean:S:EPS` (and `HORIZON` 0) a candidate's label is the mean of `S` full
//! rollouts of a randomised nearest-frontier (with probability `EPS` per later decision, one of
//! its three cheapest candidates; `label_bias`'s reference). A single deterministic rollout
//! knows the chaos of the one future it will meet, which no policy that sees only the map can
//! know; the mean averages that chaos out, so this bounds what a perfect estimate of
//! nearest-frontier's *expected* cost-to-go could gain.
//!
//! With `TAIL` = `coupled` (and `HORIZON` 0) the labels are `coupled_returns_to_go`'s: every
//! candidate's continuation keeps the tour of nearest-frontier's own pick.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example rollout_bound -- MiniGrid-FourRooms-v0 100 8
//! # ENV EPISODES K [FIRST_SEED=100000] [HORIZON=0: to the end] [TAIL=count|oracle|oracle1|mean:S:EPS|coupled]
//! # on-change, budget 200000
//! ```

use fnav_tasks::frontier_task::{
    FrontierTask, OracleTail, coupled_returns_to_go, returns_to_go, truncated_returns_to_go,
};
use rayon::prelude::*;

mod common;
use common::{diagnostic_config, randomised_mean};

/// How a rollout's label prices what it does not run (or, for `Mean`, how many it runs).
#[derive(Clone, Copy)]
enum Tail {
    Count,
    Oracle { scaled: bool },
    Mean { s: usize, eps: f64 },
    Coupled,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: rollout_bound ENV EPISODES K [FIRST_SEED] [HORIZON] [TAIL]");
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
    let kind = match args.get(6).map_or("count", |s| s.as_str()) {
        "count" => Tail::Count,
        "oracle" => Tail::Oracle { scaled: true },
        "oracle1" => Tail::Oracle { scaled: false },
        "coupled" if horizon == 0 => Tail::Coupled,
        other => {
            let parts: Vec<&str> = other.split(':').collect();
            match (parts.as_slice(), horizon) {
                (["mean", s, eps], 0) => match (s.parse::<usize>(), eps.parse::<f64>()) {
                    (Ok(s), Ok(eps)) if s >= 1 && (0.0..=1.0).contains(&eps) => {
                        Tail::Mean { s, eps }
                    }
                    _ => {
                        eprintln!("TAIL = {other:?}: need mean:S:EPS with S >= 1, EPS in [0, 1]");
                        std::process::exit(2)
                    }
                },
                _ => {
                    eprintln!(
                        "TAIL = {other:?} is not count, oracle, oracle1, or mean:S:EPS or coupled (with HORIZON 0)"
                    );
                    std::process::exit(2)
                }
            }
        }
    };
    let oracle_tail = matches!(kind, Tail::Oracle { .. });
    let scaled = matches!(kind, Tail::Oracle { scaled: true });
    let cfg = diagnostic_config(&args[1]);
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
            let mut oracle = oracle_tail.then(|| OracleTail::new(&t));
            let beta = match oracle.as_mut() {
                Some(o) if scaled => o.scale(&t, nf.steps()),
                _ => 1.0,
            };
            let mut tail = |c: &FrontierTask| match &mut oracle {
                Some(o) => beta * o.cost(c) as f64,
                None => {
                    let cov = c.executor().coverage();
                    alpha * (cov.reachable_cells() - cov.seen_cells()) as f64
                }
            };
            let (mut labels, mut order) = (Vec::new(), Vec::new());
            while !t.done() {
                if let Tail::Coupled = kind {
                    coupled_returns_to_go(&t, k_max, &mut scratch, &mut order, &mut q);
                    labels.clear();
                    labels.extend(q.iter().map(|&x| x as f64));
                } else if let Tail::Mean { s: s_n, eps } = kind {
                    labels = randomised_mean(&t, k_max, s_n, eps, first + i, &mut scratch, &mut q);
                } else if horizon == 0 {
                    returns_to_go(&t, k_max, &mut |_| 0, &mut scratch, &mut q);
                    labels.clear();
                    labels.extend(q.iter().map(|&x| x as f64));
                } else {
                    truncated_returns_to_go(
                        &t,
                        k_max,
                        horizon,
                        &mut |_| 0,
                        &mut tail,
                        &mut scratch,
                        &mut labels,
                    );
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
