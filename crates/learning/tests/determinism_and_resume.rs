//! Same seed, same run, bit for bit; a resumed run continues exactly; bad checkpoints fail
//! with a clear error naming the file.

mod common;

use std::collections::BTreeMap;

use common::{Corridor, Memory, tiny_recurrent_net};
use fnav_learning::env::{ActionSpace, VecEnv};
use fnav_learning::metrics::update_record;
use fnav_learning::nets::{MlpPolicy, MlpPolicyConfig};
use fnav_learning::params::{NamedParam, named_params};
use fnav_learning::policy::Policy;
use fnav_learning::ppo::{PpoConfig, Trainer, UpdateStats, derive_seed, streams};
use fnav_learning::{Error, checkpoint, default_device};
use serde_json::Value;

fn config(seed: u64) -> PpoConfig {
    PpoConfig {
        seed,
        total_timesteps: 8 * 32 * 6,
        num_steps: 32,
        learning_rate: 2.5e-3,
        ..Default::default()
    }
}

fn mlp_config() -> MlpPolicyConfig {
    MlpPolicyConfig {
        obs_dim: 8,
        action_space: ActionSpace::Discrete { n: 3 },
        ..Default::default()
    }
}

fn corridor_trainer(seed: u64) -> Trainer<MlpPolicy, Corridor> {
    let device = default_device();
    let policy = mlp_config()
        .init(&device, derive_seed(seed, streams::NETWORK))
        .unwrap();
    Trainer::new(config(seed), policy, Corridor::new(8), device).unwrap()
}

/// The metrics line without the wall-clock chart.
fn record(stats: &UpdateStats) -> Value {
    let mut v = update_record(stats);
    v.as_object_mut().unwrap().remove("charts/SPS");
    v
}

fn run<P: Policy, E: VecEnv>(trainer: &mut Trainer<P, E>, updates: usize) -> Vec<Value> {
    (0..updates)
        .map(|_| record(&trainer.train_update().unwrap()))
        .collect()
}

#[test]
fn same_seed_gives_the_same_metrics_bit_for_bit() {
    let a = run(&mut corridor_trainer(3), 3);
    let b = run(&mut corridor_trainer(3), 3);
    let c = run(&mut corridor_trainer(4), 3);
    assert_eq!(a, b);
    assert_ne!(a, c, "a different seed changed nothing");
    let pa = named_params(corridor_trainer(3).policy());
    let pc = named_params(corridor_trainer(4).policy());
    assert_ne!(pa, pc);
}

/// The minibatch shards' gradients are computed side by side on rayon's threads and summed in
/// shard order: the number of threads must change no bit, feed-forward or recurrent.
#[test]
fn the_thread_count_changes_no_bit() {
    let in_pool = |threads: usize, f: &(dyn Fn() -> (Vec<Value>, Vec<NamedParam>) + Sync)| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    };
    let feed_forward = || {
        let mut t = corridor_trainer(5);
        (run(&mut t, 3), named_params(t.policy()))
    };
    let recurrent = || {
        let device = default_device();
        let policy = tiny_recurrent_net().init(&device, 1).unwrap();
        let cfg = PpoConfig {
            num_minibatches: 2,
            grad_shards: 3,
            ..config(6)
        };
        let mut t = Trainer::new(cfg, policy, Memory::new(4), device).unwrap();
        (run(&mut t, 2), named_params(t.policy()))
    };
    for job in [
        &feed_forward as &(dyn Fn() -> (Vec<Value>, Vec<NamedParam>) + Sync),
        &recurrent,
    ] {
        let one = in_pool(1, job);
        assert_eq!(one, in_pool(2, job));
        assert_eq!(one, in_pool(3, job));
    }
}

#[test]
fn resumed_feed_forward_run_matches_the_straight_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ckpt.safetensors");
    let mut straight = corridor_trainer(5);
    let expected = run(&mut straight, 4);

    let mut first = corridor_trainer(5);
    let mut got = run(&mut first, 2);
    let extra = BTreeMap::from([(
        "policy_config".to_string(),
        serde_json::to_string(&mlp_config()).unwrap(),
    )]);
    first.save_checkpoint(&path, &extra).unwrap();
    drop(first);

    let info = checkpoint::read_info(&path).unwrap();
    assert_eq!(info.update, 2);
    let net: MlpPolicyConfig = serde_json::from_str(&info.extra["policy_config"]).unwrap();
    let device = default_device();
    let template = net.init(&device, 999).unwrap();
    let mut resumed = Trainer::resume(&path, template, Corridor::new(8), device).unwrap();
    got.extend(run(&mut resumed, 2));
    assert_eq!(got, expected);
    assert_eq!(
        named_params(resumed.policy()),
        named_params(straight.policy())
    );
}

#[test]
fn resumed_recurrent_run_matches_the_straight_run() {
    let net = tiny_recurrent_net();
    let cfg = PpoConfig {
        num_minibatches: 2,
        ..config(6)
    };
    let make = || {
        let device = default_device();
        let policy = net.init(&device, 1).unwrap();
        Trainer::new(cfg.clone(), policy, Memory::new(4), device).unwrap()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.safetensors");
    let mut straight = make();
    let expected = run(&mut straight, 3);
    let mut first = make();
    let mut got = run(&mut first, 1);
    first.save_checkpoint(&path, &BTreeMap::new()).unwrap();
    let device = default_device();
    let mut resumed =
        Trainer::resume(&path, net.init(&device, 2).unwrap(), Memory::new(4), device).unwrap();
    got.extend(run(&mut resumed, 2));
    assert_eq!(got, expected);
}

#[test]
fn bad_checkpoints_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let device = default_device();
    let template = || mlp_config().init(&default_device(), 0).unwrap();

    // Missing file.
    let missing = dir.path().join("nope.safetensors");
    let err = Trainer::resume(&missing, template(), Corridor::new(8), device.clone())
        .err()
        .unwrap();
    assert!(
        matches!(err, Error::Io { .. }) && err.to_string().contains("nope.safetensors"),
        "{err}"
    );

    // Corrupt file: garbage, and a truncated real checkpoint.
    let corrupt = dir.path().join("corrupt.safetensors");
    std::fs::write(&corrupt, b"definitely not safetensors").unwrap();
    let err = Trainer::resume(&corrupt, template(), Corridor::new(8), device.clone())
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("corrupt.safetensors") && err.to_string().contains("safetensors"),
        "{err}"
    );
    let good = dir.path().join("good.safetensors");
    corridor_trainer(1)
        .save_checkpoint(&good, &BTreeMap::new())
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.path().join("truncated.safetensors");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let err = checkpoint::load_policy(&truncated, template())
        .err()
        .unwrap();
    eprintln!("truncated: {err}");
    assert!(err.to_string().contains("truncated.safetensors"), "{err}");

    // Another network shape.
    let wide = MlpPolicyConfig {
        hidden: vec![32, 32],
        ..mlp_config()
    }
    .init(&device, 0)
    .unwrap();
    let err = Trainer::resume(&good, wide, Corridor::new(8), device.clone())
        .err()
        .unwrap();
    let msg = err.to_string();
    assert!(
        msg.contains("good.safetensors") && msg.contains("shape"),
        "{msg}"
    );

    eprintln!("shape mismatch: {msg}");
    // The good one loads, and no temporary file is left beside it.
    assert!(checkpoint::load_policy(&good, template()).is_ok());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        names.iter().all(|n| !n.to_string_lossy().contains(".tmp")),
        "{names:?}"
    );
}
