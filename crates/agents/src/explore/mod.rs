//! The learned explorers and the registry of every explorer by name.
//!
//! - [`proposer`]: the [`Proposer`] trait (global policies that name a sub-goal cell) with the
//!   nearest-frontier proposer; the paper's polar policy
//!   ([`PolarProposer`](crate::global::PolarProposer)) and the frontier-selection policy
//!   ([`FrontierProposer`](crate::frontier::FrontierProposer)) implement it.
//! - [`hierarchical`]: [`HierarchicalExplorer`], proposer + local driver
//!   ([`LocalDriver`](crate::local::LocalDriver)) under DESIGN.md's "Hierarchical explorer"
//!   budgets, returning the classical explorers' [`EpisodeStats`](fnav_mapping::EpisodeStats).
//! - [`registry`]: every explorer by name, classical and learned, with its options
//!   ([`ExplorerSpec`]): what `explore`, `plot explore` and `demo` run.
//!
//! Everything here runs the networks at batch 1 on the inference (non-autodiff) device and
//! decides deterministically (argmax), except the polar policy, which samples from a stream
//! seeded per episode (DESIGN.md: a deterministic polar policy repeats a wasted proposal).
//! An episode depends only on its env seed and the settings, so episodes can run on any
//! number of threads with identical results.

pub mod hierarchical;
pub mod proposer;
pub mod registry;

pub use hierarchical::{HierarchicalConfig, HierarchicalEpisode, HierarchicalExplorer};
pub use proposer::{
    NearestFrontierProposer, ProposalContext, Proposer, cluster_goal, first_goal, frontier_goal,
};
pub use registry::{ExplorerOptions, ExplorerSpec, GlobalKind, GlobalPolicy, LoadedExplorer};
