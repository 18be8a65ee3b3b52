//! The PPO minibatch gradient computed in shards (side by side, summed by share) is the
//! gradient of the whole minibatch, for feed-forward policies (whose observations are also
//! compacted to their non-zero columns) and recurrent ones.

mod common;

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use common::tiny_recurrent_net;
use fnav_learning::default_device;
use fnav_learning::env::{ActionSpace, Actions, EnvSpec};
use fnav_learning::nets::MlpPolicyConfig;
use fnav_learning::policy::Policy;
use fnav_learning::ppo::{PpoConfig, minibatch_gradients};
use fnav_learning::rollout_buffer::RolloutBuffer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Every parameter's gradient on the host, in visiting order.
fn host_grads<M: Module>(module: &M, grads: &GradientsParams) -> Vec<Vec<f32>> {
    struct Collect<'a>(&'a GradientsParams, Vec<Vec<f32>>);
    impl ModuleVisitor for Collect<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.0.get::<D>(param.id) {
                self.1.push(g.into_data().try_to_vec::<f32>().unwrap());
            }
        }
    }
    let mut c = Collect(grads, Vec::new());
    module.visit(&mut c);
    c.1
}

/// A rollout of random frames: observations of which only the first `live` columns are ever
/// non-zero, random actions, log-probabilities, values, advantages and returns.
fn rollout(
    spec: &EnvSpec,
    steps: usize,
    seq_len: usize,
    hidden: Option<usize>,
    live: usize,
) -> RolloutBuffer {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut buf = RolloutBuffer::new(spec, steps, seq_len, hidden);
    let (n, d) = (spec.num_envs, spec.obs_dim);
    for t in 0..steps {
        let obs: Vec<f32> = (0..n * d)
            .map(|k| {
                if k % d < live {
                    rng.random_range(-1.0..1.0)
                } else {
                    0.0
                }
            })
            .collect();
        let starts: Vec<bool> = (0..n).map(|_| rng.random_bool(0.1)).collect();
        let lp: Vec<f32> = (0..n).map(|_| rng.random_range(-2.0..-0.1)).collect();
        let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        match spec.action_space {
            ActionSpace::Discrete { n: a } => {
                let acts: Vec<u32> = (0..n).map(|_| rng.random_range(0..a as u32)).collect();
                buf.record_inputs(t, &obs, &starts, &[], Actions::Discrete(&acts), &lp, &v);
            }
            ActionSpace::Continuous { dim } => {
                let acts: Vec<f32> = (0..n * dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                buf.record_inputs(t, &obs, &starts, &[], Actions::Continuous(&acts), &lp, &v);
            }
        }
    }
    let frames = steps * n;
    buf.advantages = (0..frames).map(|_| rng.random_range(-2.0..2.0)).collect();
    buf.returns = (0..frames).map(|_| rng.random_range(-1.0..1.0)).collect();
    buf
}

/// Gradients of the minibatch `units` with 1, 2 and 3 shards: equal up to float rounding, and
/// far from a wrong weighting (a shard's gradient alone).
fn check<P: Policy>(policy: &P, buf: &RolloutBuffer, units: &[usize]) {
    let device = default_device();
    let grads = |shards: usize| {
        let cfg = PpoConfig {
            grad_shards: shards,
            ..Default::default()
        };
        let (g, stats) = minibatch_gradients(&cfg, policy, buf, units, &device);
        (host_grads(policy, &g), stats)
    };
    let (whole, whole_stats) = grads(1);
    assert!(!whole.is_empty());
    let scale = whole.iter().flatten().fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(
        scale > 1e-3,
        "a degenerate gradient ({scale}) cannot tell shards apart"
    );
    for shards in [2, 3] {
        let (got, stats) = grads(shards);
        assert_eq!(got.len(), whole.len());
        for (a, b) in got.iter().flatten().zip(whole.iter().flatten()) {
            assert!(
                (a - b).abs() <= 2e-5 * scale,
                "{shards} shards: {a} against {b}"
            );
        }
        for (a, b) in stats.iter().zip(whole_stats) {
            assert!(
                (a - b).abs() <= 1e-4 * b.abs().max(1.0),
                "{shards} shards: stat {a} against {b}"
            );
        }
    }
    // The first shard alone, unweighted, is a different gradient: the check can fail.
    let cfg = PpoConfig::default();
    let (part, _) = minibatch_gradients(&cfg, policy, buf, &units[..units.len() / 2], &device);
    let part = host_grads(policy, &part);
    let off = part
        .iter()
        .flatten()
        .zip(whole.iter().flatten())
        .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        off > 1e-3 * scale,
        "half a minibatch gave the whole one's gradient"
    );
}

#[test]
fn sharded_gradients_of_a_feed_forward_policy_with_compacted_observations() {
    let device = default_device();
    for action_space in [
        ActionSpace::Continuous { dim: 2 },
        ActionSpace::Discrete { n: 4 },
    ] {
        let spec = EnvSpec {
            num_envs: 4,
            obs_dim: 40,
            action_space,
            action_masks: false,
        };
        let mut policy = MlpPolicyConfig {
            obs_dim: 40,
            action_space,
            hidden: vec![16, 16],
            ..Default::default()
        }
        .init(&device, 3)
        .unwrap();
        // A parameter held fixed (as `train global` holds a scheduled log-std) must get no
        // gradient from the shards either.
        policy.log_std = policy.log_std.map(|p| p.set_require_grad(false));
        // 9 of 40 columns live: the minibatch is compacted (at most three quarters live).
        let buf = rollout(&spec, 8, 1, None, 9);
        let units: Vec<usize> = (0..buf.units()).rev().step_by(3).collect();
        check(&policy, &buf, &units);
    }
}

#[test]
fn sharded_gradients_of_a_recurrent_policy() {
    let device = default_device();
    let spec = EnvSpec {
        num_envs: 3,
        obs_dim: 4,
        action_space: ActionSpace::Discrete { n: 2 },
        action_masks: false,
    };
    let policy = tiny_recurrent_net().init(&device, 1).unwrap();
    let mut buf = rollout(&spec, 8, 4, Some(16), 4);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for chunk in 0..2 {
        let h: Vec<f32> = (0..3 * 16).map(|_| rng.random_range(-0.5..0.5)).collect();
        buf.record_state(chunk * 4, &h, &h);
    }
    let units: Vec<usize> = (0..buf.units()).collect();
    check(&policy, &buf, &units);
}
