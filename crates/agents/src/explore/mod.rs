//! The learned explorers and the registry of every explorer by name.
//!
//! - [`proposer`] (`fnav-infer`'s): the [`Proposer`] trait (global policies that name a
//!   sub-goal cell) with the nearest-frontier and frontier-selection proposers; the paper's
//!   polar policy ([`PolarProposer`](crate::global::PolarProposer), also `fnav-infer`'s,
//!   built from a burn network in [`crate::global`]) implements it too.
//! - [`hierarchical`] (`fnav-infer`'s): [`HierarchicalExplorer`], proposer + local driver
//!   ([`LocalDriver`](crate::local::LocalDriver)) under DESIGN.md's "Hierarchical explorer"
//!   budgets, returning the classical explorers' [`EpisodeStats`](fnav_mapping::EpisodeStats).
//!   Both are burn-free so that the Python package runs them.
//! - [`registry`]: every explorer by name, classical and learned, with its options
//!   ([`ExplorerSpec`]): what `explore`, `plot explore` and `demo` run.
//!
//! Everything here runs the networks at batch 1 on the inference (non-autodiff) device and
//! decides deterministically (argmax), except the polar policy, which samples from a stream
//! seeded per episode (DESIGN.md: a deterministic polar policy repeats a wasted proposal).
//! An episode depends only on its env seed and the settings, so episodes can run on any
//! number of threads with identical results.

pub mod job;
pub mod registry;

/// The hierarchical explorer (`fnav-infer`'s, burn-free; re-exported where it always was).
pub use fnav_infer::hierarchical;
/// The proposers (`fnav-infer`'s; the polar one is re-exported in [`crate::global`]).
pub use fnav_infer::proposer;

pub use hierarchical::{HierarchicalConfig, HierarchicalEpisode, HierarchicalExplorer};
pub use job::{ExploreJob, ReplanArg, check_job_seeds, job_layout};
pub use proposer::{
    FrontierProposer, NearestFrontierProposer, ProposalContext, Proposer, cluster_goal, first_goal,
    frontier_goal,
};
pub use registry::{ExplorerOptions, ExplorerSpec, GlobalKind, GlobalPolicy, LoadedExplorer};
