//! The agents layer of frontier-nav (DESIGN.md, layer 5): each trained problem end to end, on
//! the tasks (layer 3) and the learning toolkit (layer 4).
//!
//! One module per problem, each with its config (a documented serde struct with defaults and a
//! `validate()`, saved with the run), its checkpoint metadata (a typed struct written and read
//! in one place), its training run, its evaluation, and the explorers or proposers built on it:
//!
//! - [`global`]: the paper's polar proposal policy and its 20,000-proposal protocol;
//! - [`local`]: the goal-conditioned local policy (PPO and DAgger on submaps) and the driver
//!   that runs it on the live map;
//! - [`frontier`]: the frontier-selection policy (imitation, then PPO) and `learned-frontier`.
//!
//! Shared by all three: [`TaskVecEnv`] (one vectorised env over any
//! [`Task`](fnav_tasks::task::Task)), [`TrainingRun`] (run folder, config resolution, resume,
//! best checkpoint, metrics, progress), and [`explore`] (the hierarchical explorer and the
//! registry of every explorer by name, classical and learned).

#![warn(missing_docs)]

mod error;
pub mod explore;
pub mod frontier;
pub mod global;
pub mod kernels;
pub mod kind;
pub mod local;
pub mod run;
pub mod vec_env;

pub use error::{Error, Result, ResultExt};
pub use explore::registry::default_asset;
pub use run::{RunConfig, RunOptions, TrainingRun};
pub use vec_env::TaskVecEnv;
