//! The interface between the PPO trainer and a network: what a policy computes, for feed-forward
//! and recurrent networks alike.
//!
//! Every forward pass takes sequences `[batch, time, obs_dim]`. A feed-forward policy sees
//! `time = 1` (the trainer folds frames into the batch) and ignores the recurrent state; a
//! recurrent one unrolls over `time`, zeroing its state before every step flagged in `starts`.

use burn::module::Module;
use burn::tensor::Tensor;

use crate::env::ActionSpace;

/// An LSTM's carried state, `h` and `c`, each `[batch, hidden]`.
#[derive(Clone, Debug)]
pub struct RecurrentState {
    /// Hidden state.
    pub h: Tensor<2>,
    /// Cell state.
    pub c: Tensor<2>,
}

/// The parameters of the action distribution a policy outputs, one row per frame.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // built once per forward pass, never stored in bulk
pub enum DistParams {
    /// Categorical logits `[frames, n]` (masks are applied by the trainer).
    Categorical {
        /// Unnormalised log-probabilities.
        logits: Tensor<2>,
    },
    /// Diagonal Gaussian.
    Gaussian {
        /// Means `[frames, dim]`.
        mean: Tensor<2>,
        /// Log standard deviations: `[1, dim]` when the same for every frame, else
        /// `[frames, dim]`.
        log_std: Tensor<2>,
    },
}

/// What one forward pass produces. Frames are ordered batch-major: row `b * time + t`.
#[derive(Clone, Debug)]
pub struct PolicyOutput {
    /// The action distribution for every frame.
    pub dist: DistParams,
    /// The critic's value `[frames]`.
    pub value: Tensor<1>,
    /// The recurrent state after the last step (`None` for feed-forward policies).
    pub state: Option<RecurrentState>,
}

/// A network the PPO trainer can drive: actor and critic over flat observations.
pub trait Policy: Module + Sized {
    /// Length of one flat observation.
    fn obs_dim(&self) -> usize;

    /// The action space its head serves.
    fn action_space(&self) -> ActionSpace;

    /// The LSTM width for recurrent policies, `None` (the default) for feed-forward ones.
    fn hidden_size(&self) -> Option<usize> {
        None
    }

    /// Runs the network over `obs` `[batch, time, obs_dim]`. `starts` `[batch, time]` is 1.0
    /// where a new episode begins (a recurrent policy zeroes its state before that step);
    /// `state` is the recurrent state before the first step (`None`: zeros).
    fn forward(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        state: Option<RecurrentState>,
    ) -> PolicyOutput;
}
