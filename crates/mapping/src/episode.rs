//! The exploration episode: DESIGN.md's decision rule, budget and statistics.
//!
//! `reset(seed)`, then repeat: compute frontier clusters and one pose-planner pass from the
//! agent, let the [`Explorer`] choose, plan to the chosen cluster's reach pose (standing on its
//! target facing an unseen neighbour) and execute it step by step. With
//! [`Replan::OnChange`] the runner re-decides as soon as the target is no longer a frontier; with
//! [`Replan::Commit`] it finishes each plan. A blocked plan always re-decides. The episode ends
//! when coverage reaches the threshold (*covered*), the step budget is spent, or no reachable
//! frontier is left. The goal is plain floor and MiniGrid's `max_steps` is lifted.
//!
//! Records for datasets and plots stream through an [`EpisodeObserver`], so the runner itself
//! keeps nothing per step beyond the optional coverage curve.

use std::sync::Arc;

use fnav_world::{Action, Layout, Pos, make};

use crate::error::Result;
use crate::executor::{Control, Executor, StepReport};
use crate::explorer::{Choice, DecisionContext, ExploreConfig, Explorer, Replan};
use crate::frontier::Frontiers;
use crate::observed_map::ObservedMap;
use crate::pose::Pose;
use crate::pose_planner::PosePlanner;

/// What one episode did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeStats {
    /// Env seed.
    pub seed: u64,
    /// Coverage reached the threshold within the budget.
    pub covered: bool,
    /// Low-level steps taken.
    pub steps: u32,
    /// Sub-goals decided (frontier choices; random walk makes none).
    pub decisions: u32,
    /// Final coverage.
    pub coverage: f64,
    /// Coverage after the first observation, before any step.
    pub initial_coverage: f64,
    /// Reachable cells of the true map.
    pub reachable: u32,
    /// The episode ended early because no reachable frontier was left.
    pub stuck: bool,
    /// Coverage after each step (`curve[k]` after step `k + 1`), when recorded.
    pub curve: Vec<f32>,
}

impl EpisodeStats {
    /// Starts the stats of episode `seed` on `exec` just reset to it (the curve buffer is
    /// kept, emptied): every explorer's episode loop begins with this.
    pub fn begin(&mut self, seed: u64, exec: &Executor) {
        self.seed = seed;
        self.covered = false;
        self.stuck = false;
        self.steps = 0;
        self.decisions = 0;
        self.curve.clear();
        self.reachable = exec.coverage().reachable_cells();
        self.initial_coverage = exec.coverage().fraction();
    }

    /// Coverage after `step` steps (0 = before any step; after the end, the final coverage).
    /// Needs the curve.
    pub fn coverage_after(&self, step: u32) -> f64 {
        if step == 0 {
            return self.initial_coverage;
        }
        self.curve
            .get(step as usize - 1)
            .map_or(self.coverage, |&c| c as f64)
    }

    /// The first step count at which coverage reached `fraction`, if it did. Needs the curve.
    pub fn steps_to(&self, fraction: f64) -> Option<u32> {
        if self.initial_coverage >= fraction {
            return Some(0);
        }
        // Compare in f32, the curve's precision, so `steps_to(1.0)` finds full coverage.
        let f = fraction as f32;
        self.curve
            .iter()
            .position(|&c| c >= f)
            .map(|k| k as u32 + 1)
    }
}

/// One decision, as the expert dataset records it.
#[derive(Clone, Copy, Debug)]
pub struct DecisionRecord<'a> {
    /// Decision index in the episode (0-based).
    pub index: u32,
    /// Steps taken before it.
    pub step: u32,
    /// The map at decision time: canvas encoding ([`ObservedMap::objects`]), full cells, mask.
    pub map: &'a ObservedMap,
    /// Agent canvas pose and heading.
    pub agent: Pose,
    /// All clusters with targets and costs.
    pub frontiers: &'a Frontiers,
    /// Index of the chosen cluster.
    pub chosen: usize,
    /// Its target cell (canvas).
    pub target: Pos,
    /// The pose the plan goes to.
    pub reach: Pose,
    /// The plan.
    pub plan: &'a [Action],
}

/// One low-level step.
#[derive(Clone, Copy, Debug)]
pub struct StepRecord {
    /// Steps taken including this one.
    pub step: u32,
    /// The action.
    pub action: Action,
    /// Coverage after it.
    pub coverage: f64,
    /// Cells first seen by its observation.
    pub newly_seen: u32,
    /// Agent canvas pose after it.
    pub agent: Pose,
}

/// Receives an episode's records as they happen (the expert data generator streams them to
/// disk). Every method defaults to doing nothing.
pub trait EpisodeObserver {
    /// After reset and the first observation.
    fn on_reset(&mut self, exec: &Executor) {
        let _ = exec;
    }
    /// Whether decision records must carry every cluster's target and reach cost (costs a full
    /// pose search per decision even for nearest-frontier).
    fn wants_all_targets(&self) -> bool {
        false
    }
    /// After a sub-goal is chosen and planned, before executing it.
    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        let _ = rec;
    }
    /// After each low-level step.
    fn on_step(&mut self, exec: &Executor, rec: &StepRecord) {
        let _ = (exec, rec);
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl EpisodeObserver for NoObserver {}

/// Runs exploration episodes with one explorer on one layout, reusing every buffer.
#[derive(Debug)]
pub struct EpisodeRunner {
    exec: Executor,
    planner: PosePlanner,
    frontiers: Frontiers,
    explorer: Box<dyn Explorer>,
    config: ExploreConfig,
    plan: Vec<Action>,
}

/// Anything that runs exploration episodes under DESIGN.md's rules and books them into
/// [`EpisodeStats`]: the classical [`EpisodeRunner`] and the learned explorers built above
/// this layer, so callers (the explorer registry, `explore`, GIF recording) treat them alike.
pub trait RunEpisode: Send {
    /// Runs episode `seed` into `stats` (its curve buffer is reused), streaming records to
    /// `observer`.
    fn run_with(&mut self, seed: u64, stats: &mut EpisodeStats, observer: &mut dyn EpisodeObserver);

    /// Runs episode `seed` and returns its stats.
    fn run(&mut self, seed: u64) -> EpisodeStats {
        let mut stats = EpisodeStats::default();
        self.run_with(seed, &mut stats, &mut NoObserver);
        stats
    }
}

impl RunEpisode for EpisodeRunner {
    fn run_with(
        &mut self,
        seed: u64,
        stats: &mut EpisodeStats,
        observer: &mut dyn EpisodeObserver,
    ) {
        EpisodeRunner::run_with(self, seed, stats, observer);
    }

    fn run(&mut self, seed: u64) -> EpisodeStats {
        EpisodeRunner::run(self, seed)
    }
}

impl EpisodeRunner {
    /// A runner for a MiniGrid id (e.g. `MiniGrid-FourRooms-v0`) with the explorer the config
    /// names.
    pub fn new(env_id: &str, config: ExploreConfig) -> Result<EpisodeRunner> {
        EpisodeRunner::with_layout(make(env_id)?, config)
    }

    /// A runner on a layout.
    pub fn with_layout(layout: Arc<dyn Layout>, config: ExploreConfig) -> Result<EpisodeRunner> {
        let explorer = config.make_explorer();
        EpisodeRunner::with_explorer(layout, config, explorer)
    }

    /// A runner with a custom explorer (the config's `explorer` field is then ignored).
    pub fn with_explorer(
        layout: Arc<dyn Layout>,
        config: ExploreConfig,
        explorer: Box<dyn Explorer>,
    ) -> Result<EpisodeRunner> {
        config.validate()?;
        Ok(EpisodeRunner {
            exec: Executor::new(layout, config.view_size)?,
            planner: PosePlanner::new(),
            frontiers: Frontiers::new(),
            explorer,
            config,
            plan: Vec::with_capacity(256),
        })
    }

    /// The config.
    pub fn config(&self) -> &ExploreConfig {
        &self.config
    }

    /// The executor (env, map, coverage) of the last episode.
    pub fn executor(&self) -> &Executor {
        &self.exec
    }

    /// The frontiers of the last decision.
    pub fn frontiers(&self) -> &Frontiers {
        &self.frontiers
    }

    /// Runs episode `seed` and returns its stats.
    pub fn run(&mut self, seed: u64) -> EpisodeStats {
        let mut stats = EpisodeStats::default();
        self.run_with(seed, &mut stats, &mut NoObserver);
        stats
    }

    /// Runs episode `seed` into `stats` (its curve buffer is reused), streaming records to
    /// `observer`.
    pub fn run_with(
        &mut self,
        seed: u64,
        stats: &mut EpisodeStats,
        observer: &mut dyn EpisodeObserver,
    ) {
        let cfg = &self.config;
        let threshold = cfg.coverage_threshold;
        let max_steps = cfg.max_steps;
        let record_curve = cfg.record_curve;
        let on_change = cfg.replan == Replan::OnChange;
        self.exec.reset(seed);
        self.explorer.reset(seed);
        stats.begin(seed, &self.exec);
        observer.on_reset(&self.exec);
        let covered = |e: &Executor| e.coverage().fraction() >= threshold;
        while !covered(&self.exec) && self.exec.steps() < max_steps {
            if self.explorer.uses_frontiers() {
                if self.explorer.needs_all_targets() || observer.wants_all_targets() {
                    self.frontiers.update(self.exec.map(), &mut self.planner);
                } else {
                    self.frontiers
                        .update_nearest(self.exec.map(), &mut self.planner);
                }
            }
            let ctx = DecisionContext {
                map: self.exec.map(),
                frontiers: &self.frontiers,
                planner: &self.planner,
                step: self.exec.steps(),
                env: self.exec.env(),
            };
            let choice = self.explorer.choose(&ctx);
            if matches!(choice, Choice::Waypoint(_)) {
                stats.decisions += 1;
            }
            match choice {
                Choice::Stop => {
                    stats.stuck = true;
                    break;
                }
                Choice::Action(a) | Choice::Waypoint(a) => {
                    let rep = self.exec.step(a);
                    record_step(&self.exec, &rep, stats, record_curve, observer);
                }
                Choice::Cluster(k) => {
                    let c = self.frontiers.clusters()[k];
                    let (Some(target), Some(reach)) = (c.target, c.reach) else {
                        stats.stuck = true;
                        break;
                    };
                    if !self.planner.path(reach, &mut self.plan) || self.plan.is_empty() {
                        stats.stuck = true;
                        break;
                    }
                    observer.on_decision(&DecisionRecord {
                        index: stats.decisions,
                        step: self.exec.steps(),
                        map: self.exec.map(),
                        agent: self.exec.map().agent(),
                        frontiers: &self.frontiers,
                        chosen: k,
                        target,
                        reach,
                        plan: &self.plan,
                    });
                    stats.decisions += 1;
                    // However the plan ends (done, stopped, or blocked by what its steps
                    // revealed), the loop decides again, so a blocked plan re-decides in both
                    // replan modes.
                    self.exec.follow(&self.plan, |e, rep| {
                        record_step(e, rep, stats, record_curve, observer);
                        if covered(e)
                            || e.steps() >= max_steps
                            || (on_change && !e.map().is_frontier(target))
                        {
                            Control::Stop
                        } else {
                            Control::Continue
                        }
                    });
                }
            }
        }
        stats.steps = self.exec.steps();
        stats.coverage = self.exec.coverage().fraction();
        stats.covered = covered(&self.exec);
    }
}

/// Books one step of any explorer's episode: the coverage curve (when `record_curve`) and the
/// observer's step record.
pub fn record_step(
    e: &Executor,
    rep: &StepReport,
    stats: &mut EpisodeStats,
    record_curve: bool,
    observer: &mut dyn EpisodeObserver,
) {
    let cov = e.coverage().fraction();
    if record_curve {
        stats.curve.push(cov as f32);
    }
    observer.on_step(
        e,
        &StepRecord {
            step: e.steps(),
            action: rep.action.expect("a step report carries its action"),
            coverage: cov,
            newly_seen: rep.update.newly_seen,
            agent: e.map().agent(),
        },
    );
}

/// Step counts at which `explore --json` reports mean coverage (`coverage_at`).
pub const COVERAGE_AT: [u32; 4] = [25, 50, 75, 100];

/// Mean coverage after `step` low-level steps over `stats` (an episode that ended earlier counts
/// with its final coverage). Needs the episodes' curves.
pub fn mean_coverage_after(stats: &[EpisodeStats], step: u32) -> f64 {
    stats.iter().map(|s| s.coverage_after(step)).sum::<f64>() / stats.len().max(1) as f64
}

/// Mean of [`EpisodeStats::steps_to`]`(fraction)` over the episodes that reached `fraction`
/// (`None` when none did).
pub fn mean_steps_to(stats: &[EpisodeStats], fraction: f64) -> Option<f64> {
    let v: Vec<u32> = stats.iter().filter_map(|s| s.steps_to(fraction)).collect();
    (!v.is_empty()).then(|| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64)
}

/// Aggregates over episodes, as the CLI's `explore --json` and the README table report them.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ExploreSummary {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes covered.
    pub covered: usize,
    /// Mean low-level steps over covered episodes.
    pub steps_mean: f64,
    /// Median steps over covered episodes (numpy's linear interpolation).
    pub steps_median: f64,
    /// 90th percentile of steps over covered episodes (numpy's linear interpolation).
    pub steps_p90: f64,
    /// Mean decisions (sub-goals) over covered episodes.
    pub subgoals_mean: f64,
    /// Mean final coverage over all episodes.
    pub coverage_mean: f64,
}

/// numpy's default (linear) percentile of sorted values.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

impl ExploreSummary {
    /// The summary as Markdown table cells: `covered/episodes | steps mean | median | p90 |
    /// sub-goals` (the README's explorer tables).
    pub fn table_cells(&self) -> String {
        format!(
            "{}/{} | {:.1} | {:.1} | {:.1} | {:.1}",
            self.covered,
            self.episodes,
            self.steps_mean,
            self.steps_median,
            self.steps_p90,
            self.subgoals_mean
        )
    }

    /// Summarises episodes; step statistics are over covered episodes (NaN if none).
    pub fn from_stats(stats: &[EpisodeStats]) -> ExploreSummary {
        let covered: Vec<&EpisodeStats> = stats.iter().filter(|s| s.covered).collect();
        let mut steps: Vec<f64> = covered.iter().map(|s| s.steps as f64).collect();
        steps.sort_by(f64::total_cmp);
        let n = covered.len();
        let mean = |v: &mut dyn Iterator<Item = f64>| {
            if n == 0 {
                f64::NAN
            } else {
                v.sum::<f64>() / n as f64
            }
        };
        ExploreSummary {
            episodes: stats.len(),
            covered: n,
            steps_mean: mean(&mut steps.iter().copied()),
            steps_median: percentile(&steps, 50.0),
            steps_p90: percentile(&steps, 90.0),
            subgoals_mean: mean(&mut covered.iter().map(|s| s.decisions as f64)),
            coverage_mean: stats.iter().map(|s| s.coverage).sum::<f64>()
                / stats.len().max(1) as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explorer::ExplorerKind;

    #[test]
    fn nearest_frontier_covers_a_fourrooms_episode() {
        let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", ExploreConfig::default()).unwrap();
        let s = r.run(100000);
        assert!(s.covered, "{s:?}");
        assert_eq!(s.reachable, 260);
        assert_eq!(s.curve.len(), s.steps as usize);
        assert!(s.curve.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(s.steps_to(1.0), Some(s.steps));
        assert!(s.decisions > 2);
    }

    #[test]
    fn percentile_matches_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 50.0), 2.5);
        assert!((percentile(&v, 90.0) - 3.7).abs() < 1e-12);
    }

    #[test]
    fn random_walk_makes_no_decisions() {
        let cfg = ExploreConfig {
            explorer: ExplorerKind::RandomWalk,
            max_steps: 50,
            ..ExploreConfig::default()
        };
        let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", cfg).unwrap();
        let s = r.run(100001);
        assert_eq!(s.steps, 50);
        assert_eq!(s.decisions, 0);
    }
}
