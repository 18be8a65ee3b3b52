//! [`TaskVecEnv`]: one vectorised env over any [`Task`] of the tasks layer, the
//! [`VecEnv`](fnav_learning::env::VecEnv) the PPO trainer drives.
//!
//! It does what every task needs once (as EnvPool's pool does): `N` slots, each slot's episode
//! counter since the last reset ([`EpisodeIndex`]), auto-reset (an ended episode's slot starts
//! its next episode at once and writes that episode's first observation), episode returns and
//! lengths for the charts, the episodes' [`Task::Outcome`]s, and counters of ended, terminated
//! and low-level steps. Slots step in parallel over rayon's threads when the work per step pays
//! for it (a proposal or decision runs a planner); a slot depends only on its own task, so the
//! result does not depend on the thread count.
//!
//! Rewards handed to PPO are the task's times `reward_scale` (a training-only normalisation);
//! the returns reported are the task's own.

use std::sync::Mutex;

use fnav_learning::env::{ActionSpace, Actions, EnvSpec, EpisodeEnd, StepBuffers, VecEnv};
use fnav_tasks::task::{EpisodeIndex, Task, TaskAction, TaskActions};
use rayon::prelude::*;

struct Slot<T> {
    task: T,
    /// Episodes started since the last reset, the current one included.
    started: u64,
    /// The current episode's return so far (the task's rewards, unscaled).
    ret: f64,
}

/// `N` tasks stepped together; see the module docs.
pub struct TaskVecEnv<T: Task> {
    slots: Vec<Slot<T>>,
    spec: EnvSpec,
    seed: u64,
    parallel: bool,
    reward_scale: f32,
    finished: Mutex<Vec<T::Outcome>>,
    /// Episodes that ended since construction.
    pub episodes_ended: u64,
    /// Of those, terminated ones (covered, goal reached).
    pub episodes_terminated: u64,
    /// Low-level steps taken since construction, over all envs.
    pub low_level_steps: u64,
}

/// One slot's step: reward, terminated, truncated, cut off by its time limit (final
/// observation written), low-level steps, and (return, length, outcome) if it ended.
type Stepped<O> = Result<(f32, bool, bool, bool, u32, Option<(f32, u32, O)>), String>;

impl<T: Task> TaskVecEnv<T> {
    /// An env over `tasks` (one per slot, all of one kind and settings); call
    /// [`VecEnv::reset`] first (the trainer does). `parallel` steps slots over rayon's threads.
    pub fn new(tasks: Vec<T>, parallel: bool, reward_scale: f32) -> crate::Result<Self> {
        let Some(first) = tasks.first() else {
            return Err(crate::Error::Config(
                "a vectorised env needs at least one env".into(),
            ));
        };
        let (action_space, action_masks) = match first.actions() {
            TaskActions::Discrete { n, masked } => (ActionSpace::Discrete { n }, masked),
            TaskActions::Continuous { dim } => (ActionSpace::Continuous { dim }, false),
        };
        let spec = EnvSpec {
            num_envs: tasks.len(),
            obs_dim: first.obs_dim(),
            action_space,
            action_masks,
        };
        Ok(TaskVecEnv {
            parallel: parallel && tasks.len() > 1,
            slots: tasks
                .into_iter()
                .map(|task| Slot {
                    task,
                    started: 0,
                    ret: 0.0,
                })
                .collect(),
            spec,
            seed: 0,
            reward_scale,
            finished: Mutex::new(Vec::new()),
            episodes_ended: 0,
            episodes_terminated: 0,
            low_level_steps: 0,
        })
    }

    /// Steps slots one after another instead of with rayon (for timing comparisons).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// The slots' tasks.
    pub fn tasks(&self) -> impl Iterator<Item = &T> {
        self.slots.iter().map(|s| &s.task)
    }

    /// Slot `k`'s task.
    pub fn task_mut(&mut self, k: usize) -> &mut T {
        &mut self.slots[k].task
    }

    /// Episodes slot `k` finished since the last reset.
    pub fn finished_in(&self, k: usize) -> u64 {
        self.slots[k].started.saturating_sub(1)
    }

    /// Takes the outcomes of the episodes that ended since the last call, in the order they
    /// ended (through `&self`, so that it works on the trainer's shared reference to its env).
    pub fn drain_finished(&self) -> Vec<T::Outcome> {
        self.finished
            .lock()
            .map(|mut f| std::mem::take(&mut *f))
            .unwrap_or_default()
    }

    /// Restores each slot's episode counter (`finished` episodes since the reset), for envs
    /// whose tasks restore their own state (see [`Task::load_slots`]).
    fn restore_counters(&mut self, finished: &[u64]) -> crate::Result<()> {
        if finished.len() != self.slots.len() {
            return Err(crate::Error::Env(format!(
                "saved state holds {} envs, this env has {}",
                finished.len(),
                self.slots.len()
            )));
        }
        for (s, &f) in self.slots.iter_mut().zip(finished) {
            s.started = f + 1;
        }
        Ok(())
    }

    fn index(&self, env: usize, episode: u64) -> EpisodeIndex {
        EpisodeIndex {
            seed: self.seed,
            env,
            episode,
            num_envs: self.slots.len(),
        }
    }
}

impl<T: Task> VecEnv for TaskVecEnv<T> {
    fn spec(&self) -> EnvSpec {
        self.spec
    }

    fn reset(&mut self, seed: u64, buf: &mut StepBuffers) -> fnav_learning::Result<()> {
        self.seed = seed;
        let (d, k) = (self.spec.obs_dim, mask_width(&self.spec));
        for i in 0..self.slots.len() {
            let at = self.index(i, 0);
            let slot = &mut self.slots[i];
            slot.task.on_reset(seed);
            slot.task.start(at);
            slot.started = 1;
            slot.ret = 0.0;
            let mask = mask_row(&mut buf.action_masks, i, k);
            slot.task.write_obs(&mut buf.obs[i * d..(i + 1) * d], mask);
        }
        self.drain_finished();
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> fnav_learning::Result<()> {
        let n = self.slots.len();
        let dim = match (actions, self.spec.action_space) {
            (Actions::Discrete(a), ActionSpace::Discrete { .. }) if a.len() == n => 0,
            (Actions::Continuous(a), ActionSpace::Continuous { dim }) if a.len() == n * dim => dim,
            (Actions::Discrete(a), ActionSpace::Discrete { .. }) => {
                return Err(env_err(format!("expected {n} actions, got {}", a.len())));
            }
            (Actions::Continuous(a), ActionSpace::Continuous { dim }) => {
                return Err(env_err(format!(
                    "expected {} action values, got {}",
                    n * dim,
                    a.len()
                )));
            }
            (_, space) => {
                return Err(env_err(format!("this env takes {space:?} actions")));
            }
        };
        let (seed, d, k) = (self.seed, self.spec.obs_dim, mask_width(&self.spec));
        let step_one = |(i, (((slot, obs), final_obs), mask)): (
            usize,
            (((&mut Slot<T>, &mut [f32]), &mut [f32]), &mut [bool]),
        )|
         -> Stepped<T::Outcome> {
            let action = match actions {
                Actions::Discrete(a) => TaskAction::Discrete(a[i]),
                Actions::Continuous(a) => TaskAction::Continuous(&a[i * dim..(i + 1) * dim]),
            };
            let out = slot
                .task
                .step(action)
                .map_err(|e| format!("env {i}: {e}"))?;
            slot.ret += out.reward;
            let cut_off = out.truncated && out.time_limit;
            if cut_off {
                // The time-out's last observation, for PPO's bootstrap (its mask is not used).
                let mut scratch = vec![false; mask.len()];
                slot.task.write_obs(final_obs, &mut scratch);
            }
            let ended = (out.terminated || out.truncated)
                .then(|| (slot.ret as f32, slot.task.decisions(), slot.task.outcome()));
            if ended.is_some() {
                let at = EpisodeIndex {
                    seed,
                    env: i,
                    episode: slot.started,
                    num_envs: n,
                };
                slot.task.start(at);
                slot.started += 1;
                slot.ret = 0.0;
            }
            slot.task.write_obs(obs, mask);
            Ok((
                out.reward as f32,
                out.terminated,
                out.truncated,
                cut_off,
                out.low_level_steps,
                ended,
            ))
        };
        let masks: Vec<&mut [bool]> = if k == 0 {
            (0..n).map(|_| <&mut [bool]>::default()).collect()
        } else {
            buf.action_masks.chunks_mut(k).collect()
        };
        let items: Vec<_> = self
            .slots
            .iter_mut()
            .zip(buf.obs.chunks_mut(d))
            .zip(buf.final_obs.chunks_mut(d))
            .zip(masks)
            .enumerate()
            .collect();
        let results: Vec<Stepped<T::Outcome>> = if self.parallel {
            items.into_par_iter().map(step_one).collect()
        } else {
            items.into_iter().map(step_one).collect()
        };
        let mut finished = self.finished.lock().ok();
        for (i, r) in results.into_iter().enumerate() {
            let (reward, terminated, truncated, cut_off, steps, ended) = r.map_err(env_err)?;
            buf.rewards[i] = reward * self.reward_scale;
            buf.terminated[i] = terminated;
            buf.truncated[i] = truncated;
            buf.has_final_obs[i] = cut_off;
            self.low_level_steps += steps as u64;
            if let Some((ret, length, outcome)) = ended {
                self.episodes_ended += 1;
                self.episodes_terminated += terminated as u64;
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: ret,
                    length,
                });
                if let Some(f) = finished.as_mut() {
                    f.push(outcome);
                }
            }
        }
        Ok(())
    }

    /// The tasks' state ([`Task::save_slots`]) behind a header with the reset seed and each
    /// slot's return so far, so that a resumed run reports its episodes as the uninterrupted
    /// one would.
    fn save_state(&self) -> Option<Vec<u8>> {
        let tasks: Vec<&T> = self.tasks().collect();
        let finished: Vec<u64> = (0..self.slots.len()).map(|k| self.finished_in(k)).collect();
        let inner = T::save_slots(&tasks, &finished)?;
        let mut out = Vec::with_capacity(inner.len() + 20 + 8 * self.slots.len());
        out.extend_from_slice(STATE_MAGIC);
        out.extend_from_slice(&self.seed.to_le_bytes());
        out.extend_from_slice(&(self.slots.len() as u32).to_le_bytes());
        for s in &self.slots {
            out.extend_from_slice(&s.ret.to_le_bytes());
        }
        out.extend_from_slice(&inner);
        Some(out)
    }

    fn load_state(&mut self, state: &[u8]) -> fnav_learning::Result<()> {
        // Older checkpoints hold the tasks' state alone.
        let (header, inner) = match state.strip_prefix(STATE_MAGIC) {
            Some(rest) => {
                let bad = || env_err("env state: truncated header".into());
                let seed = u64::from_le_bytes(
                    rest.get(..8)
                        .ok_or_else(bad)?
                        .try_into()
                        .map_err(|_| bad())?,
                );
                let n = u32::from_le_bytes(
                    rest.get(8..12)
                        .ok_or_else(bad)?
                        .try_into()
                        .map_err(|_| bad())?,
                ) as usize;
                if n != self.slots.len() {
                    return Err(env_err(format!(
                        "saved state holds {n} envs, this env has {}",
                        self.slots.len()
                    )));
                }
                let rets = rest.get(12..12 + 8 * n).ok_or_else(bad)?;
                let rets: Vec<f64> = rets
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect();
                (Some((seed, rets)), &rest[12 + 8 * n..])
            }
            None => (None, state),
        };
        let mut tasks: Vec<&mut T> = self.slots.iter_mut().map(|s| &mut s.task).collect();
        let finished = T::load_slots(&mut tasks, inner).map_err(env_err)?;
        self.restore_counters(&finished)
            .map_err(|e| env_err(e.to_string()))?;
        if let Some((seed, rets)) = header {
            self.seed = seed;
            for (s, r) in self.slots.iter_mut().zip(rets) {
                s.ret = r;
            }
        }
        Ok(())
    }
}

/// The header of [`TaskVecEnv`]'s saved state (version 1).
const STATE_MAGIC: &[u8; 8] = b"FNAVENV1";

fn env_err(e: String) -> fnav_learning::Error {
    fnav_learning::Error::Env(e)
}

fn mask_width(spec: &EnvSpec) -> usize {
    if spec.action_masks {
        spec.action_space.head_size()
    } else {
        0
    }
}

fn mask_row(masks: &mut [bool], i: usize, k: usize) -> &mut [bool] {
    if k == 0 {
        &mut []
    } else {
        &mut masks[i * k..(i + 1) * k]
    }
}
