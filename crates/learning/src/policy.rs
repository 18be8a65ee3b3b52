//! The interface between the PPO trainer and a network: what a policy computes, for feed-forward
//! and recurrent networks alike.
//!
//! Every forward pass takes sequences `[batch, time, obs_dim]`. A feed-forward policy sees
//! `time = 1` (the trainer folds frames into the batch) and ignores the recurrent state; a
//! recurrent one unrolls over `time`, zeroing its state before every step flagged in `starts`.

use burn::module::Module;
use burn::tensor::{Device, IndexingUpdateOp, Int, Tensor, TensorData};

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

    /// Whether [`Policy::forward_columns`] gains from observations stripped of the columns
    /// that are zero in every frame of a batch (default: false, and the trainer passes full
    /// ones).
    fn reads_compact_obs(&self) -> bool {
        false
    }

    /// [`Policy::forward`] on observations `[batch, time, columns.len()]` that hold only the
    /// observation columns `columns`, every other column being zero. The default rebuilds the
    /// full observations; a policy whose first layer is a dense product can skip the zeros.
    fn forward_columns(
        &self,
        obs: Tensor<3>,
        columns: &ObsColumns,
        starts: Tensor<2>,
        state: Option<RecurrentState>,
    ) -> PolicyOutput {
        let [batch, time, k] = obs.dims();
        let full = Tensor::<2>::zeros([batch * time, self.obs_dim()], &obs.device()).select_assign(
            1,
            columns.tensor.clone(),
            obs.reshape([batch * time, k]),
            IndexingUpdateOp::Add,
        );
        self.forward(full.reshape([batch, time, self.obs_dim()]), starts, state)
    }
}

/// The observation columns a batch was reduced to ([`Policy::forward_columns`]).
#[derive(Clone, Debug)]
pub struct ObsColumns {
    /// Column indices in the observation, increasing.
    pub index: Vec<usize>,
    /// The same as an int tensor, for `select`.
    pub tensor: Tensor<1, Int>,
}

impl ObsColumns {
    /// The columns of `dim`-long observations that are non-zero in some of `rows`, when they
    /// are at most three quarters of all and not none (below that, reducing does not pay);
    /// `None` otherwise.
    pub fn active<'a>(
        rows: impl Iterator<Item = &'a [f32]>,
        dim: usize,
        device: &Device,
    ) -> Option<Self> {
        let mut bits = vec![0u32; dim];
        for row in rows {
            for (b, &x) in bits.iter_mut().zip(row) {
                *b |= x.to_bits() & 0x7fff_ffff;
            }
        }
        let index: Vec<usize> = (0..dim).filter(|&j| bits[j] != 0).collect();
        if index.is_empty() || 4 * index.len() > 3 * dim {
            return None;
        }
        let idx: Vec<i64> = index.iter().map(|&j| j as i64).collect();
        let tensor = Tensor::from_data(TensorData::new(idx, [index.len()]), device);
        Some(Self { index, tensor })
    }

    /// Appends `row`'s values at these columns to `out`.
    pub fn extend_from(&self, row: &[f32], out: &mut Vec<f32>) {
        out.extend(self.index.iter().map(|&j| row[j]));
    }
}
