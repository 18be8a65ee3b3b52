//! Behaviour cloning of the frontier-selection policy learns, and never picks a missing
//! candidate.
//!
//! 1. Synthetic decisions whose expert rule hides in the features (the candidate minimising a
//!    weighted sum of two features, with no "this is the expert's pick" feature, random counts
//!    and garbage in missing rows): held-out top-1 agreement must be far above the uniform
//!    choice among the valid candidates, computed from the masks.
//! 2. A real tiny `generate expert` dataset through `ImitationSet`: the same bar, a resumed run
//!    matches the uninterrupted one, and the checkpoint loads as a policy.

use std::collections::BTreeMap;

use fnav_agents::frontier::imitation::{Decisions, Imitation, ImitationConfig, agreement};
use fnav_learning::nets::{FrontierPolicy, FrontierPolicyConfig};
use fnav_tasks::frontier_task::RowLayout;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const SIDE: usize = 8;
const K: usize = 6;
const F: usize = 16;

struct Synthetic {
    obs: Vec<Vec<f32>>,
    masks: Vec<Vec<bool>>,
    labels: Vec<u32>,
    episodes: Vec<u64>,
}

impl Synthetic {
    fn new(n: usize, seed: u64) -> Synthetic {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let map_len = 4 * SIDE * SIDE;
        let mut s = Synthetic {
            obs: Vec::new(),
            masks: Vec::new(),
            labels: Vec::new(),
            episodes: Vec::new(),
        };
        for i in 0..n {
            let count = rng.random_range(2..=K);
            let mut o = vec![0.0f32; map_len + K * F];
            for v in &mut o[..map_len] {
                *v = (rng.random::<f32>() < 0.3) as u8 as f32;
            }
            let mut best = (f32::INFINITY, 0usize);
            for k in 0..K {
                let row = &mut o[map_len + k * F..map_len + (k + 1) * F];
                for v in &mut row[1..] {
                    *v = rng.random::<f32>() * 2.0 - 1.0;
                }
                if k < count {
                    row[0] = 1.0;
                    let score = row[3] + 0.5 * row[7];
                    if score < best.0 {
                        best = (score, k);
                    }
                }
                // Missing rows keep their garbage features (feature 0 = 0) and are masked.
            }
            s.masks.push((0..K).map(|k| k < count).collect());
            s.obs.push(o);
            s.labels.push(best.1 as u32);
            s.episodes.push((i / 8) as u64);
        }
        s
    }
}

impl Decisions for Synthetic {
    fn side(&self) -> usize {
        SIDE
    }
    fn max_candidates(&self) -> usize {
        K
    }
    fn cand_features(&self) -> usize {
        F
    }
    fn len(&self) -> usize {
        self.labels.len()
    }
    fn label(&self, i: usize) -> u32 {
        self.labels[i]
    }
    fn episode(&self, i: usize) -> u64 {
        self.episodes[i]
    }
    fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]) {
        obs[..self.obs[i].len()].copy_from_slice(&self.obs[i]);
        mask[..K].copy_from_slice(&self.masks[i]);
    }
}

/// The uniform-choice baseline straight from the masks.
fn uniform_baseline(d: &dyn Decisions, idx: &[usize]) -> f64 {
    let k = d.max_candidates();
    let mut obs = vec![0.0; 4 * d.side() * d.side() + k * F];
    let mut mask = vec![false; k];
    idx.iter()
        .map(|&i| {
            d.write_obs(i, &mut obs, &mut mask);
            1.0 / mask.iter().filter(|&&m| m).count() as f64
        })
        .sum::<f64>()
        / idx.len() as f64
}

#[test]
fn imitation_learns_a_hidden_rule_and_never_picks_missing_candidates() {
    let dev = fnav_learning::default_device();
    let data = Synthetic::new(3000, 7);
    let cfg = ImitationConfig {
        epochs: 6,
        batch_size: 64,
        learning_rate: 3e-3,
        held_out_fraction: 0.2,
        label_smoothing: 0.0,
        ..ImitationConfig::default()
    };
    let net = FrontierPolicyConfig {
        side: SIDE,
        max_candidates: K,
        hidden: 32,
        conv_channels: vec![8],
        ..Default::default()
    }
    .init(&dev, 0)
    .unwrap();
    let mut run = Imitation::new(cfg.clone(), net, &data, dev.clone()).unwrap();
    let held: Vec<usize> = (0..data.len())
        .filter(|&i| fnav_agents::frontier::imitation::held_out(&cfg, data.episode(i)))
        .collect();
    assert!(held.len() > 300, "{}", held.len());
    let before = agreement(run.policy(), &data, &held, 256);
    while !run.finished() {
        run.train_epoch(&data, |_| {}).unwrap();
    }
    let after = run.held_out_agreement(&data);
    let uniform = uniform_baseline(&data, &held);
    assert!((after.uniform - uniform).abs() < 1e-9);
    assert_eq!(after.decisions, held.len());
    assert!(
        after.top1 > uniform + 0.4 && after.top1 > before.top1 + 0.3,
        "held-out top-1 {} (before {}), uniform {uniform}",
        after.top1,
        before.top1
    );

    // Masked candidates are never the argmax, even with the missing rows' garbage features
    // pushed far out of the training range.
    let mut loud = Synthetic::new(200, 99);
    let map_len = 4 * SIDE * SIDE;
    for (o, m) in loud.obs.iter_mut().zip(&loud.masks) {
        for k in 0..K {
            if !m[k] {
                for v in &mut o[map_len + k * F + 1..map_len + (k + 1) * F] {
                    *v = -1.0e3;
                }
            }
        }
    }
    let net = run.policy();
    let all: Vec<usize> = (0..loud.len()).collect();
    let dev = fnav_learning::default_device();
    use fnav_learning::burn::tensor::{Tensor, TensorData};
    use fnav_learning::policy::{DistParams, Policy};
    let flat: Vec<f32> = loud.obs.concat();
    let obs = Tensor::<3>::from_data(TensorData::new(flat, [all.len(), 1, net.obs_dim()]), &dev);
    let out = net.forward(obs, Tensor::zeros([all.len(), 1], &dev), None);
    let DistParams::Categorical { logits } = out.dist else {
        panic!("categorical")
    };
    let l = logits.into_data().try_to_vec::<f32>().unwrap();
    for (i, m) in loud.masks.iter().enumerate() {
        let row = &l[i * K..(i + 1) * K];
        let (a, _) = fnav_learning::distributions::categorical_argmax(row, None);
        assert!(
            m[a as usize],
            "decision {i}: picked missing candidate {a}: {row:?}"
        );
    }
}

#[test]
fn imitation_on_real_expert_data_learns_and_resumes() {
    use fnav_tasks::expert::{ExpertConfig, generate};
    use fnav_tasks::frontier_task::ImitationSet;
    let dir = tempfile::tempdir().unwrap();
    let expert = ExpertConfig {
        episodes: 24,
        seed: 0,
        ..ExpertConfig::default()
    };
    generate(&expert, dir.path(), false, &|_| {}).unwrap();
    let data = ImitationSet::load(dir.path(), 16, None, RowLayout::default()).unwrap();
    assert!(data.len > 200, "{}", data.len);
    let dev = fnav_learning::default_device();
    let net_cfg = FrontierPolicyConfig {
        side: data.layout.side,
        max_candidates: 16,
        hidden: 16,
        conv_channels: vec![8, 8],
        ..Default::default()
    };
    let cfg = ImitationConfig {
        epochs: 2,
        batch_size: 64,
        learning_rate: 3e-3,
        held_out_fraction: 0.25,
        ..ImitationConfig::default()
    };
    let held_cfg = cfg.clone();
    let mut a = Imitation::new(
        cfg.clone(),
        net_cfg.init(&dev, 1).unwrap(),
        &data,
        dev.clone(),
    )
    .unwrap();
    a.train_epoch(&data, |_| {}).unwrap();
    let ckpt = dir.path().join("imitation_last.safetensors");
    a.save_checkpoint(&ckpt, &BTreeMap::new()).unwrap();
    let mut b = Imitation::resume(&ckpt, cfg, &data, dev.clone()).unwrap();
    assert_eq!(b.epochs_done(), 1);
    a.train_epoch(&data, |_| {}).unwrap();
    b.train_epoch(&data, |_| {}).unwrap();
    let (ra, rb) = (a.held_out_agreement(&data), b.held_out_agreement(&data));
    assert_eq!(ra, rb, "a resumed run continues exactly");
    assert!(ra.decisions > 20);
    // The expert is nearest-frontier and candidate 0 is its pick, so "always candidate 0" is the
    // rule to beat, not the uniform choice (which it beats by far without learning anything).
    let held: Vec<usize> = (0..data.len)
        .filter(|&i| fnav_agents::frontier::imitation::held_out(&held_cfg, data.episode(i)))
        .collect();
    let first = held.iter().filter(|&&i| data.label(i) == 0).count() as f64 / held.len() as f64;
    eprintln!(
        "held-out top-1 {} vs candidate 0 {first} vs uniform {}",
        ra.top1, ra.uniform
    );
    assert!(
        ra.top1 >= first - 0.02 && ra.top1 > ra.uniform + 0.3,
        "held-out top-1 {} vs candidate 0 {first}, uniform {}",
        ra.top1,
        ra.uniform
    );
    // The checkpoint is also a policy file.
    FrontierPolicy::load(&ckpt, &dev).unwrap();
}
