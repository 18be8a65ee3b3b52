//! The tasks layer of frontier-nav: the RL problems and datasets built from the world and
//! mapping layers (DESIGN.md, layer 3).
//!
//! - [`npz`]: a minimal `.npy` / `.npz` writer and reader (numpy opens what it writes).
//! - [`expert`]: nearest-frontier expert trajectories as `.npz` shards plus `manifest.json`,
//!   generated in parallel, written in seed order (same bytes for any thread count).
//! - [`frontier_task`]: the frontier-selection global task (candidates = frontier clusters,
//!   executed like nearest-frontier's sub-goals) and its imitation set from expert shards.
//! - [`task`]: the [`Task`](task::Task) interface a vectorised env steps (implemented by the
//!   global task, the frontier task and the local task's [`local_train::CurriculumSlot`]);
//!   [`seeds`]: the training / validation / evaluation seed ranges.
//! - [`submap`] and [`submap_source`]: the local task's submaps (observed-map snapshots of the
//!   expert), start/goal sampling among mutually reachable known free cells, optimal action
//!   counts, and the curriculum order by known-area size; [`local_map`]: what the local task
//!   reads of a map, and [`LiveSubmap`], a submap kept in step with a live observed map.
//!
//! ```
//! use fnav_tasks::expert::ExpertConfig;
//! use fnav_tasks::submap_source::{SubmapConfig, SubmapSource};
//! let expert = ExpertConfig { episodes: 2, seed: 100000, ..ExpertConfig::default() };
//! let source = SubmapSource::generate(&expert, SubmapConfig::default())?;
//! let mut planner = fnav_mapping::PosePlanner::new();
//! let task = source.task(0, 0, &mut planner);
//! assert!(source.get(0).connected(task.start.pos, task.goal));
//! # Ok::<(), fnav_tasks::Error>(())
//! ```
#![warn(missing_docs)]

pub mod error;
pub mod expert;
pub mod frontier_task;
pub mod global_task;
pub mod local_map;
pub mod local_task;
pub mod local_train;
pub mod npz;
pub mod seeds;
pub mod submap;
pub mod submap_source;
pub mod task;

pub use error::{Error, Result};
pub use expert::{ExpertConfig, ExpertSummary, Manifest};
pub use frontier_task::{
    FrontierObsLayout, FrontierStep, FrontierTask, FrontierTaskConfig, ImitationSet,
};
pub use local_map::{LiveSubmap, LocalMap};
pub use submap::{NavTask, Submap, SubmapOrigin};
pub use submap_source::{SubmapConfig, SubmapSource};
