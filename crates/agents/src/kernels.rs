//! The bridge from burn networks to `fnav-infer`'s hand-written acting kernels: a module's
//! weights by path ([`params_of`]) and the ConvLSTM's shape ([`conv_lstm_kernel`]). The
//! learned explorers act through the kernels; `crates/agents/tests/kernels.rs` holds the
//! kernels to the networks' own outputs.

use fnav_infer::{ConvLstmInference, ConvLstmShape, Param, Params};
use fnav_learning::burn::module::Module;
use fnav_learning::nets::ConvLstmPolicy;
use fnav_learning::params::named_params;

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
