//! The vectorised environment the PPO trainer drives.
//!
//! An implementation owns `N` environments and steps them together, writing into buffers the
//! trainer owns ([`StepBuffers`]): a flat `f32` observation buffer `[N * obs_dim]`, rewards,
//! terminated/truncated flags, optional action masks, and the episodes that ended. Environments
//! reset themselves when an episode ends (the observation written is then the first one of the
//! next episode), so the trainer never calls `reset` mid-run.

use serde::{Deserialize, Serialize};

use crate::Result;

/// The action space shared by all `N` environments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActionSpace {
    /// `n` discrete actions, one `u32` in `0..n` per env; may be masked per step.
    Discrete {
        /// Number of actions.
        n: usize,
    },
    /// A real vector of `dim` entries per env.
    Continuous {
        /// Number of action dimensions.
        dim: usize,
    },
}

impl ActionSpace {
    /// Width of one env's policy head: the number of logits, or of Gaussian means.
    pub fn head_size(&self) -> usize {
        match *self {
            ActionSpace::Discrete { n } => n,
            ActionSpace::Continuous { dim } => dim,
        }
    }
}

/// Static facts about a vectorised environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnvSpec {
    /// Number of environments `N` stepped together.
    pub num_envs: usize,
    /// Length of one env's flat observation.
    pub obs_dim: usize,
    /// The action space.
    pub action_space: ActionSpace,
    /// Whether the env writes action masks (discrete actions only).
    pub action_masks: bool,
}

/// One action per env, as the trainer hands them to [`VecEnv::step`].
#[derive(Clone, Copy, Debug)]
pub enum Actions<'a> {
    /// `[N]` action indices.
    Discrete(&'a [u32]),
    /// `[N * dim]` action vectors, env-major, as sampled (the env clips if it needs to).
    Continuous(&'a [f32]),
}

/// An episode that ended during a step, reported for the episodic-return charts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// Which env it ran in.
    pub env: usize,
    /// Its undiscounted return.
    pub episode_return: f32,
    /// Its length in steps.
    pub length: u32,
}

/// Buffers that [`VecEnv::reset`] and [`VecEnv::step`] write into; owned by the trainer.
#[derive(Clone, Debug)]
pub struct StepBuffers {
    /// `[N * obs_dim]` observations after the step (first of the next episode after an end).
    pub obs: Vec<f32>,
    /// `[N]` rewards of the step.
    pub rewards: Vec<f32>,
    /// `[N]` the episode reached a terminal state with the step.
    pub terminated: Vec<bool>,
    /// `[N]` the episode was cut off (time limit) with the step.
    pub truncated: Vec<bool>,
    /// `[N * obs_dim]` the last observation of an episode cut off by its time limit with this
    /// step (gymnasium's `final_observation`), for the envs whose `has_final_obs` is set; the
    /// trainer bootstraps the cut-off return from its value. Rows of other envs are stale.
    pub final_obs: Vec<f32>,
    /// `[N]` the env wrote its row of `final_obs` with this step. An env that never sets it
    /// (the default) is never bootstrapped: its truncations count as terminations.
    pub has_final_obs: Vec<bool>,
    /// `[N * n]` allowed actions for the observation in `obs`; empty without masks.
    pub action_masks: Vec<bool>,
    /// Episodes that ended with this step; the trainer clears it before each step.
    pub episodes: Vec<EpisodeEnd>,
}

impl StepBuffers {
    /// Buffers sized for `spec`, zeroed, masks all allowed.
    pub fn new(spec: &EnvSpec) -> Self {
        let n = spec.num_envs;
        let masks = if spec.action_masks {
            vec![true; n * spec.action_space.head_size()]
        } else {
            Vec::new()
        };
        Self {
            obs: vec![0.0; n * spec.obs_dim],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![0.0; n * spec.obs_dim],
            has_final_obs: vec![false; n],
            action_masks: masks,
            episodes: Vec::new(),
        }
    }
}

/// A batch of `N` environments stepped together; the tasks implement it through adapters.
pub trait VecEnv {
    /// Sizes and action space.
    fn spec(&self) -> EnvSpec;

    /// Starts every env afresh from `seed` (env `i` may use `seed + i`), writing the first
    /// observations (and masks) into `buf`.
    fn reset(&mut self, seed: u64, buf: &mut StepBuffers) -> Result<()>;

    /// Applies one action per env, writing observations, rewards, flags, masks and ended
    /// episodes into `buf`; envs whose episode ended reset themselves. An env whose episode
    /// was cut off by a time limit should write its last observation into `buf.final_obs` and
    /// set `buf.has_final_obs` (and clear the flag on every other step), so that PPO can
    /// bootstrap the cut-off return instead of treating the time-out as the end of the task.
    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()>;

    /// The envs' complete state as bytes, for checkpoints that resume bit for bit; `None`
    /// (the default) when the env cannot save itself, in which case a resumed run restarts
    /// its envs with a fresh seeded reset.
    fn save_state(&self) -> Option<Vec<u8>> {
        None
    }

    /// Restores a state produced by [`save_state`](VecEnv::save_state).
    fn load_state(&mut self, _state: &[u8]) -> Result<()> {
        Err(crate::Error::Env(
            "this environment cannot restore a saved state".into(),
        ))
    }
}
