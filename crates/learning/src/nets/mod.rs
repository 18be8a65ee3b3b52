//! The networks: the paper's global-policy MLP and the local policy's recurrent conv net.

pub mod conv_lstm;
pub mod frontier_net;
pub mod init;
pub mod mlp;

pub use mlp::{MlpPolicy, MlpPolicyConfig};

pub use conv_lstm::{ConvLstmPolicy, ConvLstmPolicyConfig};

pub use frontier_net::{FrontierPolicy, FrontierPolicyConfig};
