//! The learned explorers (issue 6): a global policy picks where to go, and either the pose
//! planner or the local policy gets there.
//!
//! - [`local_driver`]: [`LocalDriver`] drives the local policy (the shipped ConvLSTM) to a
//!   sub-goal cell on the *live* observed map of an [`Executor`](fnav_mapping::Executor),
//!   observing after every step, within DESIGN.md's budget `2 * optimal + 10`.
//! - [`proposer`]: the [`Proposer`] trait (global policies that name a sub-goal cell) with the
//!   nearest-frontier proposer; [`polar_proposer`] the paper's polar policy;
//!   [`frontier_proposer`] the frontier-selection policy.
//! - [`hierarchical`]: [`HierarchicalExplorer`], proposer + local driver under DESIGN.md's
//!   "Hierarchical explorer" budgets, returning the classical explorers'
//!   [`EpisodeStats`](fnav_mapping::EpisodeStats).
//! - [`learned_frontier`]: [`LearnedFrontier`], the frontier-selection policy as a classical
//!   [`Explorer`](fnav_mapping::Explorer), so the pose planner executes its picks under the
//!   classical replan rules.
//!
//! Everything here runs the networks at batch 1 on the inference (non-autodiff) device and
//! decides deterministically (argmax), except the polar policy, which samples from a stream
//! seeded per episode (DESIGN.md: a deterministic polar policy repeats a wasted proposal).
//! An episode depends only on its env seed and the settings, so episodes can run on any
//! number of threads with identical results.

pub mod frontier_proposer;
pub mod hierarchical;
pub mod learned_frontier;
pub mod local_driver;
pub mod polar_proposer;
pub mod proposer;

pub use frontier_proposer::FrontierProposer;
pub use hierarchical::{HierarchicalConfig, HierarchicalEpisode, HierarchicalExplorer};
pub use learned_frontier::{FrontierScorer, LearnedFrontier};
pub use local_driver::{DriveEnd, DriveLimits, DriveOutcome, LocalDriver, load_local_policy};
pub use polar_proposer::{PolarProposer, load_polar_policy, polar_cell};
pub use proposer::{
    NearestFrontierProposer, ProposalContext, Proposer, cluster_goal, first_goal, frontier_goal,
};
