//! A training run of the global or the frontier task resumed from a checkpoint continues
//! exactly as the uninterrupted run (issue 16, #13): the same metrics line for every update and
//! the same weights, bit for bit. Before the tasks saved their state, a resumed run restarted
//! its episodes from a derived seed and diverged at the first update after the checkpoint.

use std::collections::BTreeMap;

use fnav_agents::frontier::eval::frontier_env;
use fnav_agents::global::train::global_env;
use fnav_learning::default_device;
use fnav_learning::env::VecEnv;
use fnav_learning::metrics::update_record;
use fnav_learning::nets::{FrontierPolicyConfig, MlpPolicyConfig};
use fnav_learning::params::named_params;
use fnav_learning::policy::Policy;
use fnav_learning::ppo::{PpoConfig, Trainer};
use fnav_tasks::frontier_task::FrontierTaskConfig;
use fnav_tasks::global_task::{GlobalConfig, GlobalFrame, GlobalReward, GlobalTask};
use serde_json::Value;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn ppo(seed: u64) -> PpoConfig {
    PpoConfig {
        seed,
        total_timesteps: 4 * 16 * 6,
        num_steps: 16,
        num_minibatches: 2,
        update_epochs: 2,
        learning_rate: 1e-3,
        ..Default::default()
    }
}

/// The metrics line without the wall-clock chart.
fn record(t: &mut Trainer<impl Policy, impl VecEnv>) -> Value {
    let mut v = update_record(&t.train_update().unwrap());
    v.as_object_mut().unwrap().remove("charts/SPS");
    v
}

fn weights(t: &Trainer<impl Policy, impl VecEnv>) -> Vec<Vec<f32>> {
    named_params(t.policy())
        .into_iter()
        .map(|p| p.values)
        .collect()
}

/// Runs `make()` 6 updates straight, and 3 + checkpoint + resume + 3, and compares.
fn check<P: Policy, E: VecEnv>(
    make: impl Fn() -> Trainer<P, E>,
    resume: impl Fn(&std::path::Path) -> Trainer<P, E>,
) {
    let mut straight = make();
    let all: Vec<Value> = (0..6).map(|_| record(&mut straight)).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("last.safetensors");
    let mut first = make();
    let head: Vec<Value> = (0..3).map(|_| record(&mut first)).collect();
    assert_eq!(head, all[..3]);
    first.save_checkpoint(&path, &BTreeMap::new()).unwrap();
    drop(first);
    let mut resumed = resume(&path);
    let tail: Vec<Value> = (0..3).map(|_| record(&mut resumed)).collect();
    assert_eq!(tail, all[3..], "resumed metrics differ");
    assert!(
        weights(&resumed) == weights(&straight),
        "resumed weights differ"
    );
}

#[test]
fn global_runs_resume_exactly() {
    let task = GlobalConfig {
        reward: GlobalReward::Dense,
        frame: GlobalFrame::Agent,
        max_proposals: 12,
        ..GlobalConfig::default()
    };
    let device = default_device();
    let obs_dim = GlobalTask::new(task.clone()).unwrap().obs_layout().len();
    let net = MlpPolicyConfig {
        obs_dim,
        hidden: vec![16],
        ..Default::default()
    };
    check(
        || {
            let env = global_env(&task, 4).unwrap();
            Trainer::new(ppo(5), net.init(&device, 1).unwrap(), env, device.clone()).unwrap()
        },
        |p| {
            let env = global_env(&task, 4).unwrap();
            Trainer::resume(p, net.init(&device, 1).unwrap(), env, device.clone()).unwrap()
        },
    );
}

#[test]
fn frontier_runs_resume_exactly() {
    frontier_check(false);
}

/// The same with `train frontier`'s default kernel rollouts (set again on the resumed
/// trainer, as `train frontier` does).
#[test]
fn frontier_runs_with_kernel_rollouts_resume_exactly() {
    frontier_check(true);
}

fn frontier_check(kernel: bool) {
    use fnav_agents::kernels::FrontierHostForward;
    let with_kernel = |mut t: Trainer<_, _>| {
        if kernel {
            t.set_host_forward(Box::new(FrontierHostForward::new()))
                .unwrap();
        }
        t
    };
    let task = FrontierTaskConfig {
        max_candidates: 8,
        max_steps: 60,
        ..FrontierTaskConfig::default()
    };
    let device = default_device();
    let net = FrontierPolicyConfig {
        max_candidates: 8,
        hidden: 16,
        ..Default::default()
    };
    check(
        || {
            let env = frontier_env(&task, 4).unwrap();
            with_kernel(
                Trainer::new(ppo(6), net.init(&device, 2).unwrap(), env, device.clone()).unwrap(),
            )
        },
        |p| {
            let env = frontier_env(&task, 4).unwrap();
            with_kernel(
                Trainer::resume(p, net.init(&device, 2).unwrap(), env, device.clone()).unwrap(),
            )
        },
    );
}
