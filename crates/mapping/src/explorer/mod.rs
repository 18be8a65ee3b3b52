//! Classical explorers behind one trait, and their configuration.
//!
//! An [`Explorer`] only *chooses*: given the map, the frontier clusters (with targets and reach
//! costs from one pose-planner pass) it names a cluster to go to, or a primitive action
//! (random walk), or stops. Planning, execution, the `replan` rule and the budget are the
//! episode runner's ([`crate::episode`]), so every explorer is measured under the same rules.

mod distance_advantage;
mod frontier_tour;
mod nearest_frontier;
mod oracle;
mod random_frontier;
mod random_walk;
mod room_first;
mod utility;

pub use distance_advantage::DistanceAdvantage;
pub use frontier_tour::FrontierTour;
pub use nearest_frontier::NearestFrontier;
pub use oracle::{Oracle, Tour, TourPlanner};
pub use random_frontier::RandomFrontier;
pub use random_walk::RandomWalk;
pub use room_first::RoomFirst;
pub use utility::{Utility, view_gain};

use fnav_world::{Action, Env};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frontier::Frontiers;
use crate::observed_map::ObservedMap;
use crate::pose_planner::PosePlanner;

/// What an explorer sees at a decision.
#[derive(Clone, Copy, Debug)]
pub struct DecisionContext<'a> {
    /// The observed map (agent pose included).
    pub map: &'a ObservedMap,
    /// Frontier clusters with targets and reach costs from the agent's pose (empty for
    /// explorers whose [`Explorer::uses_frontiers`] is false).
    pub frontiers: &'a Frontiers,
    /// The pose planner after its pass from the agent: full (costs of every pose) unless the
    /// explorer said it does not need all targets ([`Explorer::needs_all_targets`]).
    pub planner: &'a PosePlanner,
    /// Low-level steps taken so far.
    pub step: u32,
    /// The true world (privileged: only the [`Oracle`] reads it; every other explorer decides
    /// from the observed map alone).
    pub env: &'a Env,
}

/// An explorer's decision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// Go to the reach pose of this cluster (index into [`Frontiers::clusters`]).
    Cluster(usize),
    /// Take one primitive action, then decide again.
    Action(Action),
    /// Take one primitive action that starts the leg to a new waypoint of the explorer's own
    /// plan (a sub-goal: counted in [`crate::EpisodeStats::decisions`]), then decide again.
    Waypoint(Action),
    /// Nothing left to do (no reachable frontier).
    Stop,
}

/// A classical explorer (see the module docs).
pub trait Explorer: Send + std::fmt::Debug {
    /// The explorer's name as the CLI spells it (`nearest-frontier`, ...).
    fn name(&self) -> &'static str;
    /// Whether decisions need the frontier clusters (false skips their computation).
    fn uses_frontiers(&self) -> bool {
        true
    }
    /// Whether decisions need every cluster's target and reach cost (a full pose search);
    /// false lets the runner use [`Frontiers::update_nearest`], which settles only the cheapest.
    fn needs_all_targets(&self) -> bool {
        true
    }
    /// Starts an episode; random explorers reseed from the env seed here.
    fn reset(&mut self, env_seed: u64) {
        let _ = env_seed;
    }
    /// Chooses what to do next.
    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice;
}

/// Which explorer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExplorerKind {
    /// Yamauchi's nearest frontier: the reachable cluster with the cheapest reach pose.
    #[default]
    NearestFrontier,
    /// `gain - lambda * cost` over clusters.
    Utility,
    /// The first cluster of a short open tour through the clusters (Kulich et al. 2011, FUEL).
    FrontierTour,
    /// `cost - weight * isolation` over clusters: nearest-frontier with a bonus for the
    /// clusters it would have to come back for.
    DistanceAdvantage,
    /// `cost + penalty * [outside the agent's room]` over clusters: nearest-frontier that
    /// finishes the room it is in (rooms: what the agent reaches without crossing a door).
    RoomFirst,
    /// A uniformly random reachable cluster (seeded).
    RandomFrontier,
    /// Uniformly random primitive actions (seeded).
    RandomWalk,
    /// Full-knowledge tour of views over the true map: the lower-bound yardstick, not a
    /// possible policy.
    Oracle,
}

impl ExplorerKind {
    /// Every kind.
    pub const ALL: [ExplorerKind; 8] = [
        ExplorerKind::NearestFrontier,
        ExplorerKind::Utility,
        ExplorerKind::FrontierTour,
        ExplorerKind::DistanceAdvantage,
        ExplorerKind::RoomFirst,
        ExplorerKind::RandomFrontier,
        ExplorerKind::RandomWalk,
        ExplorerKind::Oracle,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            ExplorerKind::NearestFrontier => "nearest-frontier",
            ExplorerKind::Utility => "utility",
            ExplorerKind::FrontierTour => "frontier-tour",
            ExplorerKind::DistanceAdvantage => "distance-advantage",
            ExplorerKind::RoomFirst => "room-first",
            ExplorerKind::RandomFrontier => "random-frontier",
            ExplorerKind::RandomWalk => "random-walk",
            ExplorerKind::Oracle => "oracle",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(s: &str) -> Result<ExplorerKind> {
        ExplorerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                Error::Config(format!(
                    "explorer {s:?} is not one of {}",
                    ExplorerKind::ALL.map(ExplorerKind::name).join(", ")
                ))
            })
    }
}

/// When the runner re-decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Replan {
    /// As soon as the current target is no longer a frontier (DESIGN.md's default).
    #[default]
    OnChange,
    /// Execute each plan to its end.
    Commit,
}

impl Replan {
    /// The config name.
    pub fn name(self) -> &'static str {
        match self {
            Replan::OnChange => "on-change",
            Replan::Commit => "commit",
        }
    }
}

/// Settings of an exploration run (one episode runner).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExploreConfig {
    /// Which explorer (default: nearest-frontier).
    pub explorer: ExplorerKind,
    /// When to re-decide (default: on-change).
    pub replan: Replan,
    /// `utility`'s weight of path cost against information gain, per action (default: 0.3).
    pub lambda: f64,
    /// Coverage at which an episode counts as covered and ends, in (0, 1] (default: 1.0).
    pub coverage_threshold: f64,
    /// `frontier-tour`'s number of clusters in the tour, the cheapest first, at least 1
    /// (default: 16); also `distance-advantage`'s number of candidates.
    pub tour_clusters: usize,
    /// `distance-advantage`'s weight of a cluster's isolation against its reach cost, >= 0
    /// (0 = nearest-frontier; default: 0.2, the best non-zero weight on validation seeds,
    /// docs/explore/families.md).
    pub advantage: f64,
    /// `room-first`'s extra actions for a cluster outside the agent's room, >= 0
    /// (0 = nearest-frontier; default: 1, the best non-zero penalty on validation seeds: no
    /// penalty beats nearest-frontier beyond noise, and finishing every room first costs
    /// 10-14% on floorplans, docs/explore/families.md).
    pub door_penalty: f64,
    /// Low-level step budget per episode (default: 2000).
    pub max_steps: u32,
    /// Seed of the random explorers' streams, mixed with each env seed (default: 0).
    pub seed: u64,
    /// Egocentric view side, odd, 3..=31 (default: 7).
    pub view_size: usize,
    /// Whether episode stats keep coverage after every step (default: true).
    pub record_curve: bool,
}

impl Default for ExploreConfig {
    fn default() -> Self {
        ExploreConfig {
            explorer: ExplorerKind::NearestFrontier,
            replan: Replan::OnChange,
            lambda: 0.3,
            tour_clusters: 16,
            advantage: 0.2,
            door_penalty: 1.0,
            coverage_threshold: 1.0,
            max_steps: 2000,
            seed: 0,
            view_size: 7,
            record_curve: true,
        }
    }
}

impl ExploreConfig {
    /// Checks every field's range, naming the field on failure.
    pub fn validate(&self) -> Result<()> {
        if !(self.coverage_threshold > 0.0 && self.coverage_threshold <= 1.0) {
            return Err(Error::Config(format!(
                "coverage_threshold = {} must be in (0, 1]",
                self.coverage_threshold
            )));
        }
        if self.max_steps == 0 {
            return Err(Error::Config("max_steps must be at least 1".into()));
        }
        if !(1..=256).contains(&self.tour_clusters) {
            return Err(Error::Config(format!(
                "tour_clusters = {} must be in 1..=256",
                self.tour_clusters
            )));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(Error::Config(format!(
                "lambda = {} must be finite and >= 0",
                self.lambda
            )));
        }
        if !(self.advantage.is_finite() && self.advantage >= 0.0) {
            return Err(Error::Config(format!(
                "advantage = {} must be finite and >= 0",
                self.advantage
            )));
        }
        if !(self.door_penalty.is_finite() && self.door_penalty >= 0.0) {
            return Err(Error::Config(format!(
                "door_penalty = {} must be finite and >= 0",
                self.door_penalty
            )));
        }
        if self.view_size.is_multiple_of(2) || !(3..=31).contains(&self.view_size) {
            return Err(Error::Config(format!(
                "view_size = {} must be odd and in 3..=31",
                self.view_size
            )));
        }
        Ok(())
    }

    /// The explorer this config names.
    pub fn make_explorer(&self) -> Box<dyn Explorer> {
        match self.explorer {
            ExplorerKind::NearestFrontier => Box::new(NearestFrontier),
            ExplorerKind::Utility => Box::new(Utility::new(self.lambda, self.view_size)),
            ExplorerKind::FrontierTour => Box::new(FrontierTour::new(self.tour_clusters)),
            ExplorerKind::DistanceAdvantage => {
                Box::new(DistanceAdvantage::new(self.advantage, self.tour_clusters))
            }
            ExplorerKind::RoomFirst => Box::new(RoomFirst::new(self.door_penalty)),
            ExplorerKind::RandomFrontier => Box::new(RandomFrontier::new(self.seed)),
            ExplorerKind::RandomWalk => Box::new(RandomWalk::new(self.seed)),
            ExplorerKind::Oracle => Box::new(Oracle::new(self.view_size, self.replan)),
        }
    }
}

/// SplitMix64 of `a` and `b`: the per-episode stream seed of a random explorer, so episodes are
/// independent of each other and of the order they run in (one home: [`fnav_base::mix_seed`]).
pub use fnav_base::mix_seed;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_parse_and_validate() {
        let c = ExploreConfig::default();
        c.validate().unwrap();
        let s = serde_json::to_string(&c).unwrap();
        assert!(s.contains("\"nearest-frontier\"") && s.contains("\"on-change\""));
        let back: ExploreConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(back, c);
        let partial: ExploreConfig =
            serde_json::from_str(r#"{"explorer": "utility", "lambda": 1.0}"#).unwrap();
        assert_eq!(partial.explorer, ExplorerKind::Utility);
        assert_eq!(partial.max_steps, 2000);
        assert!(serde_json::from_str::<ExploreConfig>(r#"{"lamda": 1.0}"#).is_err());
        for bad in [
            ExploreConfig {
                coverage_threshold: 0.0,
                ..c.clone()
            },
            ExploreConfig {
                max_steps: 0,
                ..c.clone()
            },
            ExploreConfig {
                lambda: f64::NAN,
                ..c.clone()
            },
            ExploreConfig {
                view_size: 8,
                ..c.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        for k in ExplorerKind::ALL {
            assert_eq!(ExplorerKind::from_name(k.name()).unwrap(), k);
        }
        assert!(ExplorerKind::from_name("nearest").is_err());
    }

    #[test]
    fn mixed_seeds_differ() {
        assert_ne!(mix_seed(0, 1), mix_seed(0, 2));
        assert_ne!(mix_seed(1, 1), mix_seed(0, 1));
        assert_eq!(mix_seed(5, 7), mix_seed(5, 7));
    }
}
