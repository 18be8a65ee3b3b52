//! The bridge from burn networks to `fnav-infer`'s hand-written acting kernels: a module's
//! weights by path ([`params_of`]) and the ConvLSTM's shape ([`conv_lstm_kernel`]). The
//! learned explorers act through the kernels; `crates/agents/tests/kernels.rs` holds the
//! kernels to the networks' own outputs.

use fnav_infer::{Changes, ConvLstmInference, ConvLstmShape, FrontierInference, Param, Params};
use fnav_learning::agent::HostForward;
use fnav_learning::burn::module::Module;
use fnav_learning::nets::{ConvLstmPolicy, FrontierPolicy};
use fnav_learning::params::named_params;
use fnav_tasks::frontier_task::UNSEEN_PLANES;
use rayon::prelude::*;

use crate::{Error, Result};

/// A burn module's weights by path, for a kernel.
pub fn params_of<M: Module>(net: &M) -> Params {
    Params::in_memory(
        named_params(net)
            .into_iter()
            .map(|p| {
                (
                    p.name,
                    Param {
                        shape: p.shape,
                        values: p.values,
                    },
                )
            })
            .collect(),
    )
}

/// The acting kernel of `net`'s current weights, with a zero LSTM state.
pub fn conv_lstm_kernel(net: &ConvLstmPolicy) -> Result<ConvLstmInference> {
    let shape = ConvLstmShape {
        channels: net.channels,
        height: net.height,
        width: net.width,
        goal_dim: net.goal_dim,
        kernel: net.kernel,
        strides: net.strides.clone(),
    };
    ConvLstmInference::from_params(&params_of(net), &shape)
        .map_err(|e| Error::Msg(format!("local policy: {e}")))
}

/// The frontier policy's rollout inference through its kernel ([`FrontierInference`]), for
/// `train frontier`'s PPO stage ([`fnav_learning::agent::HostForward`]): one kernel per env,
/// so each keeps its env's last map embedding and recomputes only the cells that changed
/// since that env's last decision; the envs run in parallel on rayon's threads. Each env's
/// result depends only on its own inputs, never on the thread count.
pub struct FrontierHostForward {
    /// Each env's kernel, with its logits buffer (no allocation per step).
    kernels: Vec<(FrontierInference, Vec<f32>)>,
    /// The policy's canvas side, map-plane length and candidate rows (`config`'s).
    side: usize,
    map_len: usize,
    rows: usize,
    cand_features: usize,
}

impl FrontierHostForward {
    /// No kernel yet: [`HostForward::load`] builds them from the policy's weights.
    pub fn new() -> FrontierHostForward {
        FrontierHostForward {
            kernels: Vec::new(),
            side: 0,
            map_len: 0,
            rows: 0,
            cand_features: 0,
        }
    }
}

impl Default for FrontierHostForward {
    fn default() -> Self {
        Self::new()
    }
}

impl HostForward<FrontierPolicy> for FrontierHostForward {
    fn load(&mut self, policy: &FrontierPolicy) -> fnav_learning::Result<()> {
        let kernel = FrontierInference::from_params(
            &params_of(policy),
            &policy.config.ignore_features,
            &UNSEEN_PLANES,
        )
        .map_err(|e| fnav_learning::Error::Config(format!("frontier kernel: {e}")))?;
        if !kernel.has_critic() {
            return Err(fnav_learning::Error::Config(
                "frontier kernel: the policy has no critic".into(),
            ));
        }
        let c = &policy.config;
        (self.side, self.map_len) = (c.side, c.map_channels * c.side * c.side);
        (self.rows, self.cand_features) = (c.max_candidates, c.cand_features);
        // One per env, cloned in `forward` (the count is the batch's).
        self.kernels.clear();
        self.kernels.push((kernel, Vec::new()));
        Ok(())
    }

    fn forward(&mut self, obs: &[f32], n: usize, logits: &mut Vec<f32>, values: &mut Vec<f32>) {
        assert!(
            !self.kernels.is_empty(),
            "FrontierHostForward: load() first"
        );
        assert_eq!(
            obs.len() % n,
            0,
            "FrontierHostForward: observation buffer size"
        );
        while self.kernels.len() < n {
            let k = self.kernels[0].clone();
            self.kernels.push(k);
        }
        let dim = obs.len() / n;
        let (side, map_len, k) = (self.side, self.map_len, self.rows);
        assert_eq!(
            dim,
            map_len + k * self.cand_features,
            "FrontierHostForward: observation length"
        );
        logits.clear();
        logits.resize(n * k, 0.0);
        values.clear();
        values.resize(n, 0.0);
        self.kernels[..n]
            .par_iter_mut()
            .zip(obs.par_chunks(dim))
            .zip(logits.par_chunks_mut(k))
            .zip(values.par_iter_mut())
            .for_each(|((((kernel, row), o), l), v)| {
                let (planes, cands) = o.split_at(map_len);
                *v = kernel
                    .logits_and_value_with(planes, side, Changes::Compare, cands, row)
                    .expect("load() checked the critic");
                l.copy_from_slice(row);
            });
    }
}
