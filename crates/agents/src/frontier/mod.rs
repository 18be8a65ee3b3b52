//! The frontier-selection global policy (the paper's section 6, DESIGN.md's
//! "Frontier-selection global policy"), end to end.
//!
//! - [`config`]: the `train frontier` settings ([`FrontierTrainConfig`]);
//! - [`meta`]: the policy file's metadata ([`FrontierMeta`]), written and read in one place;
//! - [`imitation`]: behaviour cloning of the expert's choices;
//! - [`improve`]: policy improvement over nearest-frontier by cost-to-go regression
//!   (AggreVaTe) on a mixture of layouts and sizes;
//! - [`eval`]: the PPO env, steps-to-coverage evaluation and the paper's protocol;
//! - [`train`]: the two-stage training run ([`train::train`]);
//! - [`learned`]: the policy as a classical explorer (`learned-frontier`);
//! - [`proposer`]: the policy as a proposer of the hierarchical explorer.

pub mod config;
pub mod eval;
pub mod imitation;
pub mod improve;
pub mod learned;
pub mod meta;
pub mod proposer;
pub mod train;

pub use config::FrontierTrainConfig;
pub use eval::{FrontierVecEnv, frontier_env};
pub use learned::{FrontierScorer, LearnedFrontier};
pub use meta::FrontierMeta;
pub use proposer::FrontierProposer;
