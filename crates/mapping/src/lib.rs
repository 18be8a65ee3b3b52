//! The mapping layer of frontier-nav: what the agent believes about the map and the classical
//! machinery built on it.
//!
//! - [`observed_map`]: DESIGN.md's canvas (start at the centre, world-aligned), integrated from
//!   each observation through the view's visibility mask; [`network_input`] encodes it for the
//!   networks in the `world` and `agent` frames.
//! - [`map_view`]: the [`MapView`] trait over every square canvas (observed maps, submaps).
//! - [`traversable`]: the one-byte passage classes every planner reads.
//! - [`frontier`]: frontier cells, 8-connected clusters, targets and reach poses.
//! - planners: [`distance_field`] (BFS), [`astar`] (cell space) and [`pose_planner`]
//!   (`(x, y, heading)`, MiniGrid action counts, toggling closed doors).
//! - [`executor`]: plans executed step by step in the world while the map grows.
//! - [`coverage`]: the true reachable area and the covered fraction.
//! - [`explorer`] and [`episode`]: the classical explorers (nearest frontier, utility, random
//!   frontier, random walk) under DESIGN.md's decision rule, budget and statistics, and the
//!   full-knowledge [`Oracle`] (privileged: reads the true map), the yardstick they are divided by.
//!
//! Everything reuses its buffers: an exploration step allocates nothing.
//!
//! ```
//! use fnav_mapping::{EpisodeRunner, ExploreConfig};
//! let mut runner = EpisodeRunner::new("MiniGrid-FourRooms-v0", ExploreConfig::default())?;
//! let stats = runner.run(100000);
//! assert!(stats.covered && stats.steps < 200);
//! # Ok::<(), fnav_mapping::Error>(())
//! ```
#![warn(missing_docs)]

pub mod astar;
pub mod cover_bound;
pub mod coverage;
pub mod distance_field;
pub mod episode;
pub mod error;
pub mod executor;
pub mod explorer;
pub mod frontier;
pub mod map_view;
pub mod network_input;
pub mod observed_map;
pub mod pose;
pub mod pose_planner;
pub mod traversable;

pub use astar::AStar;
pub use cover_bound::{TreeBound, tree_cover_bound};
pub use coverage::Coverage;
pub use distance_field::DistanceField;
pub use episode::{
    COVERAGE_AT, DecisionRecord, EpisodeObserver, EpisodeRunner, EpisodeStats, ExploreSummary,
    NoObserver, RunEpisode, StepRecord, mean_coverage_after, mean_steps_to, record_step,
};
pub use error::{Error, Result};
pub use executor::{Control, Executor, FollowEnd, NavEnd, StepReport};
pub use explorer::{
    Choice, DecisionContext, ExploreConfig, Explorer, ExplorerKind, NearestFrontier, Oracle,
    RandomFrontier, RandomWalk, Replan, Tour, TourPlanner, Utility,
};
pub use frontier::{Cluster, Frontiers};
pub use map_view::MapView;
pub use network_input::Frame;
pub use observed_map::{ObservedMap, Update};
pub use pose::Pose;
pub use pose_planner::PosePlanner;
pub use traversable::{Passage, PlanGrid};
