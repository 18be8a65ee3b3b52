//! The paper's global policy: a polar proposal `(u, v)` from the observed map (DESIGN.md,
//! "Global policy task"), end to end.
//!
//! - [`config`]: the `train global` settings ([`GlobalTrainConfig`]);
//! - [`meta`]: the checkpoint metadata ([`GlobalMeta`]), written and read in one place;
//! - [`train`]: the training run ([`train::train`]) and its vectorised env;
//! - [`protocol`]: the paper's 20,000-proposal evaluation protocol over any proposer;
//! - [`eval`]: validation and `eval global`'s proposers;
//! - [`proposer`]: the polar policy as a [`Proposer`](crate::explore::Proposer) of the
//!   hierarchical explorer.

pub mod config;
pub mod eval;
pub mod meta;
pub mod proposer;
pub mod protocol;
pub mod train;

pub use config::{GlobalTrainConfig, Mode, NetConfig, ValidationConfig, ValidationMode};
pub use meta::GlobalMeta;
pub use proposer::{PolarProposer, load_polar_policy, polar_proposer_of};
pub use protocol::{Budget, Choice, EpisodeResult, ProtocolSummary, evaluate, evaluate_tasks};
