//! Does a value *network* of nearest-frontier's cost-to-go make a label that keeps its gain?
//! The frontier network's value head (its map embedding pooled with the candidate rows, from
//! `INIT`'s weights) is regressed (squared error) on the exact remaining steps at every
//! `EVERY`-th decision of nearest-frontier episodes on training seeds from 0, so the chaos of
//! the long continuation is averaged over many states, and the network reads where the unseen
//! cells lie (the linear value of `fnav-tasks`' `value_tail` example cannot).
//!
//! Prints the held-out R^2 of the fit (the last fifth of the training episodes) after every
//! epoch, then the privileged lookahead of `rollout_bound` with the label "this candidate's
//! decision, then the value" on validation seeds from 90000, against nearest-frontier.
//!
//! ```sh
//! cargo run --release -p fnav-agents --example value_net -- FrontierNav-Floorplan-32x32-v0 300 20 4 6
//! # ENV TRAIN_EPISODES EVAL_EPISODES EVERY EPOCHS [INIT=assets/frontier_mixed.safetensors]
//! # on-change, 8 candidates with the candidate view, budget 200000
//! ```

use std::path::Path;

use fnav_learning::burn::optim::GradientsParams;
use fnav_learning::burn::tensor::{Tensor, TensorData};
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::nets::FrontierPolicy;
use fnav_learning::optimizer::Adam;
use fnav_mapping::Replan;
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, MAP_CHANNELS};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// One state: its observation, and the remaining steps over the scale.
struct Sample {
    episode: u64,
    obs: Vec<f32>,
    target: f32,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        eprintln!("usage: value_net ENV TRAIN_EPISODES EVAL_EPISODES EVERY EPOCHS [INIT]");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str| -> u64 {
        args[i].parse().unwrap_or_else(|_| {
            eprintln!("{what} = {:?} is not a number", args[i]);
            std::process::exit(2)
        })
    };
    let (n_train, n_eval) = (num(2, "TRAIN_EPISODES"), num(3, "EVAL_EPISODES"));
    let (every, epochs) = (num(4, "EVERY") as u32, num(5, "EPOCHS") as usize);
    let init = args
        .get(6)
        .map_or("assets/frontier_mixed.safetensors", |s| s.as_str());
    if n_train < 5 || every == 0 {
        eprintln!("need TRAIN_EPISODES >= 5 and EVERY >= 1");
        std::process::exit(2);
    }
    let cfg = FrontierTaskConfig {
        env: args[1].clone(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        max_candidates: 8,
        candidate_view: true,
        ..Default::default()
    };
    let probe = FrontierTask::new(cfg.clone()).unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    let device = fnav_learning::default_device();
    let mut net = FrontierPolicy::load(Path::new(init), &device).unwrap_or_else(|e| {
        eprintln!("{init}: {e}");
        std::process::exit(2)
    });
    let l = probe.layout();
    let (d, k, map_len, side) = (l.obs_dim(), l.max_candidates, l.map_len(), l.side);
    let t0 = std::time::Instant::now();
    // Nearest-frontier's episodes: a state's target is its remaining steps over `scale`.
    let mut samples: Vec<Sample> = (0..n_train)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
            t.reset(i);
            let (mut at, mut mask) = (Vec::new(), vec![false; k]);
            while !t.done() {
                if t.decisions().is_multiple_of(every) {
                    let mut obs = vec![0.0f32; d];
                    t.write_obs(&mut obs, &mut mask);
                    at.push((obs, t.steps()));
                }
                t.step(0).expect("a candidate");
            }
            let end = t.steps();
            at.into_iter().map(move |(obs, s)| Sample {
                episode: i,
                obs,
                target: (end - s) as f32,
            })
        })
        .collect();
    let scale = samples.iter().map(|s| s.target).sum::<f32>() / samples.len().max(1) as f32;
    samples.iter_mut().for_each(|s| s.target /= scale);
    let cut = n_train * 4 / 5;
    let (mut train, held): (Vec<usize>, Vec<usize>) =
        (0..samples.len()).partition(|&i| samples[i].episode < cut);
    eprintln!(
        "{} states ({} held out), scale {scale:.1} steps, {:.1} s",
        samples.len(),
        held.len(),
        t0.elapsed().as_secs_f64()
    );
    let tensors = |obs: &[&[f32]]| {
        let n = obs.len();
        let mut maps = Vec::with_capacity(n * map_len);
        let mut cands = Vec::with_capacity(n * (d - map_len));
        for o in obs {
            maps.extend_from_slice(&o[..map_len]);
            cands.extend_from_slice(&o[map_len..]);
        }
        (
            Tensor::<4>::from_data(
                TensorData::new(maps, [n, MAP_CHANNELS, side, side]),
                &device,
            ),
            Tensor::<3>::from_data(TensorData::new(cands, [n, k, l.cand_features]), &device),
        )
    };
    let values = |net: &FrontierPolicy, obs: &[&[f32]]| -> Vec<f32> {
        let (m, c) = tensors(obs);
        net.logits_and_value(m, c)
            .1
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 values")
    };
    let r2 = |net: &FrontierPolicy| {
        let mut pred = Vec::with_capacity(held.len());
        for chunk in held.chunks(256) {
            let obs: Vec<&[f32]> = chunk.iter().map(|&i| &samples[i].obs[..]).collect();
            pred.extend(values(net, &obs));
        }
        let y: Vec<f32> = held.iter().map(|&i| samples[i].target).collect();
        let mean = y.iter().sum::<f32>() / y.len().max(1) as f32;
        let res: f32 = y.iter().zip(&pred).map(|(a, b)| (a - b).powi(2)).sum();
        let tot: f32 = y.iter().map(|a| (a - mean).powi(2)).sum();
        1.0 - res / tot.max(1e-9)
    };
    let mut adam = Adam::new(0.9, 0.999, 1e-5);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for epoch in 0..epochs {
        train.shuffle(&mut rng);
        let mut sum = 0.0;
        for batch in train.chunks(64) {
            let obs: Vec<&[f32]> = batch.iter().map(|&i| &samples[i].obs[..]).collect();
            let y: Vec<f32> = batch.iter().map(|&i| samples[i].target).collect();
            let (m, c) = tensors(&obs);
            let v = net.logits_and_value(m, c).1;
            let y = Tensor::<1>::from_data(TensorData::new(y, [batch.len()]), &device);
            let err = v - y;
            let loss = (err.clone() * err).mean();
            sum += loss.clone().into_scalar::<f32>() as f64;
            let mut grads = GradientsParams::from_grads(loss.backward(), &net);
            clip_global_norm(&net, &mut grads, 1.0);
            net = adam.step(3e-4, net.clone(), grads);
        }
        eprintln!(
            "epoch {}: train loss {:.4}, held-out R^2 {:.3}, {:.1} s",
            epoch + 1,
            sum / train.len().div_ceil(64).max(1) as f64,
            r2(&net),
            t0.elapsed().as_secs_f64()
        );
    }
    let held_r2 = r2(&net);
    // The lookahead, one episode after another (the network runs on all cores itself).
    let (mut nf_sum, mut la_sum, mut covered) = (0.0, 0.0, 0);
    for i in 0..n_eval {
        let mut t = FrontierTask::new(cfg.clone()).expect("checked above");
        t.reset(90_000 + i);
        let mut nf = t.clone();
        while !nf.done() {
            nf.step(0).expect("a candidate");
        }
        let mut mask = vec![false; k];
        while !t.done() {
            let now = t.steps();
            let mut taken = Vec::new();
            let mut obs = Vec::new();
            for c in 0..t.count() {
                let mut copy = t.clone();
                copy.step(c).expect("a candidate");
                let mut o = vec![0.0f32; d];
                if !copy.done() {
                    copy.write_obs(&mut o, &mut mask);
                }
                taken.push(((copy.steps() - now) as f32, copy.done()));
                obs.push(o);
            }
            let refs: Vec<&[f32]> = obs.iter().map(|o| &o[..]).collect();
            let v = values(&net, &refs);
            let best = (0..taken.len())
                .min_by(|&a, &b| {
                    let q = |j: usize| taken[j].0 + if taken[j].1 { 0.0 } else { v[j] * scale };
                    q(a).total_cmp(&q(b)).then(a.cmp(&b))
                })
                .expect("a candidate");
            t.step(best).expect("a candidate");
        }
        nf_sum += nf.steps() as f64;
        la_sum += t.steps() as f64;
        covered += (nf.covered() && t.covered()) as usize;
    }
    let n = n_eval.max(1) as f64;
    println!(
        "{{\"env\": \"{}\", \"init\": \"{init}\", \"train_episodes\": {n_train}, \"states\": {}, \
         \"epochs\": {epochs}, \"held_out_r2\": {held_r2:.3}, \"eval_episodes\": {n_eval}, \
         \"covered\": {covered}, \"nearest_frontier\": {:.1}, \"lookahead\": {:.1}, \"ratio\": \
         {:.4}, \"seconds\": {:.1}}}",
        args[1],
        samples.len(),
        nf_sum / n,
        la_sum / n,
        la_sum / nf_sum.max(1.0),
        t0.elapsed().as_secs_f64()
    );
}
