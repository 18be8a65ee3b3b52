//! Acting with the trained policies without the deep-learning stack: hand-written forward
//! passes of the networks `fnav-learning` trains (the frontier-selection policy and the local
//! policy's ConvLSTM), their weights read straight from the safetensors files, and the
//! learned-frontier explorer built on them. Burn at batch 1 spends most of a decision in tensor
//! bookkeeping; these kernels compute the same functions (differential tests in
//! `crates/agents/tests/kernels.rs` hold them to burn's outputs) with flat owned scratch, the
//! work the inputs make unnecessary skipped, and runtime AVX2 dispatch. Without burn they also
//! serve the Python package.
//!
//! Layer: beside `fnav-learning` (it runs the networks that crate trains) but below it in the
//! build: it depends on mapping and tasks, never on learning or burn, so `fnav-python` can link
//! it (ARCHITECTURE.md, layer 3b).

#![warn(missing_docs)]

pub mod conv_lstm;
mod dense;
pub mod frontier;
pub mod hierarchical;
pub mod learned_frontier;
pub mod local_driver;
pub mod params;
pub mod polar;
pub mod proposer;
pub mod sampling;

pub use conv_lstm::{ConvLstmInference, ConvLstmShape};
pub use frontier::{Changes, FrontierInference};
pub use hierarchical::{HierarchicalConfig, HierarchicalEpisode, HierarchicalExplorer};
pub use learned_frontier::{FrontierScorer, LearnedFrontier};
pub use local_driver::{DriveEnd, DriveLimits, DriveOutcome, LocalDriver};
pub use params::{Error, Param, Params, Result};
pub use polar::{MlpInference, PolarProposer};
pub use proposer::{FrontierProposer, NearestFrontierProposer, ProposalContext, Proposer};

/// The logit of a masked action (as `fnav_learning::distributions::MASKED_LOGIT`; a test in
/// `fnav-agents` holds them equal).
pub const MASKED_LOGIT: f32 = -1.0e8;

/// Format tag of a weights-only frontier-policy file (as `fnav-learning`'s; a test holds them
/// equal).
pub const FRONTIER_FORMAT: &str = "fnav-frontier-policy-v1";

/// Format tag of a training checkpoint (as `fnav-learning`'s; a test holds them equal).
pub const CHECKPOINT_FORMAT: &str = "fnav-learning-checkpoint-v1";
