//! PPO must learn tiny tasks that a random policy clearly fails: a masked discrete corridor
//! (feed-forward categorical), 2-D point reaching (Gaussian head) and a memory task (recurrent
//! conv-LSTM). Each trains in well under a minute and asserts a return only learning reaches.

mod common;

use std::time::Instant;

use common::{Corridor, Memory, PointReach, Treadmill, evaluate, random_baseline};
use fnav_learning::agent::{ActMode, Agent};
use fnav_learning::default_device;
use fnav_learning::env::{ActionSpace, VecEnv};
use fnav_learning::nets::{ConvLstmPolicyConfig, MlpPolicy, MlpPolicyConfig};
use fnav_learning::ppo::{PpoConfig, Trainer, derive_seed, streams};

/// A PPO trainer on the 8-cell corridor with the default MLP, network seeded by `net_seed`.
fn corridor_trainer(config: PpoConfig, net_seed: u64) -> Trainer<MlpPolicy, Corridor> {
    let device = default_device();
    let env = Corridor::new(8);
    let net = MlpPolicyConfig {
        obs_dim: env.spec().obs_dim,
        action_space: ActionSpace::Discrete { n: 3 },
        ..Default::default()
    };
    let policy = net.init(&device, net_seed).unwrap();
    Trainer::new(config, policy, env, device).unwrap()
}

/// A PPO trainer on 2-D point reaching with the default Gaussian MLP.
fn point_trainer(config: PpoConfig, net_seed: u64) -> Trainer<MlpPolicy, PointReach> {
    let device = default_device();
    let net = MlpPolicyConfig {
        obs_dim: 2,
        ..Default::default()
    };
    let policy = net.init(&device, net_seed).unwrap();
    Trainer::new(config, policy, PointReach::new(8), device).unwrap()
}

#[test]
fn ppo_learns_the_masked_corridor() {
    let started = Instant::now();
    let random = random_baseline(&mut Corridor::new(8), 400, 11);
    let config = PpoConfig {
        total_timesteps: 32_768,
        num_steps: 32,
        learning_rate: 2.5e-3,
        ..Default::default()
    };
    let net_seed = derive_seed(config.seed, streams::NETWORK);
    let mut trainer = corridor_trainer(config, net_seed);
    trainer.train(|_, _| Ok(())).unwrap();
    let mut agent = Agent::new(trainer.policy(), 8);
    let sampled = evaluate(&mut agent, &mut Corridor::new(8), 400, ActMode::Sample, 5);
    let greedy = evaluate(
        &mut agent,
        &mut Corridor::new(8),
        400,
        ActMode::Deterministic,
        5,
    );
    eprintln!(
        "corridor: random {random:.3}, learned sampled {sampled:.3} / deterministic {greedy:.3}, {:.1} s",
        started.elapsed().as_secs_f32()
    );
    assert!(
        random < 0.5,
        "the task is too easy for a random policy: {random}"
    );
    assert!(
        sampled > 0.9 && greedy > 0.95,
        "sampled {sampled}, deterministic {greedy}"
    );
}

#[test]
fn ppo_learns_point_reaching_with_a_gaussian_head() {
    let started = Instant::now();
    let random = random_baseline(&mut PointReach::new(8), 400, 11);
    let config = PpoConfig {
        total_timesteps: 49_152,
        num_steps: 64,
        learning_rate: 3e-3,
        ent_coef: 0.0,
        ..Default::default()
    };
    let net_seed = derive_seed(config.seed, streams::NETWORK);
    let mut trainer = point_trainer(config, net_seed);
    trainer.train(|_, _| Ok(())).unwrap();
    let mut agent = Agent::new(trainer.policy(), 8);
    let sampled = evaluate(&mut agent, &mut PointReach::new(8), 400, ActMode::Sample, 5);
    let greedy = evaluate(
        &mut agent,
        &mut PointReach::new(8),
        400,
        ActMode::Deterministic,
        5,
    );
    eprintln!(
        "point reaching: random {random:.3}, learned sampled {sampled:.3} / deterministic {greedy:.3}, {:.1} s",
        started.elapsed().as_secs_f32()
    );
    // Arrival is worth 1 plus the distance covered (0.35 or more); random walks rarely arrive.
    assert!(
        random < 0.5,
        "the task is too easy for a random policy: {random}"
    );
    assert!(
        greedy > 1.2 && sampled > 1.0,
        "sampled {sampled}, deterministic {greedy}"
    );
}

#[test]
fn recurrent_ppo_learns_to_remember_a_cue() {
    let started = Instant::now();
    let random = random_baseline(&mut Memory::new(16), 400, 11);
    let config = PpoConfig {
        total_timesteps: 32_768,
        num_steps: 32,
        seq_len: 16,
        learning_rate: 2.5e-3,
        ..Default::default()
    };
    let device = default_device();
    let net = ConvLstmPolicyConfig {
        channels: 1,
        height: 2,
        width: 2,
        num_actions: 2,
        filters: 16,
        strides: vec![1],
        lstm_hidden: 32,
        ..Default::default()
    };
    let policy = net
        .init(&device, derive_seed(config.seed, streams::NETWORK))
        .unwrap();
    let mut trainer = Trainer::new(config, policy, Memory::new(16), device).unwrap();
    trainer.train(|_, _| Ok(())).unwrap();
    let mut agent = Agent::new(trainer.policy(), 16);
    let greedy = evaluate(
        &mut agent,
        &mut Memory::new(16),
        400,
        ActMode::Deterministic,
        5,
    );
    eprintln!(
        "memory: random {random:.3}, learned deterministic {greedy:.3}, {:.1} s",
        started.elapsed().as_secs_f32()
    );
    // Without memory no policy beats 0.5.
    // Guessing the cue gets about half; only remembering it gets above 0.9.
    assert!(
        random < 0.7,
        "the task is too easy for a random policy: {random}"
    );
    assert!(
        greedy > 0.9 && greedy > random + 0.3,
        "deterministic {greedy} vs random {random}"
    );
}

/// On the first minibatch of an update the policy is the rollout's, so the ratio is exactly 1:
/// approx_kl and clipfrac are 0 (a wrong old log-prob, a stale policy or a ratio computed from
/// anything else would show here). One minibatch and one epoch make the update's means that
/// minibatch's values.
#[test]
fn the_first_minibatch_sees_ratio_one() {
    for (continuous, seed) in [(false, 1u64), (true, 2)] {
        let config = PpoConfig {
            seed,
            total_timesteps: 256,
            num_steps: 32,
            num_minibatches: 1,
            update_epochs: 1,
            ..Default::default()
        };
        let stats = if continuous {
            point_trainer(config, seed).train_update().unwrap()
        } else {
            corridor_trainer(config, seed).train_update().unwrap()
        };
        assert!(stats.approx_kl.abs() < 1e-6, "{stats:?}");
        assert_eq!(stats.clipfrac, 0.0, "{stats:?}");
        assert!(
            stats.policy_loss.is_finite() && stats.value_loss > 0.0,
            "{stats:?}"
        );
    }
}

/// A time-out is not the end of the task: on the treadmill (reward 1 every step, cut off after
/// 10 steps that the observation does not show) the critic learns `1 / (1 - gamma)` = 10 when
/// the trainer bootstraps time-outs from the final observation, and the average of the
/// discounted remainders, about 4.1, when it takes them for terminations (the old behaviour,
/// `bootstrap_truncated = false`, or an env that reports no final observation).
#[test]
fn time_outs_are_bootstrapped_from_the_final_observation() {
    let device = default_device();
    let value_after = |bootstrap: bool, final_obs: bool| {
        let config = PpoConfig {
            total_timesteps: 4 * 64 * 150,
            num_steps: 64,
            num_minibatches: 2,
            update_epochs: 4,
            learning_rate: 3e-3,
            gamma: 0.9,
            clip_vloss: false,
            bootstrap_truncated: bootstrap,
            ..Default::default()
        };
        let net = MlpPolicyConfig {
            obs_dim: 1,
            action_space: ActionSpace::Discrete { n: 2 },
            ..Default::default()
        };
        let policy = net.init(&device, 3).unwrap();
        let mut trainer =
            Trainer::new(config, policy, Treadmill::new(4, final_obs), device.clone()).unwrap();
        while !trainer.finished() {
            trainer.train_update().unwrap();
        }
        Agent::new(trainer.policy(), 1).values(&[1.0], &[true])[0]
    };
    let bootstrapped = value_after(true, true);
    assert!(
        (bootstrapped - 10.0).abs() < 1.0,
        "bootstrapped value {bootstrapped}"
    );
    for (bootstrap, final_obs) in [(false, true), (true, false)] {
        let v = value_after(bootstrap, final_obs);
        assert!(
            (v - 4.14).abs() < 0.8,
            "value {v} (bootstrap {bootstrap}, final obs {final_obs})"
        );
    }
}

/// A learning rate that blows the weights up stops training with a clear error instead of
/// carrying NaNs into checkpoints (issue 16).
#[test]
fn divergence_is_an_error() {
    let config = PpoConfig {
        total_timesteps: 2048,
        num_steps: 32,
        learning_rate: 1e30,
        max_grad_norm: 1e30,
        ..Default::default()
    };
    let mut trainer = corridor_trainer(config, 1);
    let mut err = None;
    while !trainer.finished() {
        if let Err(e) = trainer.train_update() {
            err = Some(e.to_string());
            break;
        }
    }
    let e = err.expect("a learning rate of 1e30 diverges");
    assert!(e.contains("diverged"), "{e}");
}
