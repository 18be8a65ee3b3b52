//! The global frontier-proposal task (`fnav_tasks::global_task`) as a [`VecEnv`], and the paper's
//! evaluation protocol (DESIGN.md, "Paper evaluation protocol") over any proposer.
//!
//! **Training env.** [`GlobalVecEnv`] steps `N` [`GlobalTask`]s in parallel (rayon), one
//! proposal each per step: the action is the continuous polar `(u, v)` (clipped by the task),
//! the observation the task's [`GlobalObs`](fnav_tasks::global_task::GlobalObs) layout, the
//! reward the task's. An episode ends *terminated* when covered and *truncated* at
//! `max_proposals`; the env then resets itself on its next training seed. Training layouts come
//! from [`train_layout_seed`]: env `i`'s `k`-th episode after `reset(S)` uses layout
//! `(S + i + k * N) mod 90000`, so training never touches the validation seeds (90000-99999) or
//! the evaluation seeds (100000 and above).
//!
//! The env does not save its state: a resumed run starts fresh episodes (the trainer resets it
//! with a seed derived from the master seed and the update index), so a resumed run is seeded
//! and reproducible but not bit-identical to an uninterrupted one.
//!
//! **Protocol.** [`evaluate`] runs episodes on consecutive seeds `S, S + 1, ...` (several at
//! once, in lock step, for batched inference) and accounts them in seed order exactly as if they
//! had run back to back: with a proposal budget, episodes count while the running total of
//! proposals stays within it, and the episode in progress when it is reached is dropped; an
//! episode that hit `max_proposals` uncovered counts as not covered. The summary's means are
//! over covered episodes; the episode reward is `1 - 0.9 * proposals / max_proposals`.

use std::collections::BTreeMap;

use fnav_mapping::Frontiers;
use fnav_tasks::global_task::{GlobalConfig, GlobalTask, ProposalOutcome};
use rayon::prelude::*;
use serde::Serialize;

use std::path::Path;

use burn::tensor::Device;
use safetensors::tensor::TensorView;

use crate::env::{ActionSpace, Actions, EnvSpec, EpisodeEnd, StepBuffers, VecEnv};
use crate::policy::Policy;
use crate::ppo::{PpoConfig, Trainer};
use crate::{Error, Result};

/// Layout seeds reserved for training: `0..TRAIN_SEEDS` (validation starts at 90000).
pub const TRAIN_SEEDS: u64 = 90_000;

/// First validation seed (best-checkpoint selection; training never uses 90000-99999).
pub const VALIDATION_SEED: u64 = 90_000;

/// The layout seed of env `env`'s `episode`-th episode (0-based) after a reset with `seed`, for
/// `num_envs` envs: `(seed + env + episode * num_envs) mod 90000`.
pub fn train_layout_seed(seed: u64, env: usize, episode: u64, num_envs: usize) -> u64 {
    let k = (env as u64).wrapping_add(episode.wrapping_mul(num_envs as u64));
    (seed % TRAIN_SEEDS + k % TRAIN_SEEDS) % TRAIN_SEEDS
}

/// A step's outcome and, when its episode ended, (return, length, covered).
type Stepped = (ProposalOutcome, Option<(f32, u32, bool)>);

struct Slot {
    task: GlobalTask,
    /// Episodes started since the last reset (the current one included).
    episodes: u64,
    ret: f64,
}

/// `N` global tasks stepped together for PPO; see the module docs.
pub struct GlobalVecEnv {
    slots: Vec<Slot>,
    obs_dim: usize,
    seed: u64,
    parallel: bool,
    /// Episodes that ended since construction.
    pub episodes_ended: u64,
    /// Of those, covered ones.
    pub episodes_covered: u64,
    /// Sum of proposals over the covered episodes.
    pub covered_proposals: u64,
    /// Low-level steps taken since construction, over all envs.
    pub low_level_steps: u64,
}

impl GlobalVecEnv {
    /// `num_envs` tasks with settings `cfg` (validated); call [`VecEnv::reset`] first (the
    /// trainer does).
    pub fn new(cfg: &GlobalConfig, num_envs: usize) -> Result<Self> {
        if num_envs == 0 {
            return Err(Error::Config(
                "global env: num_envs must be at least 1".into(),
            ));
        }
        let task = GlobalTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
        let obs_dim = task.obs_layout().len();
        let slots = (0..num_envs)
            .map(|_| Slot {
                task: task.clone(),
                episodes: 0,
                ret: 0.0,
            })
            .collect();
        Ok(Self {
            slots,
            obs_dim,
            seed: 0,
            parallel: num_envs > 1,
            episodes_ended: 0,
            episodes_covered: 0,
            covered_proposals: 0,
            low_level_steps: 0,
        })
    }

    /// Steps envs one after another instead of with rayon (for timing comparisons).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// The tasks, e.g. to read low-level step counts.
    pub fn tasks(&self) -> impl Iterator<Item = &GlobalTask> {
        self.slots.iter().map(|s| &s.task)
    }
}

impl VecEnv for GlobalVecEnv {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.slots.len(),
            obs_dim: self.obs_dim,
            action_space: ActionSpace::Continuous { dim: 2 },
            action_masks: false,
        }
    }

    fn reset(&mut self, seed: u64, buf: &mut StepBuffers) -> Result<()> {
        self.seed = seed;
        let n = self.slots.len();
        let d = self.obs_dim;
        for (i, (slot, obs)) in self.slots.iter_mut().zip(buf.obs.chunks_mut(d)).enumerate() {
            slot.task.reset(train_layout_seed(seed, i, 0, n));
            slot.episodes = 1;
            slot.ret = 0.0;
            slot.task.write_obs(obs);
        }
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        let Actions::Continuous(a) = actions else {
            return Err(Error::Env(
                "the global task takes continuous actions".into(),
            ));
        };
        let n = self.slots.len();
        if a.len() != 2 * n {
            return Err(Error::Env(format!(
                "expected {} action values, got {}",
                2 * n,
                a.len()
            )));
        }
        let (seed, d) = (self.seed, self.obs_dim);
        // One proposal per env; an ended episode resets on its next training seed and writes
        // the first observation of the new one.
        let step_one = |(i, (slot, obs)): (usize, (&mut Slot, &mut [f32]))| {
            let out = slot.task.step_polar(a[2 * i] as f64, a[2 * i + 1] as f64);
            slot.ret += out.reward;
            let ended = (out.covered || out.truncated)
                .then(|| (slot.ret as f32, slot.task.proposals(), out.covered));
            if ended.is_some() {
                slot.task
                    .reset(train_layout_seed(seed, i, slot.episodes, n));
                slot.episodes += 1;
                slot.ret = 0.0;
            }
            slot.task.write_obs(obs);
            (out, ended)
        };
        let results: Vec<Stepped> = if self.parallel {
            self.slots
                .par_iter_mut()
                .zip(buf.obs.par_chunks_mut(d))
                .enumerate()
                .map(step_one)
                .collect()
        } else {
            self.slots
                .iter_mut()
                .zip(buf.obs.chunks_mut(d))
                .enumerate()
                .map(step_one)
                .collect()
        };
        for (i, (out, ended)) in results.into_iter().enumerate() {
            buf.rewards[i] = out.reward as f32;
            self.low_level_steps += out.steps as u64;
            buf.terminated[i] = out.covered;
            buf.truncated[i] = out.truncated;
            if let Some((ret, length, covered)) = ended {
                self.episodes_ended += 1;
                if covered {
                    self.episodes_covered += 1;
                    self.covered_proposals += length as u64;
                }
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: ret,
                    length,
                });
            }
        }
        Ok(())
    }
}

/// Resumes a run from `path` like [`Trainer::resume`], but with `total_timesteps` replacing
/// the saved value (to extend a finished run). The learning rate schedule then anneals over the
/// new total from the update reached, so it steps up once when the total grows.
pub fn resume_with_total<P: Policy, E: VecEnv>(
    path: &Path,
    total_timesteps: u64,
    policy: P,
    env: E,
    device: Device,
) -> Result<Trainer<P, E>> {
    let info = crate::checkpoint::read_info(path)?;
    if info.config.total_timesteps == total_timesteps {
        return Trainer::resume(path, policy, env, device);
    }
    let bytes = crate::checkpoint::read_file(path)?;
    let bad = |e: String| crate::checkpoint::problem(path, e);
    let (tensors, mut meta) = crate::checkpoint::read_safetensors(path, &bytes)?;
    let config = PpoConfig {
        total_timesteps,
        ..info.config
    };
    meta.insert(
        "ppo_config".into(),
        serde_json::to_string(&config).map_err(|e| bad(e.to_string()))?,
    );
    let views: Vec<(String, TensorView<'_>)> = tensors.tensors();
    let rewritten = crate::checkpoint::serialize(views, Some(meta)).map_err(bad)?;
    let tmp = path.with_extension(format!("resume-{}.tmp", std::process::id()));
    crate::checkpoint::write_atomically(&tmp, &rewritten)?;
    let trainer = Trainer::resume(&tmp, policy, env, device);
    let _ = std::fs::remove_file(&tmp);
    trainer
}

/// Copies checkpoint `src` to `dst` with only the network (`policy.*` tensors) and the
/// metadata: what evaluation and shipping need (about a third of the size: no Adam moments, no
/// trainer state). The result loads with [`load_policy`](crate::checkpoint::load_policy) and
/// [`read_info`](crate::checkpoint::read_info), not with [`Trainer::resume`].
pub fn export_policy(src: &Path, dst: &Path) -> Result<()> {
    crate::checkpoint::read_info(src)?;
    let bytes = crate::checkpoint::read_file(src)?;
    let (tensors, meta) = crate::checkpoint::read_safetensors(src, &bytes)?;
    let bad = |e: String| crate::checkpoint::problem(src, e);
    let views: Vec<(String, TensorView<'_>)> = tensors
        .tensors()
        .into_iter()
        .filter(|(name, _)| name.starts_with("policy."))
        .collect();
    let out = crate::checkpoint::serialize(views, Some(meta)).map_err(bad)?;
    crate::checkpoint::write_atomically(dst, &out)
}

/// What a proposer does for one env on one decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Choice {
    /// A polar action `(u, v)` (clipped by the task).
    Polar(f32, f32),
    /// Propose the target of the nearest frontier cluster (DESIGN.md's `nearest-frontier`
    /// proposer); with no frontier left, the agent's own cell (wasted).
    NearestFrontier,
    /// Propose this canvas cell (the frontier-selection policy's pick, see
    /// [`evaluate_tasks`]).
    Target(fnav_world::Pos),
}

/// How long [`evaluate`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    /// The paper's protocol: episodes back to back until this many proposals in total.
    Proposals(u64),
    /// Exactly this many complete episodes (the figure-9 histograms: 100).
    Episodes(usize),
}

/// One evaluation episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// Its layout seed.
    pub seed: u64,
    /// Whether it reached the coverage threshold within `max_proposals`.
    pub covered: bool,
    /// Proposals made.
    pub proposals: u32,
    /// Of those, used ones.
    pub used: u32,
    /// Low-level steps taken.
    pub steps: u32,
}

/// The protocol's report (DESIGN.md): counted episodes, covered ones, and means over covered.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProtocolSummary {
    /// Proposals made by the counted episodes (at most the budget).
    pub proposals: u64,
    /// Counted episodes that were covered.
    pub episodes_covered: usize,
    /// Mean of `1 - 0.9 * proposals / max_proposals` over covered episodes (0 if none).
    pub mean_reward: f64,
    /// Mean proposals per covered episode (0 if none).
    pub proposals_per_episode_mean: f64,
    /// Mean used proposals per covered episode (0 if none).
    pub used_per_episode_mean: f64,
    /// Mean low-level steps per covered episode (0 if none).
    pub steps_per_episode_mean: f64,
    /// Every counted episode, in seed order.
    pub episodes: Vec<EpisodeResult>,
}

impl ProtocolSummary {
    /// Summarises counted episodes (in seed order), `max_proposals` being the episode cap.
    pub fn from_episodes(episodes: Vec<EpisodeResult>, max_proposals: u32) -> Self {
        let covered: Vec<&EpisodeResult> = episodes.iter().filter(|e| e.covered).collect();
        let k = covered.len();
        let mean = |f: &dyn Fn(&EpisodeResult) -> f64| {
            if k == 0 {
                0.0
            } else {
                covered.iter().map(|e| f(e)).sum::<f64>() / k as f64
            }
        };
        ProtocolSummary {
            proposals: episodes.iter().map(|e| e.proposals as u64).sum(),
            episodes_covered: k,
            mean_reward: mean(&|e| 1.0 - 0.9 * e.proposals as f64 / max_proposals as f64),
            proposals_per_episode_mean: mean(&|e| e.proposals as f64),
            used_per_episode_mean: mean(&|e| e.used as f64),
            steps_per_episode_mean: mean(&|e| e.steps as f64),
            episodes,
        }
    }

    /// Ranks validation results: more covered episodes first, then higher mean reward.
    pub fn better_than(&self, other: &ProtocolSummary) -> bool {
        (self.episodes_covered, self.mean_reward) > (other.episodes_covered, other.mean_reward)
    }
}

struct EvalSlot {
    task: GlobalTask,
    frontiers: Frontiers,
    /// Episode index (seed = start + index).
    episode: u64,
}

/// Runs the protocol from layout seed `seed` with `parallel` episodes in lock step.
///
/// `choose(obs, starts, out)` fills one [`Choice`] per slot from the observations
/// `obs` (`[parallel * obs_dim]`, [`GlobalTask::write_obs`] layout) and `starts` (the slot's
/// observation begins an episode). The result depends on `parallel` only through the order in
/// which a stochastic `choose` draws its random numbers.
pub fn evaluate(
    cfg: &GlobalConfig,
    seed: u64,
    budget: Budget,
    parallel: usize,
    mut choose: impl FnMut(&[f32], &[bool], &mut [Choice]),
) -> Result<ProtocolSummary> {
    let d = GlobalTask::new(cfg.clone())
        .map_err(|e| Error::Config(e.to_string()))?
        .obs_layout()
        .len();
    let mut obs = vec![0.0f32; parallel.max(1) * d];
    evaluate_tasks(cfg, seed, budget, parallel, |tasks, starts, out| {
        for (task, o) in tasks.iter().zip(obs.chunks_mut(d)) {
            task.write_obs(o);
        }
        choose(&obs[..tasks.len() * d], starts, out)
    })
}

/// [`evaluate`] for proposers that read the tasks themselves rather than their observation
/// vectors (the frontier-selection policy reads the observed map and its frontiers):
/// `choose(tasks, starts, out)` sees every slot's task in its state before the proposal.
pub fn evaluate_tasks(
    cfg: &GlobalConfig,
    seed: u64,
    budget: Budget,
    parallel: usize,
    mut choose: impl FnMut(&[&GlobalTask], &[bool], &mut [Choice]),
) -> Result<ProtocolSummary> {
    let parallel = parallel.max(1);
    let template = GlobalTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
    let mut slots: Vec<EvalSlot> = (0..parallel as u64)
        .map(|k| {
            let mut task = template.clone();
            task.reset(seed + k);
            EvalSlot {
                task,
                frontiers: Frontiers::new(),
                episode: k,
            }
        })
        .collect();
    let mut next_episode = parallel as u64;
    let mut done: BTreeMap<u64, EpisodeResult> = BTreeMap::new();
    let mut starts = vec![true; parallel];
    let mut choices = vec![Choice::Polar(0.0, 0.0); parallel];
    loop {
        if let Some(counted) = finished(&done, &slots, budget) {
            let episodes: Vec<EpisodeResult> = done.into_values().take(counted).collect();
            return Ok(ProtocolSummary::from_episodes(episodes, cfg.max_proposals));
        }
        let tasks: Vec<&GlobalTask> = slots.iter().map(|s| &s.task).collect();
        choose(&tasks, &starts, &mut choices);
        let ended: Vec<Option<EpisodeResult>> = slots
            .par_iter_mut()
            .zip(choices.par_iter())
            .map(|(slot, &choice)| {
                let out = match choice {
                    Choice::Polar(u, v) => slot.task.step_polar(u as f64, v as f64),
                    Choice::NearestFrontier => {
                        let g = slot
                            .task
                            .nearest_frontier_target(&mut slot.frontiers)
                            .unwrap_or(slot.task.executor().map().agent().pos);
                        slot.task.propose(g)
                    }
                    Choice::Target(g) => slot.task.propose(g),
                };
                (out.covered || out.truncated).then(|| EpisodeResult {
                    seed: seed + slot.episode,
                    covered: out.covered,
                    proposals: slot.task.proposals(),
                    used: slot.task.used(),
                    steps: slot.task.steps(),
                })
            })
            .collect();
        for (k, result) in ended.into_iter().enumerate() {
            starts[k] = result.is_some();
            if let Some(r) = result {
                done.insert(slots[k].episode, r);
                let slot = &mut slots[k];
                slot.episode = next_episode;
                slot.task.reset(seed + next_episode);
                next_episode += 1;
            }
        }
        if next_episode > seed.saturating_add(10_000_000) {
            return Err(Error::Env(
                "evaluation ran past ten million episodes".into(),
            ));
        }
    }
}

/// `Some(number of counted episodes)` once the protocol's outcome is known.
fn finished(
    done: &BTreeMap<u64, EpisodeResult>,
    slots: &[EvalSlot],
    budget: Budget,
) -> Option<usize> {
    match budget {
        Budget::Episodes(n) => {
            let prefix = done
                .keys()
                .enumerate()
                .take_while(|&(i, &k)| i as u64 == k)
                .count();
            (prefix >= n).then_some(n)
        }
        Budget::Proposals(b) => {
            let mut total = 0u64;
            let mut m = 0u64;
            for (&k, r) in done {
                if k != m {
                    break;
                }
                let next = total + r.proposals as u64;
                if next > b {
                    return Some(m as usize);
                }
                total = next;
                m += 1;
                if total == b {
                    return Some(m as usize);
                }
            }
            // Episode m is in flight: once its proposals so far pass the budget it is the
            // one in progress when the budget is reached.
            slots
                .iter()
                .find(|s| s.episode == m)
                .filter(|s| total + s.task.proposals() as u64 >= b)
                .map(|_| m as usize)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_seeds_stay_below_validation() {
        for (s, i, k) in [
            (1u64, 0usize, 0u64),
            (89_999, 7, 3),
            (u64::MAX, 3, u64::MAX / 2),
        ] {
            assert!(train_layout_seed(s, i, k, 8) < VALIDATION_SEED);
        }
        assert_eq!(train_layout_seed(5, 2, 1, 8), 15);
        assert_eq!(train_layout_seed(89_999, 1, 0, 8), 0);
    }

    #[test]
    fn vec_env_steps_resets_and_reports_episodes() {
        let cfg = GlobalConfig {
            max_proposals: 5,
            ..GlobalConfig::default()
        };
        let mut env = GlobalVecEnv::new(&cfg, 3).unwrap();
        let spec = env.spec();
        let mut buf = StepBuffers::new(&spec);
        env.reset(7, &mut buf).unwrap();
        assert!(buf.obs.iter().any(|&x| x != 0.0));
        // u = -1: radius 0, the own cell, always wasted: truncation after 5 proposals.
        let acts = vec![-1.0f32, 0.0, -1.0, 0.0, -1.0, 0.0];
        for t in 0..5 {
            buf.episodes.clear();
            env.step(Actions::Continuous(&acts), &mut buf).unwrap();
            assert_eq!(buf.truncated, vec![t == 4; 3]);
        }
        assert_eq!(buf.episodes.len(), 3);
        assert_eq!(buf.episodes[0].length, 5);
        assert_eq!(env.episodes_ended, 3);
        assert_eq!(env.episodes_covered, 0);
        assert_eq!(
            env.slots[1].task.executor().seed(),
            train_layout_seed(7, 1, 1, 3)
        );
    }

    #[test]
    fn protocol_counts_in_seed_order_whatever_the_parallelism() {
        let cfg = GlobalConfig::default();
        let nf = |_: &[f32], _: &[bool], out: &mut [Choice]| out.fill(Choice::NearestFrontier);
        let a = evaluate(&cfg, 100_000, Budget::Proposals(120), 1, nf).unwrap();
        let b = evaluate(&cfg, 100_000, Budget::Proposals(120), 4, nf).unwrap();
        assert_eq!(a, b);
        assert!(a.proposals <= 120 && a.episodes_covered >= 3, "{a:?}");
        assert_eq!(a.episodes[0].seed, 100_000);
        let total: u64 = a.episodes.iter().map(|e| e.proposals as u64).sum();
        assert_eq!(total, a.proposals);
        let e = evaluate(&cfg, 100_000, Budget::Episodes(5), 3, nf).unwrap();
        assert_eq!(e.episodes.len(), 5);
        assert_eq!(e.episodes[..3], a.episodes[..3]);
        // A policy stuck on its own cell covers nothing and uses the whole cap per episode.
        let stuck = |_: &[f32], _: &[bool], out: &mut [Choice]| out.fill(Choice::Polar(-1.0, 0.0));
        let s = evaluate(&cfg, 100_000, Budget::Proposals(2500), 2, stuck).unwrap();
        assert_eq!(
            (s.episodes_covered, s.episodes.len(), s.proposals),
            (0, 2, 2000)
        );
    }
}
