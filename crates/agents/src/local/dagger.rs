//! Imitation of the pose-space oracle for the local policy: DAgger (Ross et al. 2011) with
//! recurrent behaviour cloning, the warm start before recurrent PPO.
//!
//! **Why.** PPO on the local task runs at about 200 env steps/s on 2 cores (a rollout plus
//! three epochs of BPTT per 1024 frames) and reached 87% success in 23 minutes. The task has a
//! perfect and cheap teacher: the pose-space cost-to-goal
//! ([`LocalEpisode::oracle_actions`](fnav_tasks::local_task::LocalEpisode::oracle_actions)), so
//! every visited state can be labelled with the set of optimal actions. Supervised learning
//! needs no value rollouts, no advantage noise and one pass per frame, so it turns far more
//! frames per second into progress.
//!
//! **Loop** ([`Imitator::iterate`]): the `N` envs of a [`LocalVecEnv`] play `num_steps` steps
//! each; at each step the env is driven by the oracle with probability `beta` (one labelled
//! action drawn uniformly) and by the student's argmax otherwise — the student's own state
//! distribution, which is what DAgger labels; `beta` falls linearly from `expert_mix_start` to 0
//! over `expert_mix_frames`. Every frame is labelled with the oracle's action set. The rollout
//! is cut into `seq_len`-step sequences with the LSTM state at their start (as recurrent PPO
//! does) and added to a window of the last `replay_iters` rollouts (the aggregation); then
//! `updates_per_iter` gradient steps each draw `minibatch_seqs` sequences from the window and
//! minimise, with BPTT over the sequences,
//!
//! `-log sum_{a optimal} softmax(logits)_a  +  vf_coef * 0.5 * (V - R)^2`,
//!
//! the set cross-entropy (any optimal action is right, so ties are never taught as arbitrary
//! choices) plus a value warm-up: `R` are GAE(lambda) returns of the rollout's (scaled) task
//! rewards, so the critic is ready when PPO takes over. Adam with global-norm clipping; the
//! learning rate anneals linearly to 0 over `total_frames` when `anneal_lr` is set.
//!
//! **Determinism and resumption.** The iteration's random draws come from a ChaCha stream
//! derived from `(seed, iteration)`, so a run is the same bits for the same seed and threads.
//! [`Imitator::save`] writes the network, Adam's moments, the env's state, the carried
//! observation and LSTM state; [`Imitator::resume`] continues from them. The aggregation
//! window is not saved (it would be hundreds of MB): a resumed run refills it from fresh
//! rollouts, so it is a faithful continuation but not bit-identical to an uninterrupted one.
//!
//! Files use the checkpoint format of [`fnav_learning::checkpoint`] (format tag, `ppo_config`,
//! `policy.*` tensors, `extra.*` metadata), so [`fnav_learning::checkpoint::load_policy`] and
//! [`fnav_learning::checkpoint::read_info`] read them; [`write_policy`] writes the weights alone.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::path::Path;

use fnav_learning::burn::module::Module;
use fnav_learning::burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::Dtype;
use serde::{Deserialize, Serialize};

use crate::local::env::LocalVecEnv;
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::checkpoint::{
    FORMAT, Owned, bools, f32s, parse, prefixed_params, problem, read_f32s, read_file,
    write_tensors,
};
use fnav_learning::env::{ActionSpace, Actions, StepBuffers, VecEnv};
use fnav_learning::gae::gae;
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::optimizer::{Adam, AdamState};
use fnav_learning::params::{load_named_params, named_params};
use fnav_learning::policy::{DistParams, Policy, RecurrentState};
use fnav_learning::ppo::PpoConfig;
use fnav_learning::sharded::{sharded_gradients, split};
use fnav_learning::{Error, Result};

/// Settings of the imitation phase (`[imitation]` of `train local`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DaggerConfig {
    /// Env frames to roll out and label; 0 skips the phase (default: 600000).
    pub total_frames: u64,
    /// Steps per env per iteration (default: 64; with 16 envs, 1024 frames).
    pub num_steps: usize,
    /// BPTT sequence length; must divide `num_steps` (default: 16).
    pub seq_len: usize,
    /// Gradient steps per iteration (default: 1).
    pub updates_per_iter: usize,
    /// Sequences per gradient step (default: 64, i.e. 1024 frames at `seq_len` 16).
    pub minibatch_seqs: usize,
    /// Rollouts kept in the aggregation window, the newest included (default: 4).
    pub replay_iters: usize,
    /// Adam learning rate (default: 1e-3).
    pub learning_rate: f32,
    /// Anneal the learning rate linearly to 0 over `total_frames` (default: true).
    pub anneal_lr: bool,
    /// Global gradient-norm clip (default: 1.0).
    pub max_grad_norm: f32,
    /// Probability that the oracle drives a step at frame 0 (default: 1.0).
    pub expert_mix_start: f64,
    /// Frames over which that probability falls linearly to 0 (default: 100000).
    pub expert_mix_frames: u64,
    /// Weight of the value warm-up loss (default: 0.5).
    pub vf_coef: f32,
    /// Discount of the value targets (default: 0.99, PPO's).
    pub gamma: f32,
    /// GAE lambda of the value targets (default: 0.95).
    pub gae_lambda: f32,
    /// Seed of the mixing draws and minibatch choice (default: 1).
    pub seed: u64,
    /// Shards of each gradient step's sequences, differentiated side by side on rayon's
    /// threads and summed (default: 2; see [`fnav_learning::sharded`]). The result depends on
    /// this number (float rounding), never on the thread count; 1 is one pass.
    pub grad_shards: usize,
}

impl Default for DaggerConfig {
    fn default() -> Self {
        DaggerConfig {
            total_frames: 600_000,
            num_steps: 64,
            seq_len: 16,
            updates_per_iter: 1,
            minibatch_seqs: 64,
            replay_iters: 4,
            learning_rate: 1e-3,
            anneal_lr: true,
            max_grad_norm: 1.0,
            expert_mix_start: 1.0,
            expert_mix_frames: 100_000,
            vf_coef: 0.5,
            gamma: 0.99,
            gae_lambda: 0.95,
            seed: 1,
            grad_shards: 2,
        }
    }
}

impl DaggerConfig {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Config(format!("imitation: {m}")));
        if self.num_steps == 0 || self.seq_len == 0 || !self.num_steps.is_multiple_of(self.seq_len)
        {
            return bad("seq_len must be positive and divide num_steps");
        }
        if self.updates_per_iter == 0
            || self.minibatch_seqs == 0
            || self.replay_iters == 0
            || self.grad_shards == 0
        {
            return bad(
                "updates_per_iter, minibatch_seqs, replay_iters and grad_shards must be positive",
            );
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return bad("learning_rate must be positive");
        }
        if !(0.0..=1.0).contains(&self.expert_mix_start) {
            return bad("expert_mix_start must be in [0, 1]");
        }
        if self.max_grad_norm.is_nan()
            || self.max_grad_norm <= 0.0
            || self.vf_coef.is_nan()
            || self.vf_coef < 0.0
        {
            return bad("max_grad_norm must be positive and vf_coef non-negative");
        }
        if !(0.0..=1.0).contains(&self.gamma) || !(0.0..=1.0).contains(&self.gae_lambda) {
            return bad("gamma and gae_lambda must be in [0, 1]");
        }
        Ok(())
    }
}

/// One rollout, `[t * n + k]` per frame, cut into sequences by the caller.
struct Rollout {
    obs: Vec<f32>,
    starts: Vec<bool>,
    /// Oracle labels, 3 per frame.
    labels: Vec<bool>,
    returns: Vec<f32>,
    /// LSTM state `[seqs_per_env][n * hidden]` at each sequence start.
    h: Vec<Vec<f32>>,
    c: Vec<Vec<f32>>,
}

/// Sequences of the window as tensors: one gradient step's shard.
struct Shard {
    /// `[S, L, obs_dim]`.
    obs: Tensor<3>,
    /// `[S, L]` episode starts.
    starts: Tensor<2>,
    /// `[S * L, 3]` 0 on optimal actions, -1e9 elsewhere.
    mask: Tensor<2>,
    /// `[S * L]` value targets.
    returns: Tensor<1>,
    /// LSTM state at each sequence's start.
    state: RecurrentState,
}

impl Shard {
    /// Gathers sequences `chosen` (index `r * per_rollout + j * n + k`: rollout `r` of
    /// `window`, chunk `j`, env `k`) of length `l`.
    fn gather(
        window: &VecDeque<Rollout>,
        chosen: &[usize],
        per_rollout: usize,
        n: usize,
        d: usize,
        hidden: usize,
        l: usize,
        dev: &Device,
    ) -> Shard {
        let s = chosen.len();
        let mut obs = Vec::with_capacity(s * l * d);
        let mut starts = Vec::with_capacity(s * l);
        let mut mask = Vec::with_capacity(s * l * 3);
        let mut returns = Vec::with_capacity(s * l);
        let mut hs = Vec::with_capacity(s * hidden);
        let mut cs = Vec::with_capacity(s * hidden);
        for &u in chosen {
            let (r, rest) = (u / per_rollout, u % per_rollout);
            let (j, k) = (rest / n, rest % n);
            let ro = &window[r];
            hs.extend_from_slice(&ro.h[j][k * hidden..(k + 1) * hidden]);
            cs.extend_from_slice(&ro.c[j][k * hidden..(k + 1) * hidden]);
            for t in j * l..(j + 1) * l {
                let f = t * n + k;
                obs.extend_from_slice(&ro.obs[f * d..(f + 1) * d]);
                starts.push(if ro.starts[f] { 1.0f32 } else { 0.0 });
                let lab = &ro.labels[f * 3..f * 3 + 3];
                let any = lab.iter().any(|&b| b);
                // Unlabelled frames (none expected: the env restarts on reaching the goal)
                // get every action "right", which makes their loss exactly 0.
                for &b in lab {
                    mask.push(if b || !any { 0.0f32 } else { -1e9 });
                }
                returns.push(ro.returns[f]);
            }
        }
        let frames = s * l;
        Shard {
            obs: Tensor::from_data(TensorData::new(obs, [s, l, d]), dev),
            starts: Tensor::from_data(TensorData::new(starts, [s, l]), dev),
            mask: Tensor::from_data(TensorData::new(mask, [frames, 3]), dev),
            returns: Tensor::from_data(TensorData::new(returns, [frames]), dev),
            state: RecurrentState {
                h: Tensor::from_data(TensorData::new(hs, [s, hidden]), dev),
                c: Tensor::from_data(TensorData::new(cs, [s, hidden]), dev),
            },
        }
    }
}

/// The imitation loss of `policy` on `shard` (see the module docs) and its `[policy loss,
/// value loss]`, means over the shard's frames.
fn imitation_loss<P: Policy>(policy: &P, shard: Shard, vf_coef: f32) -> (Tensor<1>, Tensor<1>) {
    let [s, l, _] = shard.obs.dims();
    let frames = s * l;
    let out = policy.forward(shard.obs, shard.starts, Some(shard.state));
    let DistParams::Categorical { logits } = out.dist else {
        // Checked in `Imitator::new`: the local task is discrete. Were it not, a NaN loss
        // stops the run with a divergence error rather than a panic.
        let nan = out.value.mean().mul_scalar(f32::NAN);
        return (
            nan.clone(),
            Tensor::cat(vec![nan.clone().detach(), nan.detach()], 0),
        );
    };
    let lse = |x: Tensor<2>| {
        let m = x.clone().max_dim(1);
        (x - m.clone()).exp().sum_dim(1).log() + m
    };
    // -log P(optimal set) = lse(all logits) - lse(optimal logits).
    let ce = (lse(logits.clone()) - lse(logits + shard.mask)).reshape([frames]);
    let policy_loss = ce.mean();
    let value_loss = (out.value - shard.returns)
        .powi_scalar(2)
        .mean()
        .mul_scalar(0.5);
    let loss = policy_loss.clone() + value_loss.clone().mul_scalar(vf_coef);
    let stats = Tensor::cat(vec![policy_loss.detach(), value_loss.detach()], 0);
    (loss, stats)
}

/// What one iteration did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImitationStats {
    /// Iterations done, this one included.
    pub iteration: u64,
    /// Frames rolled out so far.
    pub frames: u64,
    /// Mean set cross-entropy of the iteration's gradient steps.
    pub policy_loss: f32,
    /// Mean value loss.
    pub value_loss: f32,
    /// Fraction of the rollout's student-driven steps whose action the oracle labels optimal.
    pub student_agreement: f64,
    /// Oracle mixing probability used.
    pub beta: f64,
    /// Learning rate used.
    pub learning_rate: f32,
    /// Episodes that ended in the rollout: (task return, length).
    pub episodes: Vec<(f32, u32)>,
    /// Seconds in the rollout and in the gradient steps.
    pub rollout_s: f64,
    /// Seconds in the gradient steps.
    pub train_s: f64,
}

/// The DAgger trainer of a recurrent local policy; see the module docs.
pub struct Imitator<P: Policy> {
    config: DaggerConfig,
    policy: P,
    env: LocalVecEnv,
    device: Device,
    optimizer: Adam,
    agent: Agent<P>,
    buffers: StepBuffers,
    next_starts: Vec<bool>,
    acted: Acted,
    window: VecDeque<Rollout>,
    frames: u64,
    iteration: u64,
}

fn derive(seed: u64, stream: u64) -> u64 {
    fnav_mapping::explorer::mix_seed(seed ^ 0x1417_a710, stream)
}

impl<P: Policy> Imitator<P> {
    /// A fresh run: resets `env` from the config's seed.
    pub fn new(
        config: DaggerConfig,
        policy: P,
        mut env: LocalVecEnv,
        device: Device,
    ) -> Result<Self> {
        config.validate()?;
        let spec = env.spec();
        if spec.obs_dim != policy.obs_dim() {
            return Err(Error::Mismatch(format!(
                "the env writes observations of {} values, the policy reads {}",
                spec.obs_dim,
                policy.obs_dim()
            )));
        }
        if policy.hidden_size().is_none() {
            return Err(Error::Config(
                "imitation: the policy must be recurrent".into(),
            ));
        }
        if policy.action_space() != (ActionSpace::Discrete { n: 3 }) {
            return Err(Error::Config(format!(
                "imitation: the policy must choose among the 3 moves, it has {:?}",
                policy.action_space()
            )));
        }
        let mut buffers = StepBuffers::new(&spec);
        env.reset(derive(config.seed, u64::MAX), &mut buffers)?;
        let agent = Agent::new(&policy, spec.num_envs);
        Ok(Imitator {
            next_starts: vec![true; spec.num_envs],
            config,
            agent,
            policy,
            env,
            device,
            optimizer: Adam::new(0.9, 0.999, 1e-5),
            buffers,
            acted: Acted::default(),
            window: VecDeque::new(),
            frames: 0,
            iteration: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &DaggerConfig {
        &self.config
    }

    /// The network being trained.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// Gives the network and the env back (to hand them to PPO).
    pub fn into_parts(self) -> (P, LocalVecEnv) {
        (self.policy, self.env)
    }

    /// The env.
    pub fn env(&self) -> &LocalVecEnv {
        &self.env
    }

    /// Frames rolled out so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Iterations done.
    pub fn iterations(&self) -> u64 {
        self.iteration
    }

    /// Whether `total_frames` are done.
    pub fn finished(&self) -> bool {
        self.frames >= self.config.total_frames
    }

    /// The oracle's mixing probability at `frames`.
    fn beta(&self) -> f64 {
        let c = &self.config;
        if c.expert_mix_frames == 0 {
            return 0.0;
        }
        let f = (self.frames as f64 / c.expert_mix_frames as f64).min(1.0);
        c.expert_mix_start * (1.0 - f)
    }

    /// One iteration: roll out and label, aggregate, take the gradient steps.
    pub fn iterate(&mut self) -> Result<ImitationStats> {
        let cfg = self.config.clone();
        let n = self.buffers.rewards.len();
        let d = self.policy.obs_dim();
        let hidden = self.policy.hidden_size().unwrap_or(0);
        let t_steps = cfg.num_steps;
        let mut rng = ChaCha8Rng::seed_from_u64(derive(cfg.seed, self.iteration));
        let beta = self.beta();
        let lr = if cfg.anneal_lr {
            let frac = 1.0 - self.frames as f64 / cfg.total_frames.max(1) as f64;
            (frac.max(0.0) * cfg.learning_rate as f64) as f32
        } else {
            cfg.learning_rate
        };

        // Rollout, labelled.
        let t0 = std::time::Instant::now();
        self.agent.set_policy(&self.policy);
        let frames = t_steps * n;
        let mut ro = Rollout {
            obs: Vec::with_capacity(frames * d),
            starts: Vec::with_capacity(frames),
            labels: Vec::with_capacity(frames * 3),
            returns: Vec::new(),
            h: Vec::new(),
            c: Vec::new(),
        };
        let mut rewards = vec![0.0f32; frames];
        let mut values = vec![0.0f32; frames];
        let mut dones = vec![false; frames];
        let mut actions = vec![0u32; n];
        let (mut student_steps, mut student_right) = (0u64, 0u64);
        let mut stats = ImitationStats {
            beta,
            learning_rate: lr,
            ..Default::default()
        };
        for t in 0..t_steps {
            if t % cfg.seq_len == 0 {
                let (h, c) = self
                    .agent
                    .state_host()
                    .unwrap_or_else(|| (vec![0.0; n * hidden], vec![0.0; n * hidden]));
                // Zero the state of envs whose next observation starts an episode, as the
                // network would.
                let (mut h, mut c) = (h, c);
                for k in 0..n {
                    if self.next_starts[k] {
                        h[k * hidden..(k + 1) * hidden].fill(0.0);
                        c[k * hidden..(k + 1) * hidden].fill(0.0);
                    }
                }
                ro.h.push(h);
                ro.c.push(c);
            }
            self.agent.act(
                &self.buffers.obs,
                &self.next_starts,
                None,
                ActMode::Deterministic,
                &mut rng,
                &mut self.acted,
            );
            ro.obs.extend_from_slice(&self.buffers.obs);
            ro.starts.extend_from_slice(&self.next_starts);
            values[t * n..(t + 1) * n].copy_from_slice(&self.acted.values);
            for (k, a) in actions.iter_mut().enumerate() {
                let labels = self.env.oracle_actions(k);
                ro.labels.extend_from_slice(&labels);
                let student = self.acted.discrete[k];
                let expert = rng.random_bool(beta);
                let good: Vec<u32> = (0..3u32).filter(|&i| labels[i as usize]).collect();
                *a = if expert && !good.is_empty() {
                    good[rng.random_range(0..good.len())]
                } else {
                    student_steps += 1;
                    student_right += labels.get(student as usize).copied().unwrap_or(false) as u64;
                    student
                };
            }
            self.buffers.episodes.clear();
            self.env
                .step(Actions::Discrete(&actions), &mut self.buffers)?;
            for k in 0..n {
                let done = self.buffers.terminated[k] || self.buffers.truncated[k];
                rewards[t * n + k] = self.buffers.rewards[k];
                dones[t * n + k] = done;
                self.next_starts[k] = done;
            }
            for ep in &self.buffers.episodes {
                stats.episodes.push((ep.episode_return, ep.length));
            }
        }
        let last_values = self.agent.values(&self.buffers.obs, &self.next_starts);
        let (_, returns) = gae(
            &rewards,
            &values,
            &dones,
            &last_values,
            cfg.gamma,
            cfg.gae_lambda,
        );
        ro.returns = returns;
        self.frames += frames as u64;
        self.iteration += 1;
        stats.student_agreement = if student_steps > 0 {
            student_right as f64 / student_steps as f64
        } else {
            f64::NAN
        };
        self.window.push_back(ro);
        while self.window.len() > cfg.replay_iters {
            self.window.pop_front();
        }
        stats.rollout_s = t0.elapsed().as_secs_f64();

        // Gradient steps on sequences drawn from the window.
        let t1 = std::time::Instant::now();
        let seqs_per_env = t_steps / cfg.seq_len;
        let per_rollout = seqs_per_env * n;
        let total = per_rollout * self.window.len();
        let (mut pl, mut vl) = (0.0f64, 0.0f64);
        for _ in 0..cfg.updates_per_iter {
            let mut chosen: Vec<usize> = (0..total).collect();
            // Partial Fisher-Yates: the first `take` entries are a uniform sample.
            let take = cfg.minibatch_seqs.min(total);
            for i in 0..take {
                let j = rng.random_range(i..total);
                chosen.swap(i, j);
            }
            chosen.truncate(take);
            let [p, v] = self.train_step(&chosen, per_rollout, n, d, hidden, lr);
            // A NaN loss poisons every later step: stop before the caller validates or saves
            // (issue 16, as PPO does).
            if !(p.is_finite() && v.is_finite()) {
                return Err(Error::Diverged(format!(
                    "imitation iteration {}: the loss is not finite (policy {p}, value {v}); \
                     lower imitation.learning_rate or max_grad_norm",
                    self.iteration + 1
                )));
            }
            pl += p as f64;
            vl += v as f64;
        }
        stats.policy_loss = (pl / cfg.updates_per_iter as f64) as f32;
        stats.value_loss = (vl / cfg.updates_per_iter as f64) as f32;
        stats.train_s = t1.elapsed().as_secs_f64();
        stats.iteration = self.iteration;
        stats.frames = self.frames;
        Ok(stats)
    }

    /// One gradient step on sequences `chosen` (index `r * per_rollout + j * n + k`: rollout
    /// `r` of the window, chunk `j`, env `k`), in `grad_shards` shards side by side; returns
    /// `[policy loss, value loss]`.
    fn train_step(
        &mut self,
        chosen: &[usize],
        per_rollout: usize,
        n: usize,
        d: usize,
        hidden: usize,
        lr: f32,
    ) -> [f32; 2] {
        let (l, vf_coef) = (self.config.seq_len, self.config.vf_coef);
        let (window, dev) = (&self.window, &self.device);
        let loss = |policy: &P, part: &[usize]| {
            let shard = Shard::gather(window, part, per_rollout, n, d, hidden, l, dev);
            imitation_loss(policy, shard, vf_coef)
        };
        let (mut grads, stats) =
            sharded_gradients(&self.policy, split(chosen, self.config.grad_shards), loss);
        clip_global_norm(&self.policy, &mut grads, self.config.max_grad_norm);
        let policy = self.policy.clone();
        self.policy = self.optimizer.step(lr, policy, grads);
        let v = stats.into_data().try_to_vec::<f32>().unwrap_or_default();
        [v[0], v[1]]
    }

    /// Writes the run's state to `path` atomically (see the module docs); `ppo` is stored as
    /// the file's `ppo_config` so checkpoint readers accept it, `extra` as `extra.*`.
    pub fn save(
        &self,
        path: &Path,
        ppo: &PpoConfig,
        extra: &BTreeMap<String, String>,
    ) -> Result<()> {
        let mut tensors = Vec::new();
        for p in named_params(&self.policy) {
            tensors.push(f32s(format!("policy.{}", p.name), p.shape, &p.values));
        }
        let adam = self.optimizer.state();
        for (name, m, v) in &adam.moments {
            tensors.push(f32s(format!("adam.m.{name}"), vec![m.len()], m));
            tensors.push(f32s(format!("adam.v.{name}"), vec![v.len()], v));
        }
        tensors.push(f32s(
            "imitation.obs".into(),
            vec![self.buffers.obs.len()],
            &self.buffers.obs,
        ));
        tensors.push(bools("imitation.next_starts".into(), &self.next_starts));
        if let Some((h, c)) = self.agent.state_host() {
            tensors.push(f32s("imitation.lstm_h".into(), vec![h.len()], &h));
            tensors.push(f32s("imitation.lstm_c".into(), vec![c.len()], &c));
        }
        if let Some(state) = self.env.save_state() {
            tensors.push(Owned {
                name: "env.state".into(),
                dtype: Dtype::U8,
                shape: vec![state.len()],
                bytes: state,
            });
        }
        let mut meta = base_meta(path, ppo, self.frames, self.iteration, extra)?;
        meta.insert("adam_step".into(), adam.step.to_string());
        meta.insert("extra.phase".into(), "imitation".into());
        let config = serde_json::to_string(&self.config)
            .map_err(|e| problem(path, format!("cannot encode the imitation config: {e}")))?;
        meta.insert("imitation_config".into(), config);
        write_tensors(path, &tensors, meta)
    }

    /// Continues the run saved at `path`: `policy` must have the saved shape and `env` be a
    /// fresh env of the same settings. Errors name the file.
    pub fn resume(path: &Path, policy: P, env: LocalVecEnv, device: Device) -> Result<Self> {
        let bytes = read_file(path)?;
        let (tensors, meta) = parse(path, &bytes)?;
        let config: DaggerConfig = meta
            .get("imitation_config")
            .ok_or_else(|| problem(path, "not an imitation checkpoint (no `imitation_config`)"))
            .and_then(|j| {
                serde_json::from_str(j)
                    .map_err(|e| problem(path, format!("`imitation_config` is invalid: {e}")))
            })?;
        let policy = load_named_params(policy, prefixed_params(path, &tensors, "policy.")?)
            .map_err(|e| problem(path, e))?;
        let mut me = Imitator::new(config, policy, env, device.clone())?;
        let mut v: BTreeMap<String, Vec<f32>> = prefixed_params(path, &tensors, "adam.v.")?
            .into_iter()
            .map(|p| (p.name, p.values))
            .collect();
        let mut moments = Vec::new();
        for p in prefixed_params(path, &tensors, "adam.m.")? {
            let vv = v
                .remove(&p.name)
                .ok_or_else(|| problem(path, format!("`adam.v.{}` is missing", p.name)))?;
            moments.push((p.name, p.values, vv));
        }
        let num = |k: &str| -> Result<u64> {
            meta.get(k)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| problem(path, format!("metadata `{k}` is missing or invalid")))
        };
        me.optimizer.load_state(
            AdamState {
                step: num("adam_step")?,
                moments,
            },
            &device,
        );
        me.frames = num("global_step")?;
        me.iteration = num("update")?;
        let n = me.next_starts.len();
        let get_f32 = |name: &str, len: usize| -> Result<Vec<f32>> {
            let view = tensors
                .tensor(name)
                .map_err(|_| problem(path, format!("tensor `{name}` is missing")))?;
            let vals = read_f32s(&view).filter(|v| v.len() == len).ok_or_else(|| {
                problem(
                    path,
                    format!("`{name}` is not {len} f32 values for this env"),
                )
            })?;
            Ok(vals)
        };
        let state = tensors
            .tensor("env.state")
            .map_err(|_| problem(path, "tensor `env.state` is missing"))?;
        me.env.load_state(state.data())?;
        me.buffers.obs = get_f32("imitation.obs", me.buffers.obs.len())?;
        let starts = tensors
            .tensor("imitation.next_starts")
            .map_err(|_| problem(path, "tensor `imitation.next_starts` is missing"))?;
        if starts.data().len() != n {
            return Err(problem(
                path,
                "`imitation.next_starts` does not match this env",
            ));
        }
        me.next_starts = starts.data().iter().map(|&b| b != 0).collect();
        if let Some(h) = me.policy.hidden_size() {
            let hs = get_f32("imitation.lstm_h", n * h)?;
            let cs = get_f32("imitation.lstm_c", n * h)?;
            me.agent.set_policy(&me.policy);
            me.agent.set_state_host(hs, cs);
        }
        Ok(me)
    }
}

/// Writes `policy`'s weights alone to `path` atomically, in the checkpoint format (so
/// [`fnav_learning::checkpoint::load_policy`] and `read_info` read it): `policy.*` tensors, the
/// format tag, `ppo_config`, `global_step`, `update` and `extra.*` metadata. For shipping a
/// trained network: a few MB instead of the whole training state.
pub fn write_policy<M: Module>(
    path: &Path,
    policy: &M,
    ppo: &PpoConfig,
    step: u64,
    update: u64,
    extra: &BTreeMap<String, String>,
) -> Result<()> {
    let tensors: Vec<Owned> = named_params(policy)
        .into_iter()
        .map(|p| f32s(format!("policy.{}", p.name), p.shape, &p.values))
        .collect();
    let meta = base_meta(path, ppo, step, update, extra)?;
    write_tensors(path, &tensors, meta)
}

fn base_meta(
    path: &Path,
    ppo: &PpoConfig,
    step: u64,
    update: u64,
    extra: &BTreeMap<String, String>,
) -> Result<HashMap<String, String>> {
    let mut meta = HashMap::new();
    meta.insert("format".to_string(), FORMAT.to_string());
    let config = serde_json::to_string(ppo)
        .map_err(|e| problem(path, format!("cannot encode the config: {e}")))?;
    meta.insert("ppo_config".into(), config);
    meta.insert("global_step".into(), step.to_string());
    meta.insert("update".into(), update.to_string());
    for (k, v) in extra {
        meta.insert(format!("extra.{k}"), v.clone());
    }
    Ok(meta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::local::env::evaluate;
    use crate::local::env::learning_test::{small_net, two_rooms_setup};
    use fnav_tasks::SubmapSource;
    use fnav_tasks::local_task::{EvalSummary, LocalTaskConfig};

    fn greedy(
        policy: &fnav_learning::nets::ConvLstmPolicy,
        src: &SubmapSource,
        task: &LocalTaskConfig,
    ) -> EvalSummary {
        EvalSummary::of(
            &crate::local::eval::play(Some(policy), src, task, 200, 16, 5, |_, _, _| {}).unwrap(),
        )
    }

    /// The short run both tests below start from: 40960 frames, 32-step rollouts, two updates
    /// of 16 sequences of 16 steps per iteration.
    fn short_run() -> DaggerConfig {
        DaggerConfig {
            total_frames: 40_960,
            num_steps: 32,
            seq_len: 16,
            updates_per_iter: 2,
            minibatch_seqs: 16,
            ..DaggerConfig::default()
        }
    }

    /// The gradient steps' shards run side by side on rayon's threads and are summed in shard
    /// order: a few iterations give the same weights on 1 and 2 threads, bit for bit.
    #[test]
    fn the_thread_count_changes_no_bit() {
        let (source, task, cur) = two_rooms_setup();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let env =
                        crate::local::env::local_env(source.clone(), task.clone(), &cur, 0.01)
                            .unwrap();
                    let device = fnav_learning::default_device();
                    let cfg = DaggerConfig {
                        grad_shards: 3,
                        ..short_run()
                    };
                    let mut im =
                        Imitator::new(cfg, small_net().init(&device, 3).unwrap(), env, device)
                            .unwrap();
                    for _ in 0..3 {
                        im.iterate().unwrap();
                    }
                    named_params(im.policy())
                })
        };
        let one = run(1);
        assert_eq!(one, run(2));
    }

    /// A learning rate that blows the weights up stops imitation with "diverged" instead of
    /// training on NaNs into the checkpoints (issue 16).
    #[test]
    fn imitation_divergence_is_an_error() {
        let (source, task, cur) = two_rooms_setup();
        let env = crate::local::env::local_env(source, task, &cur, 0.01).unwrap();
        let device = fnav_learning::default_device();
        let cfg = DaggerConfig {
            learning_rate: 1e30,
            max_grad_norm: 1e30,
            ..short_run()
        };
        let mut im =
            Imitator::new(cfg, small_net().init(&device, 3).unwrap(), env, device).unwrap();
        let err = (0..20)
            .find_map(|_| im.iterate().err())
            .expect("a learning rate of 1e30 must diverge within 20 iterations");
        assert!(err.to_string().contains("not finite"), "{err}");
    }

    /// On a tiny submap a short DAgger run drives to goals near-optimally, far beyond what a
    /// random policy (measured here, on the same episodes) manages; the run's file resumes to
    /// the same network and progress, and the weights-only export loads back bit for bit.
    #[test]
    fn short_imitation_beats_a_random_policy_and_resumes() {
        let (source, task, cur) = two_rooms_setup();
        let env =
            || crate::local::env::local_env(source.clone(), task.clone(), &cur, 0.01).unwrap();
        let net = small_net();
        let device = fnav_learning::default_device();
        let cfg = DaggerConfig {
            replay_iters: 4,
            learning_rate: 3e-3,
            expert_mix_frames: 8_000,
            ..short_run()
        };
        let started = std::time::Instant::now();
        let mut im =
            Imitator::new(cfg, net.init(&device, 3).unwrap(), env(), device.clone()).unwrap();
        while !im.finished() {
            im.iterate().unwrap();
        }
        let learned = greedy(im.policy(), &source, &task);
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let random = EvalSummary::of(
            &evaluate(
                &source,
                &task,
                200,
                16,
                |_, _, acts| acts.extend((0..16).map(|_| rng.random_range(0..3u32))),
                |_, _, _| {},
            )
            .unwrap(),
        );
        eprintln!(
            "after {} frames in {:.1} s: learned success {:.3} spl {:.3}, random success {:.3} spl {:.3}",
            im.frames(),
            started.elapsed().as_secs_f64(),
            learned.success_rate,
            learned.spl,
            random.success_rate,
            random.spl
        );
        assert!(
            learned.success_rate >= 0.9 && learned.success_rate >= random.success_rate + 0.3,
            "learned {learned:?} vs random {random:?}"
        );
        assert!(
            learned.spl >= 0.8 && learned.spl > random.spl + 0.3,
            "{learned:?}"
        );

        // Save, resume, compare.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("last.safetensors");
        let ppo = PpoConfig::default();
        im.save(&path, &ppo, &BTreeMap::new()).unwrap();
        let back =
            Imitator::resume(&path, net.init(&device, 9).unwrap(), env(), device.clone()).unwrap();
        assert_eq!(
            (back.frames(), back.iterations()),
            (im.frames(), im.iterations())
        );
        let a = named_params(im.policy());
        assert_eq!(a, named_params(back.policy()));
        let w = dir.path().join("w.safetensors");
        write_policy(&w, im.policy(), &ppo, 7, 1, &BTreeMap::new()).unwrap();
        let loaded =
            fnav_learning::checkpoint::load_policy(&w, net.init(&device, 9).unwrap()).unwrap();
        assert_eq!(a, named_params(&loaded));
        assert_eq!(
            fnav_learning::checkpoint::read_info(&w)
                .unwrap()
                .global_step,
            7
        );
        assert!(Imitator::resume(&w, net.init(&device, 9).unwrap(), env(), device).is_err());
    }
}
