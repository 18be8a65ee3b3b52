//! Proximal policy optimisation (Schulman et al. 2017), CleanRL-style, readable top to bottom:
//! settings → seeding → envs → agent → storage → rollout → GAE → epochs → statistics.
//!
//! One [`Trainer`] drives a [`VecEnv`] and a [`Policy`]: feed-forward policies train on shuffled
//! frames, recurrent ones on shuffled sequences of `seq_len` frames (BPTT from the LSTM state
//! stored at each sequence's start, reset wherever an episode begins).
//!
//! An episode cut off by its time limit is not a terminal state: with `bootstrap_truncated`
//! (the default) the trainer adds `gamma * V(final observation)` to the cut-off step's reward,
//! as gymnasium's `truncated` intends (SB3 does the same), so a time-out does not look like a
//! free stop. GAE then does not bootstrap across the boundary of either kind of end. CleanRL
//! (and this trainer before issue 12, `bootstrap_truncated = false`) treats both alike.

use std::time::Instant;

use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agent::{ActMode, Acted, Agent, HostForward};
use crate::distributions::{
    categorical_entropy, categorical_log_prob, gaussian_entropy, gaussian_log_prob,
};
use crate::env::{ActionSpace, Actions, EnvSpec, StepBuffers, VecEnv};
use crate::gae::{bootstrap_truncated, gae};
use crate::grad_clip::clip_global_norm;
use crate::optimizer::Adam;
use crate::policy::{DistParams, Policy};
use crate::rollout_buffer::{Minibatch, MinibatchActions, RolloutBuffer};
use crate::sharded::{sharded_gradients, split};
use crate::{Error, Result};

/// PPO settings; the defaults are CleanRL's `ppo.py`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Master seed; every random stream of the run derives from it (default: 1).
    pub seed: u64,
    /// Env steps to train for, over all envs (default: 1000000).
    pub total_timesteps: u64,
    /// Adam's learning rate at the start (default: 2.5e-4).
    pub learning_rate: f32,
    /// Anneal the learning rate linearly to 0 over the run (default: true).
    pub anneal_lr: bool,
    /// Steps per env in each rollout (default: 128).
    pub num_steps: usize,
    /// Discount factor (default: 0.99).
    pub gamma: f32,
    /// GAE's lambda (default: 0.95).
    pub gae_lambda: f32,
    /// Minibatches per epoch (default: 4).
    pub num_minibatches: usize,
    /// Epochs over each rollout (default: 4).
    pub update_epochs: usize,
    /// Normalise advantages per minibatch (default: true).
    pub norm_adv: bool,
    /// Surrogate clipping coefficient (default: 0.2).
    pub clip_coef: f32,
    /// Clip the value loss around the rollout values as well (default: true).
    pub clip_vloss: bool,
    /// Entropy bonus coefficient (default: 0.01).
    pub ent_coef: f32,
    /// Value loss coefficient (default: 0.5).
    pub vf_coef: f32,
    /// Global gradient-norm limit (default: 0.5).
    pub max_grad_norm: f32,
    /// Stop an update's epochs early once approx_kl exceeds this (default: none).
    pub target_kl: Option<f32>,
    /// Frames per BPTT sequence for recurrent policies; divides num_steps (default: 16).
    pub seq_len: usize,
    /// Adam's epsilon (default: 1e-5).
    pub adam_epsilon: f32,
    /// Probability that a rollout step takes the policy's most likely action (Gaussian mean,
    /// argmax) instead of a sample (default: 0, plain PPO). See [`ActMode::Mixed`]: it puts
    /// the deterministic policy's own failure states, such as a wasted proposal about to be
    /// repeated, into the training data. Measured on the global task: 0.5 and 0.8 made both
    /// modes worse than plain sampling (README).
    pub mode_action_prob: f32,
    /// Bootstrap an episode cut off by its time limit from the critic's value of its last
    /// observation (default: true), for envs that report it (`StepBuffers::has_final_obs`);
    /// false treats a time-out like a terminal state, as CleanRL's `ppo.py` does.
    pub bootstrap_truncated: bool,
    /// Shards of each minibatch whose gradients are computed side by side on the rayon pool
    /// and summed, weighted by their share of the minibatch (default: 2). The sum is the
    /// minibatch's gradient up to float rounding, so this is the same algorithm; what it buys
    /// is speed: one burn backward pass keeps about one core busy, and two shards made a
    /// forward-backward of the paper's global MLP 1.6-1.8x faster on 2 cores. The result
    /// depends on this number (the summation order), never on the thread count; 1 is a single
    /// pass over the whole minibatch. Clamped to the minibatch's units (frames or sequences).
    pub grad_shards: usize,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            total_timesteps: 1_000_000,
            learning_rate: 2.5e-4,
            anneal_lr: true,
            num_steps: 128,
            gamma: 0.99,
            gae_lambda: 0.95,
            num_minibatches: 4,
            update_epochs: 4,
            norm_adv: true,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.01,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            target_kl: None,
            seq_len: 16,
            adam_epsilon: 1e-5,
            mode_action_prob: 0.0,
            bootstrap_truncated: true,
            grad_shards: 2,
        }
    }
}

impl PpoConfig {
    /// Checks every value on its own.
    pub fn validate(&self) -> Result<()> {
        // TOML integers are signed 64-bit: a larger seed could not be saved in config.toml.
        if self.seed > i64::MAX as u64 {
            return Err(Error::Config(format!(
                "seed {} is above {} (the largest TOML integer, so config.toml could not hold it)",
                self.seed,
                i64::MAX
            )));
        }
        let bad = |msg: String| Err(Error::Config(format!("ppo: {msg}")));
        if self.total_timesteps == 0 {
            return bad("total_timesteps must be positive".into());
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return bad(format!(
                "learning_rate must be positive, got {}",
                self.learning_rate
            ));
        }
        if self.num_steps == 0
            || self.num_minibatches == 0
            || self.update_epochs == 0
            || self.grad_shards == 0
        {
            return bad(
                "num_steps, num_minibatches, update_epochs and grad_shards must be positive".into(),
            );
        }
        if !(0.0..=1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.gae_lambda) {
            return bad(format!(
                "gamma and gae_lambda must lie in [0, 1], got {} and {}",
                self.gamma, self.gae_lambda
            ));
        }
        let positive = |x: f32| x > 0.0 && x.is_finite();
        if !positive(self.clip_coef)
            || !positive(self.max_grad_norm)
            || !positive(self.adam_epsilon)
        {
            return bad("clip_coef, max_grad_norm and adam_epsilon must be positive".into());
        }
        if self.ent_coef < 0.0 || self.vf_coef < 0.0 {
            return bad("ent_coef and vf_coef must not be negative".into());
        }
        if self.target_kl.is_some_and(|k| !positive(k)) {
            return bad("target_kl must be positive when set".into());
        }
        if self.seq_len == 0 {
            return bad("seq_len must be positive".into());
        }
        if !(0.0..=1.0).contains(&self.mode_action_prob) {
            return bad(format!(
                "mode_action_prob must lie in [0, 1], got {}",
                self.mode_action_prob
            ));
        }
        Ok(())
    }

    /// Checks the values against the envs and the policy kind: the batch must split into
    /// `num_minibatches` equal parts (of frames, or of sequences for recurrent policies).
    pub fn validate_for(&self, num_envs: usize, recurrent: bool) -> Result<()> {
        self.validate()?;
        if num_envs == 0 {
            return Err(Error::Config("ppo: the env has no environments".into()));
        }
        let units = if recurrent {
            if !self.num_steps.is_multiple_of(self.seq_len) {
                return Err(Error::Config(format!(
                    "ppo: num_steps ({}) must be a multiple of seq_len ({}) for a recurrent policy",
                    self.num_steps, self.seq_len
                )));
            }
            self.num_steps / self.seq_len * num_envs
        } else {
            self.num_steps * num_envs
        };
        if !units.is_multiple_of(self.num_minibatches) {
            return Err(Error::Config(format!(
                "ppo: {units} {} do not split into num_minibatches = {}",
                if recurrent { "sequences" } else { "frames" },
                self.num_minibatches
            )));
        }
        Ok(())
    }

    /// Env steps per update: `num_envs * num_steps`.
    pub fn batch_size(&self, num_envs: usize) -> usize {
        self.num_steps * num_envs
    }

    /// Updates in the whole run: `total_timesteps / batch_size` (at least one).
    pub fn num_updates(&self, num_envs: usize) -> u64 {
        (self.total_timesteps / self.batch_size(num_envs) as u64).max(1)
    }
}

/// Stream ids for [`derive_seed`]: each random consumer of a run has its own.
pub mod streams {
    /// Network initialisation.
    pub const NETWORK: u64 = 1;
    /// Action sampling and minibatch shuffling in the trainer.
    pub const TRAINER: u64 = 2;
    /// Environment resets after a resume without saved env state.
    pub const ENV_RESEED: u64 = 3;
}

/// A seed for stream `stream` of the run with master seed `seed` (SplitMix64 of both), so
/// streams never overlap and none is `thread_rng`.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    fnav_base::mix_seed(seed, stream)
}

/// What one update did, for logs: CleanRL's charts and losses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    /// 1-based index of this update.
    pub update: u64,
    /// Env steps taken so far, over all envs.
    pub global_step: u64,
    /// Mean return of the episodes that ended during this update's rollout.
    pub episodic_return: Option<f32>,
    /// Mean length of those episodes.
    pub episodic_length: Option<f32>,
    /// How many episodes ended during the rollout.
    pub episodes: usize,
    /// Env steps per second since this trainer was built (rollout and training).
    pub sps: f32,
    /// Learning rate used by this update.
    pub learning_rate: f32,
    /// Value loss, mean over minibatches.
    pub value_loss: f32,
    /// Clipped-surrogate policy loss, mean over minibatches.
    pub policy_loss: f32,
    /// Entropy, mean over minibatches.
    pub entropy: f32,
    /// Approximate KL divergence `mean((r - 1) - ln r)`, mean over minibatches.
    pub approx_kl: f32,
    /// Fraction of frames whose ratio was clipped, mean over minibatches.
    pub clipfrac: f32,
    /// `1 - Var(returns - values) / Var(returns)` over the rollout (`None` if Var is 0).
    pub explained_variance: Option<f32>,
}

/// The PPO trainer: owns the envs, the policy, Adam and every random stream.
pub struct Trainer<P: Policy, E: VecEnv> {
    pub(crate) config: PpoConfig,
    pub(crate) policy: P,
    pub(crate) optimizer: Adam,
    pub(crate) env: E,
    pub(crate) spec: EnvSpec,
    pub(crate) device: Device,
    pub(crate) agent: Agent<P>,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) buffers: StepBuffers,
    /// `[N]` the observation in `buffers` begins an episode.
    pub(crate) next_starts: Vec<bool>,
    pub(crate) global_step: u64,
    pub(crate) update: u64,
    storage: RolloutBuffer,
    acted: Acted,
    started: Instant,
    steps_this_session: u64,
    timings: Timings,
    /// Rollout inference outside burn ([`Trainer::set_host_forward`]).
    host: Option<Box<dyn HostForward<P>>>,
    /// The host forward's logits where only values are wanted.
    host_scratch: Vec<f32>,
}

/// Where a trainer's wall time went since it was built (seconds, cumulative): for profiling
/// and the training logs. Not saved in checkpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Batched inference and sampling during rollouts (`Agent::act`, host copies).
    pub inference: f64,
    /// `VecEnv::step` during rollouts.
    pub env: f64,
    /// GAE and the minibatch epochs (gathering, forward, backward, clipping, Adam).
    pub update: f64,
}

impl<P: Policy, E: VecEnv> Trainer<P, E> {
    /// Seeds everything from `config.seed`, resets the envs and wraps `policy` (built on the
    /// autodiff `device`, e.g. with seed `derive_seed(config.seed, streams::NETWORK)`).
    pub fn new(config: PpoConfig, policy: P, mut env: E, device: Device) -> Result<Self> {
        let spec = env.spec();
        config.validate_for(spec.num_envs, policy.hidden_size().is_some())?;
        check_compatible(&spec, &policy)?;
        // Seeding: the trainer's stream drives action sampling and minibatch shuffling; the
        // envs are reset with the master seed itself (env i uses seed + i, MiniGrid-style).
        let rng = ChaCha8Rng::seed_from_u64(derive_seed(config.seed, streams::TRAINER));
        let mut buffers = StepBuffers::new(&spec);
        env.reset(config.seed, &mut buffers)?;
        let storage = RolloutBuffer::new(
            &spec,
            config.num_steps,
            seq_len(&config, &policy),
            policy.hidden_size(),
        );
        let agent = Agent::new(&policy, spec.num_envs);
        let optimizer = Adam::new(0.9, 0.999, config.adam_epsilon);
        Ok(Self {
            next_starts: vec![true; spec.num_envs],
            config,
            policy,
            optimizer,
            env,
            spec,
            device,
            agent,
            rng,
            buffers,
            global_step: 0,
            update: 0,
            storage,
            acted: Acted::default(),
            started: Instant::now(),
            steps_this_session: 0,
            timings: Timings::default(),
            host: None,
            host_scratch: Vec::new(),
        })
    }

    /// Collects rollouts with `host` instead of the network's burn forward (see
    /// [`HostForward`]: a kernel of the same network, loaded with the current weights before
    /// every rollout). Only for feed-forward policies with a discrete action space; the
    /// updates still differentiate the network. Not saved in checkpoints: a resumed trainer
    /// gets it set again.
    pub fn set_host_forward(&mut self, mut host: Box<dyn HostForward<P>>) -> Result<()> {
        if self.policy.hidden_size().is_some() {
            return Err(Error::Config(
                "a host forward needs a feed-forward policy (this one is recurrent)".into(),
            ));
        }
        if !matches!(self.spec.action_space, ActionSpace::Discrete { .. }) {
            return Err(Error::Config(
                "a host forward needs a discrete action space".into(),
            ));
        }
        host.load(&self.policy)?;
        self.host = Some(host);
        Ok(())
    }

    /// The critic's values `[N]` of the observations after the step (`final_obs` false) or of
    /// the cut-off episodes' last ones (`final_obs` true, read from the recurrent state that saw
    /// them, not advanced), by the host forward where there is one.
    fn values_of(&mut self, final_obs: bool) -> Vec<f32> {
        let n = self.spec.num_envs;
        let (obs, continuing);
        let starts = if final_obs {
            obs = &self.buffers.final_obs;
            continuing = vec![false; n];
            &continuing[..]
        } else {
            obs = &self.buffers.obs;
            &self.next_starts[..]
        };
        match &mut self.host {
            Some(host) => {
                let mut values = Vec::new();
                host.forward(obs, n, &mut self.host_scratch, &mut values);
                values
            }
            None => self.agent.values(obs, starts),
        }
    }

    /// The settings.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// The network being trained.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// The network, mutably, between updates (e.g. to set a scheduled, untrained parameter);
    /// the next rollout acts with it.
    pub fn policy_mut(&mut self) -> &mut P {
        &mut self.policy
    }

    /// The envs.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// Env steps taken so far.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }

    /// Cumulative wall time of inference, env steps and updates since this trainer was built.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Updates completed so far.
    pub fn updates_done(&self) -> u64 {
        self.update
    }

    /// Updates the whole run has (`total_timesteps / batch_size`).
    pub fn num_updates(&self) -> u64 {
        self.config.num_updates(self.spec.num_envs)
    }

    /// Whether the run has reached `total_timesteps`.
    pub fn finished(&self) -> bool {
        self.update >= self.num_updates()
    }

    /// One PPO update: collect a rollout, compute GAE, run the minibatch epochs.
    pub fn train_update(&mut self) -> Result<UpdateStats> {
        let cfg = self.config.clone();
        let n = self.spec.num_envs;
        // Learning rate, annealed linearly from its initial value to 0 over the run.
        let lr = if cfg.anneal_lr {
            let frac = 1.0 - self.update as f64 / self.num_updates() as f64;
            (frac * cfg.learning_rate as f64) as f32
        } else {
            cfg.learning_rate
        };

        // Rollout: batched inference for all envs, one step at a time.
        self.agent.set_policy(&self.policy);
        if let Some(host) = &mut self.host {
            host.load(&self.policy)?;
        }
        let rollout_mode = if cfg.mode_action_prob > 0.0 {
            ActMode::Mixed {
                mode_prob: cfg.mode_action_prob,
            }
        } else {
            ActMode::Sample
        };
        let mut returns_sum = 0.0f64;
        let mut lengths_sum = 0.0f64;
        let mut episodes = 0usize;
        for t in 0..cfg.num_steps {
            let t0 = Instant::now();
            if t % self.storage.seq_len == 0
                && let Some((h, c)) = self.agent.state_host()
            {
                self.storage.record_state(t, &h, &c);
            }
            let masks =
                (!self.buffers.action_masks.is_empty()).then_some(&self.buffers.action_masks[..]);
            match &mut self.host {
                Some(host) => self.agent.act_host(
                    host.as_mut(),
                    &self.buffers.obs,
                    masks,
                    rollout_mode,
                    &mut self.rng,
                    &mut self.acted,
                ),
                None => self.agent.act(
                    &self.buffers.obs,
                    &self.next_starts,
                    masks,
                    rollout_mode,
                    &mut self.rng,
                    &mut self.acted,
                ),
            }
            let actions = match self.spec.action_space {
                ActionSpace::Discrete { .. } => Actions::Discrete(&self.acted.discrete),
                ActionSpace::Continuous { .. } => Actions::Continuous(&self.acted.continuous),
            };
            self.storage.record_inputs(
                t,
                &self.buffers.obs,
                &self.next_starts,
                &self.buffers.action_masks,
                actions,
                &self.acted.log_probs,
                &self.acted.values,
            );
            self.buffers.episodes.clear();
            let t1 = Instant::now();
            self.timings.inference += (t1 - t0).as_secs_f64();
            self.env.step(actions, &mut self.buffers)?;
            self.timings.env += t1.elapsed().as_secs_f64();
            if cfg.bootstrap_truncated && self.buffers.has_final_obs.contains(&true) {
                // The value of each cut-off episode's last observation.
                let final_values = self.values_of(true);
                bootstrap_truncated(
                    &mut self.buffers.rewards,
                    &self.buffers.has_final_obs,
                    &final_values,
                    cfg.gamma,
                );
            }
            for i in 0..n {
                let done = self.buffers.terminated[i] || self.buffers.truncated[i];
                self.storage.rewards[t * n + i] = self.buffers.rewards[i];
                self.storage.dones[t * n + i] = done;
                self.next_starts[i] = done;
            }
            for ep in &self.buffers.episodes {
                returns_sum += ep.episode_return as f64;
                lengths_sum += ep.length as f64;
                episodes += 1;
            }
            self.global_step += n as u64;
            self.steps_this_session += n as u64;
        }

        // GAE(lambda), bootstrapped from the value of the observation after the rollout.
        let t_update = Instant::now();
        let last_values = self.values_of(false);
        let (advantages, returns) = gae(
            &self.storage.rewards,
            &self.storage.values,
            &self.storage.dones,
            &last_values,
            cfg.gamma,
            cfg.gae_lambda,
        );
        self.storage.advantages = advantages;
        self.storage.returns = returns;

        // Epochs of minibatch updates over shuffled frames or sequences.
        let units = self.storage.units();
        let per_minibatch = units / cfg.num_minibatches;
        let mut order: Vec<usize> = (0..units).collect();
        let mut sums = [0.0f64; 5];
        let mut minibatches = 0usize;
        'epochs: for _ in 0..cfg.update_epochs {
            shuffle(&mut order, &mut self.rng);
            for chunk in order.chunks(per_minibatch) {
                let stats = self.train_minibatch(chunk, lr);
                for (s, v) in sums.iter_mut().zip(stats) {
                    *s += v as f64;
                }
                minibatches += 1;
                if cfg.target_kl.is_some_and(|k| stats[3] > k) {
                    break 'epochs;
                }
            }
        }
        self.update += 1;
        self.timings.update += t_update.elapsed().as_secs_f64();

        let mean = |i: usize| (sums[i] / minibatches.max(1) as f64) as f32;
        // A NaN loss poisons every later update: stop here, before the caller validates or
        // checkpoints (issue 16). Weights driven to infinity by this step show as a NaN loss on
        // the next update, and `checkpoint::write_tensors` refuses to write them meanwhile.
        if !(0..3).all(|i| mean(i).is_finite()) {
            return Err(Error::Diverged(format!(
                "update {}: policy loss {}, value loss {}, entropy {} (lower learning_rate or \
                 max_grad_norm)",
                self.update,
                mean(0),
                mean(1),
                mean(2)
            )));
        }
        let elapsed = self.started.elapsed().as_secs_f64().max(1e-9);
        Ok(UpdateStats {
            update: self.update,
            global_step: self.global_step,
            episodic_return: (episodes > 0).then(|| (returns_sum / episodes as f64) as f32),
            episodic_length: (episodes > 0).then(|| (lengths_sum / episodes as f64) as f32),
            episodes,
            sps: (self.steps_this_session as f64 / elapsed) as f32,
            learning_rate: lr,
            value_loss: mean(1),
            policy_loss: mean(0),
            entropy: mean(2),
            approx_kl: mean(3),
            clipfrac: mean(4),
            explained_variance: explained_variance(&self.storage.values, &self.storage.returns),
        })
    }

    /// Runs updates until `total_timesteps`, calling `on_update` after each (for logs and
    /// checkpoints); stops early if it returns an error.
    pub fn train(
        &mut self,
        mut on_update: impl FnMut(&Self, &UpdateStats) -> Result<()>,
    ) -> Result<()> {
        while !self.finished() {
            let stats = self.train_update()?;
            on_update(self, &stats)?;
        }
        Ok(())
    }

    /// One gradient step on the minibatch of `units`; returns `[policy_loss, value_loss,
    /// entropy, approx_kl, clipfrac]`.
    fn train_minibatch(&mut self, units: &[usize], lr: f32) -> [f32; 5] {
        let (mut grads, stats) = minibatch_gradients(
            &self.config,
            &self.policy,
            &self.storage,
            units,
            &self.device,
        );
        // Global-norm clip, Adam.
        clip_global_norm(&self.policy, &mut grads, self.config.max_grad_norm);
        let policy = self.policy.clone();
        self.policy = self.optimizer.step(lr, policy, grads);
        stats
    }
}

/// The gradient of the PPO loss ([`ppo_loss`]) of `policy` on the minibatch of `units` of
/// `storage`, and the loss's `[policy_loss, value_loss, entropy, approx_kl, clipfrac]`.
///
/// The minibatch is cut into `cfg.grad_shards` shards, gathered and differentiated side by side
/// ([`sharded_gradients`]); advantages are normalised over the whole minibatch, so the sum is
/// the whole minibatch's gradient up to float rounding, whatever the thread count.
pub fn minibatch_gradients<P: Policy>(
    cfg: &PpoConfig,
    policy: &P,
    storage: &RolloutBuffer,
    units: &[usize],
    device: &Device,
) -> (GradientsParams, [f32; 5]) {
    let norm = cfg
        .norm_adv
        .then(|| storage.advantage_stats(units))
        .flatten();
    let compact = policy.reads_compact_obs();
    let (grads, stats) = sharded_gradients(
        policy,
        split(units, cfg.grad_shards),
        |p: &P, part: &[usize]| minibatch_loss(cfg, p, storage.gather(part, norm, compact, device)),
    );
    let v = stats.into_data().try_to_vec::<f32>().unwrap_or_default();
    (grads, [v[0], v[1], v[2], v[3], v[4]])
}

/// The PPO loss of one minibatch under `policy`, and its `[policy_loss, value_loss, entropy,
/// approx_kl, clipfrac]` (see [`ppo_loss`]).
fn minibatch_loss<P: Policy>(cfg: &PpoConfig, policy: &P, mb: Minibatch) -> (Tensor<1>, Tensor<1>) {
    let out = match &mb.columns {
        Some(columns) => policy.forward_columns(mb.obs, columns, mb.starts, mb.state),
        None => policy.forward(mb.obs, mb.starts, mb.state),
    };
    let (new_log_probs, entropy) = match (out.dist, mb.actions) {
        (DistParams::Categorical { logits }, MinibatchActions::Discrete(actions)) => (
            categorical_log_prob(logits.clone(), mb.masks.clone(), actions),
            categorical_entropy(logits, mb.masks).mean(),
        ),
        (DistParams::Gaussian { mean, log_std }, MinibatchActions::Continuous(actions)) => (
            gaussian_log_prob(mean, log_std.clone(), actions),
            gaussian_entropy(log_std),
        ),
        _ => unreachable!("checked at construction: head and action space agree"),
    };
    ppo_loss(
        cfg,
        LossInputs {
            new_log_probs,
            old_log_probs: mb.old_log_probs,
            advantages: mb.advantages,
            value: out.value,
            old_values: mb.old_values,
            returns: mb.returns,
            entropy,
        },
    )
}

/// What the PPO loss of one minibatch reads (frames flattened, autodiff tensors).
pub struct LossInputs {
    /// Log-probabilities of the taken actions under the current policy `[n]`.
    pub new_log_probs: Tensor<1>,
    /// The same under the rollout's policy `[n]`.
    pub old_log_probs: Tensor<1>,
    /// Advantages (normalised by the caller when configured) `[n]`.
    pub advantages: Tensor<1>,
    /// Current value estimates `[n]`.
    pub value: Tensor<1>,
    /// The rollout's value estimates `[n]`.
    pub old_values: Tensor<1>,
    /// GAE returns `[n]`.
    pub returns: Tensor<1>,
    /// Mean entropy of the current policy `[1]`.
    pub entropy: Tensor<1>,
}

/// CleanRL's PPO loss: `policy_loss - ent_coef * entropy + vf_coef * value_loss`, with the
/// clipped surrogate `mean(max(-A r, -A clamp(r, 1 - c, 1 + c)))`, `r = exp(new - old)`, and the
/// value loss `0.5 mean((v - R)^2)` or, with `clip_vloss`, `0.5 mean(max((v - R)^2,
/// (v_old + clamp(v - v_old, -c, c) - R)^2))`. Returns the loss and `[policy_loss,
/// value_loss, entropy, approx_kl, clipfrac]` (approx_kl = `mean(r - 1 - log r)`, clipfrac =
/// the fraction with `|r - 1| > c`).
pub fn ppo_loss(cfg: &PpoConfig, x: LossInputs) -> (Tensor<1>, Tensor<1>) {
    let log_ratio = x.new_log_probs - x.old_log_probs;
    let ratio = log_ratio.clone().exp();

    // Diagnostics, outside the graph.
    let r = ratio.clone().inner();
    let approx_kl = (r.clone().sub_scalar(1.0) - log_ratio.inner()).mean();
    let clipfrac = r
        .sub_scalar(1.0)
        .abs()
        .greater_elem(cfg.clip_coef)
        .float()
        .mean();

    // Clipped surrogate objective.
    let pg1 = x.advantages.clone().neg() * ratio.clone();
    let pg2 = x.advantages.neg() * ratio.clamp(1.0 - cfg.clip_coef, 1.0 + cfg.clip_coef);
    let policy_loss = pg1.max_pair(pg2).mean();

    // Value loss, optionally clipped around the rollout's values.
    let value = x.value;
    let unclipped = (value.clone() - x.returns.clone()).powi_scalar(2);
    let value_loss = if cfg.clip_vloss {
        let clipped =
            x.old_values.clone() + (value - x.old_values).clamp(-cfg.clip_coef, cfg.clip_coef);
        let clipped = (clipped - x.returns).powi_scalar(2);
        unclipped.max_pair(clipped).mean().mul_scalar(0.5)
    } else {
        unclipped.mean().mul_scalar(0.5)
    };

    let entropy = x.entropy;
    let loss = policy_loss.clone() - entropy.clone().mul_scalar(cfg.ent_coef)
        + value_loss.clone().mul_scalar(cfg.vf_coef);
    let stats = Tensor::cat(
        vec![
            policy_loss.inner(),
            value_loss.inner(),
            entropy.inner(),
            approx_kl,
            clipfrac,
        ],
        0,
    );
    (loss, stats)
}

fn seq_len<P: Policy>(config: &PpoConfig, policy: &P) -> usize {
    if policy.hidden_size().is_some() {
        config.seq_len
    } else {
        1
    }
}

/// The env and the policy must agree on observation size and action space.
fn check_compatible<P: Policy>(spec: &EnvSpec, policy: &P) -> Result<()> {
    if spec.obs_dim != policy.obs_dim() {
        return Err(Error::Mismatch(format!(
            "the env writes observations of {} values, the policy reads {}",
            spec.obs_dim,
            policy.obs_dim()
        )));
    }
    if spec.action_space != policy.action_space() {
        return Err(Error::Mismatch(format!(
            "the env's action space is {:?}, the policy's {:?}",
            spec.action_space,
            policy.action_space()
        )));
    }
    if spec.action_masks && !matches!(spec.action_space, ActionSpace::Discrete { .. }) {
        return Err(Error::Mismatch(
            "action masks need a discrete action space".into(),
        ));
    }
    Ok(())
}

/// Fisher-Yates shuffle from the trainer's RNG.
fn shuffle<R: Rng + ?Sized>(xs: &mut [usize], rng: &mut R) {
    for i in (1..xs.len()).rev() {
        let j = rng.random_range(0..=i);
        xs.swap(i, j);
    }
}

/// `1 - Var(y - y_hat) / Var(y)`, or `None` when `Var(y)` is 0.
pub fn explained_variance(predicted: &[f32], actual: &[f32]) -> Option<f32> {
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64
    };
    let var_y = var(&mut actual.iter().map(|&y| y as f64));
    if var_y == 0.0 {
        return None;
    }
    let var_diff = var(&mut actual.iter().zip(predicted).map(|(&y, &p)| (y - p) as f64));
    Some((1.0 - var_diff / var_y) as f32)
}

/// Resumes a run from `path` like [`Trainer::resume`], but with `total_timesteps` replacing
/// the saved value (to extend a finished run). The learning rate schedule then anneals over the
/// new total from the update reached, so it steps up once when the total grows.
pub fn resume_with_total<P: Policy, E: VecEnv>(
    path: &std::path::Path,
    total_timesteps: u64,
    policy: P,
    env: E,
    device: Device,
) -> Result<Trainer<P, E>> {
    use crate::checkpoint;
    let info = checkpoint::read_info(path)?;
    if info.config.total_timesteps == total_timesteps {
        return Trainer::resume(path, policy, env, device);
    }
    let bytes = checkpoint::read_file(path)?;
    let bad = |e: String| checkpoint::problem(path, e);
    let (tensors, mut meta) = checkpoint::read_safetensors(path, &bytes)?;
    let config = PpoConfig {
        total_timesteps,
        ..info.config
    };
    meta.insert(
        "ppo_config".into(),
        serde_json::to_string(&config).map_err(|e| bad(e.to_string()))?,
    );
    let views: Vec<(String, safetensors::tensor::TensorView<'_>)> = tensors.tensors();
    let rewritten = checkpoint::serialize(views, Some(meta)).map_err(bad)?;
    let tmp = path.with_extension(format!("resume-{}.tmp", std::process::id()));
    checkpoint::write_atomically(&tmp, &rewritten)?;
    let trainer = Trainer::resume(&tmp, policy, env, device);
    let _ = std::fs::remove_file(&tmp);
    trainer
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::TensorData;

    /// The loss of [`ppo_loss`] by hand, one frame at a time, in f64.
    fn naive_loss(
        cfg: &PpoConfig,
        new: &[f32],
        old: &[f32],
        adv: &[f32],
        v: &[f32],
        v_old: &[f32],
        ret: &[f32],
        entropy: f32,
    ) -> [f64; 6] {
        let n = new.len() as f64;
        let c = cfg.clip_coef as f64;
        let (mut pg, mut vl, mut kl, mut clipped) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..new.len() {
            let lr = new[i] as f64 - old[i] as f64;
            let r = lr.exp();
            let a = adv[i] as f64;
            // The pessimistic of the two surrogate terms (a loss: larger is worse).
            let unclipped = -a * r;
            let clamped = -a * r.clamp(1.0 - c, 1.0 + c);
            pg += if unclipped > clamped {
                unclipped
            } else {
                clamped
            };
            kl += r - 1.0 - lr;
            if (r - 1.0).abs() > c {
                clipped += 1.0;
            }
            let (vi, vo, ri) = (v[i] as f64, v_old[i] as f64, ret[i] as f64);
            let sq = (vi - ri).powi(2);
            vl += if cfg.clip_vloss {
                let vc = vo + (vi - vo).clamp(-c, c);
                sq.max((vc - ri).powi(2))
            } else {
                sq
            };
        }
        let (pg, vl) = (pg / n, 0.5 * vl / n);
        let e = entropy as f64;
        let loss = pg - cfg.ent_coef as f64 * e + cfg.vf_coef as f64 * vl;
        [loss, pg, vl, e, kl / n, clipped / n]
    }

    /// Every term of the PPO loss against the hand computation, on frames that hit each branch:
    /// ratios inside and outside both clip bounds, positive and negative advantages, values
    /// inside and outside the value clip; with and without value clipping and an entropy
    /// bonus. A flipped sign, a min/max swap or a wrong clamp changes some term.
    #[test]
    fn ppo_loss_matches_a_naive_computation() {
        let device = crate::default_device();
        let t = |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [v.len()]), &device);
        let old = [-1.0f32, -1.0, -1.0, -1.0, -2.0, -0.5];
        // Ratios e^0.5 (above 1 + 0.2), e^-0.5 (below 0.8), e^0.1, e^-0.1, 1, e^0.3.
        let new = [-0.5f32, -1.5, -0.9, -1.1, -2.0, -0.2];
        let adv = [1.0f32, 1.0, -2.0, 0.5, -1.0, -0.7];
        let v = [0.0f32, 1.0, 2.5, -1.0, 0.3, 0.9];
        let v_old = [0.5f32, 0.2, 2.0, -1.1, 0.9, 0.1];
        let ret = [1.0f32, 0.0, 3.0, -2.0, 0.0, 1.0];
        for (clip_vloss, ent_coef) in [(false, 0.0f32), (true, 0.01), (true, 0.5)] {
            let cfg = PpoConfig {
                clip_vloss,
                ent_coef,
                ..PpoConfig::default()
            };
            let entropy = 1.3f32;
            let (loss, stats) = ppo_loss(
                &cfg,
                LossInputs {
                    new_log_probs: t(&new),
                    old_log_probs: t(&old),
                    advantages: t(&adv),
                    value: t(&v),
                    old_values: t(&v_old),
                    returns: t(&ret),
                    entropy: t(&[entropy]),
                },
            );
            let got: Vec<f32> = loss.into_data().try_to_vec::<f32>().unwrap();
            let st: Vec<f32> = stats.into_data().try_to_vec::<f32>().unwrap();
            let want = naive_loss(&cfg, &new, &old, &adv, &v, &v_old, &ret, entropy);
            let all = [got[0], st[0], st[1], st[2], st[3], st[4]];
            for (k, (g, w)) in all.iter().zip(want).enumerate() {
                assert!(
                    (*g as f64 - w).abs() < 1e-5,
                    "term {k} (loss, pg, v, entropy, kl, clipfrac) with clip_vloss {clip_vloss}, \
                     ent_coef {ent_coef}: {g} vs {w}"
                );
            }
        }
    }

    #[test]
    fn config_validation_names_the_problem() {
        assert!(PpoConfig::default().validate().is_ok());
        let e = PpoConfig {
            gamma: 1.5,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("gamma"), "{e}");
        let e = PpoConfig {
            num_steps: 10,
            ..Default::default()
        }
        .validate_for(3, false)
        .unwrap_err();
        assert!(e.to_string().contains("num_minibatches"), "{e}");
        let e = PpoConfig {
            num_steps: 20,
            ..Default::default()
        }
        .validate_for(4, true)
        .unwrap_err();
        assert!(e.to_string().contains("seq_len"), "{e}");
        let parsed: std::result::Result<PpoConfig, _> = serde_json::from_str(r#"{"gama": 0.9}"#);
        assert!(parsed.is_err(), "unknown fields are rejected");
        let parsed: PpoConfig = serde_json::from_str(r#"{"gamma": 0.9}"#).unwrap();
        assert_eq!(parsed.gamma, 0.9);
        assert_eq!(parsed.num_steps, 128);
    }

    #[test]
    fn derived_seeds_differ_by_stream_and_seed() {
        assert_ne!(derive_seed(1, 1), derive_seed(1, 2));
        assert_ne!(derive_seed(1, 1), derive_seed(2, 1));
        assert_eq!(derive_seed(5, 3), derive_seed(5, 3));
    }
}
