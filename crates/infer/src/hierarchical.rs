//! The hierarchical explorer (DESIGN.md, "Hierarchical explorer"): a global [`Proposer`] names a
//! sub-goal cell, the [`LocalDriver`] drives the local policy there on the growing observed map
//! until the cell is reached or its budget `2 * optimal + 10` ends, then the proposer proposes
//! again.
//!
//! A proposal is *wasted* — no step, the proposer is asked again — when its cell is off the
//! canvas, unseen, not traversable, the agent's own cell, or cut off (no left/right/forward path
//! on the observed map); otherwise it is *used* and counts as a sub-goal (`decisions`). These
//! are the global task's rules, so the polar policy's used/wasted history means what it meant in
//! training. The episode ends covered (coverage threshold), at the step budget (2000 low-level
//! steps), at the proposal cap (1000, as the global task, or half a larger step budget: a
//! wasted proposal costs no step, so without a cap a proposer that only wastes would never end), or *stuck* when the proposer has
//! nothing to propose (after turning on the spot where a frontier's reach pose is a turn on
//! the agent's own cell, which no cell goal expresses). With [`Replan::OnChange`] a drive toward a frontier cell also ends as soon
//! as that cell stops being a frontier (the classical on-change rule); the default is
//! [`Replan::Commit`], DESIGN.md's "until the sub-goal is reached or its budget ends".
//!
//! A drive that runs out of its budget would fail again from the same place on the same map
//! (the local policy is deterministic), and in practice fails again from nearby places too, so
//! its goal is passed to the proposer as one to *avoid* for the rest of the episode
//! ([`ProposalContext::avoid`]); the frontier proposers then take another cell of the same
//! cluster or their next choice, and come back to it only when nothing else is left (without this, nearest-frontier proposals
//! re-drive one goal the policy cannot reach — typically around a wall — until the step budget
//! is gone). When the proposer does come back to an avoided goal, that drive samples the local
//! policy's actions (seeded by the env seed and the proposal index) instead of taking the
//! argmax, so it does not replay the loop that failed.
//!
//! Results are the classical explorers' [`EpisodeStats`] (coverage curve included when asked),
//! so `explore --json` reports them the same way; [`HierarchicalExplorer::last_episode`] adds
//! the proposal bookkeeping.

use std::sync::Arc;

use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeStats, Executor, ExploreConfig, Frontiers, Pose,
    PosePlanner, Replan, RunEpisode, record_step,
};
use fnav_tasks::global_task::HISTORY;
use fnav_world::{Layout, Pos};
use serde::{Deserialize, Serialize};

use crate::local_driver::{DriveEnd, DriveLimits, LocalDriver};
use crate::proposer::{ProposalContext, Proposer};
use crate::{Error, Result};

/// Settings of the hierarchical explorer: the classical explorers' episode settings (budget,
/// coverage threshold, replan rule, view, curve), so both run under one set of rules, plus
/// the proposal cap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HierarchicalConfig {
    /// `max_steps` (low-level step budget, default 2000), `coverage_threshold` (default 1.0),
    /// `replan` (`commit`: drive until the goal or the drive budget; `on-change`: also stop
    /// when a frontier goal stops being a frontier; default here: commit), `view_size` and
    /// `record_curve`; the explorer, lambda and seed fields are not used.
    pub explore: ExploreConfig,
    /// Proposals per episode at most, used or wasted (default: 1000).
    pub max_proposals: u32,
}

impl Default for HierarchicalConfig {
    fn default() -> Self {
        HierarchicalConfig {
            explore: ExploreConfig {
                replan: Replan::Commit,
                ..ExploreConfig::default()
            },
            max_proposals: 1000,
        }
    }
}

impl HierarchicalConfig {
    /// The settings of a hierarchical episode under the classical rules `explore`: the
    /// proposal cap is 1000 (the global task's) up to the default 2000-step budget and half the
    /// step budget beyond, so a large map explored under a large budget is not cut off by the
    /// cap (a 128x128 floorplan takes over 2000 sub-goals) while a proposer that only wastes
    /// still ends.
    pub fn with(explore: &ExploreConfig) -> HierarchicalConfig {
        HierarchicalConfig {
            explore: explore.clone(),
            max_proposals: 1000.max(explore.max_steps / 2),
        }
    }

    /// Checks every field's range, naming the field on failure.
    pub fn validate(&self) -> Result<()> {
        if self.max_proposals == 0 {
            return Err(Error::Config(
                "hierarchical explorer: max_proposals must be at least 1".into(),
            ));
        }
        self.explore
            .validate()
            .map_err(|e| Error::Config(format!("hierarchical explorer: {e}")))
    }
}

/// Proposal bookkeeping of the last episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct HierarchicalEpisode {
    /// Proposals made (used and wasted).
    pub proposals: u32,
    /// Wasted proposals.
    pub wasted: u32,
    /// Drives that reached their goal.
    pub reached: u32,
    /// Drives cut off by their budget `2 * optimal + 10`.
    pub budget_ends: u32,
    /// Drives stopped by the on-change rule.
    pub target_gone: u32,
    /// Turns on the spot the explorer took itself (nothing else left to propose).
    pub turns: u32,
    /// Actions the planner took for a spinning local policy ([`crate::local::DriveOutcome::rescues`]).
    pub rescues: u32,
    /// Actions the local policy took.
    pub policy_actions: u32,
}

/// Proposer + local driver on one layout (see the module docs); reuses every buffer.
#[derive(Debug)]
pub struct HierarchicalExplorer {
    exec: Executor,
    driver: LocalDriver,
    proposer: Box<dyn Proposer>,
    cfg: HierarchicalConfig,
    frontiers: Frontiers,
    planner: PosePlanner,
    history: Vec<(Pos, bool)>,
    /// Goals whose drive ran out of budget this episode.
    avoid: Vec<Pos>,
    last: HierarchicalEpisode,
}

impl HierarchicalExplorer {
    /// An explorer on `layout`; fails when the settings are out of range or a network does not
    /// fit the layout's canvas.
    pub fn new(
        layout: Arc<dyn Layout>,
        cfg: HierarchicalConfig,
        driver: LocalDriver,
        proposer: Box<dyn Proposer>,
    ) -> Result<HierarchicalExplorer> {
        cfg.validate()?;
        let exec = Executor::new(layout, cfg.explore.view_size)
            .map_err(|e| Error::Config(e.to_string()))?;
        let side = exec.map().side();
        driver.check_side(side)?;
        proposer.check_side(side)?;
        Ok(HierarchicalExplorer {
            exec,
            driver,
            proposer,
            cfg,
            frontiers: Frontiers::new(),
            planner: PosePlanner::new(),
            history: Vec::with_capacity(HISTORY + 1),
            avoid: Vec::new(),
            last: HierarchicalEpisode::default(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &HierarchicalConfig {
        &self.cfg
    }

    /// The proposer's name.
    pub fn proposer_name(&self) -> &'static str {
        self.proposer.name()
    }

    /// The executor (env, map, coverage) of the last episode.
    pub fn executor(&self) -> &Executor {
        &self.exec
    }

    /// Proposal bookkeeping of the last episode.
    pub fn last_episode(&self) -> HierarchicalEpisode {
        self.last
    }
}

/// An episode of the hierarchical explorer: `observer` sees the reset, every step, and each
/// used proposal as a decision record whose `target` is the proposed cell, `reach` that cell in
/// the current heading, `plan` empty (the local policy has none) and `chosen` the frontier
/// cluster holding the cell (`usize::MAX` when none does, e.g. a polar proposal onto a
/// non-frontier cell).
impl RunEpisode for HierarchicalExplorer {
    fn run_with(
        &mut self,
        seed: u64,
        stats: &mut EpisodeStats,
        observer: &mut dyn EpisodeObserver,
    ) {
        let cfg = self.cfg.clone();
        let threshold = cfg.explore.coverage_threshold;
        let record_curve = cfg.explore.record_curve;
        let limits = DriveLimits {
            max_steps: cfg.explore.max_steps,
            coverage_threshold: threshold,
            on_change: cfg.explore.replan == Replan::OnChange,
        };
        self.exec.reset(seed);
        self.proposer.reset(seed);
        self.history.clear();
        self.avoid.clear();
        self.last = HierarchicalEpisode::default();
        stats.begin(seed, &self.exec);
        observer.on_reset(&self.exec);
        let covered = |e: &Executor| e.coverage().fraction() >= threshold;
        while !covered(&self.exec)
            && self.exec.steps() < cfg.explore.max_steps
            && self.last.proposals < cfg.max_proposals
        {
            if self.proposer.uses_frontiers() {
                self.frontiers.update(self.exec.map(), &mut self.planner);
            }
            let ctx = ProposalContext {
                map: self.exec.map(),
                frontiers: &self.frontiers,
                planner: &self.planner,
                history: &self.history,
                step: self.exec.steps(),
                proposals: self.last.proposals,
                avoid: &self.avoid,
            };
            let Some(g) = self.proposer.propose(&ctx) else {
                if self.turn_on_the_spot(stats, observer) {
                    continue;
                }
                stats.stuck = true;
                break;
            };
            self.last.proposals += 1;
            let map = self.exec.map();
            let valid = map.index(g).is_some()
                && map.is_seen(g)
                && map.passage_at(g).traversable()
                && g != map.agent().pos;
            // A goal whose argmax drive ran out of budget is retried with sampled actions.
            let retry = self.avoid.contains(&g);
            self.driver.set_sampling(
                retry.then(|| {
                    fnav_mapping::explorer::mix_seed(seed, u64::from(self.last.proposals))
                }),
            );
            let nav = if valid {
                self.driver.start(map, g)
            } else {
                None
            };
            let used = nav.is_some();
            if used {
                let chosen = (0..self.frontiers.clusters().len())
                    .find(|&k| {
                        map.index(g).is_some_and(|i| {
                            self.frontiers
                                .cluster_cells(k)
                                .binary_search(&(i as u32))
                                .is_ok()
                        })
                    })
                    .unwrap_or(usize::MAX);
                observer.on_decision(&DecisionRecord {
                    index: stats.decisions,
                    step: self.exec.steps(),
                    map,
                    agent: map.agent(),
                    frontiers: &self.frontiers,
                    chosen,
                    target: g,
                    reach: Pose::new(g, map.agent().dir),
                    plan: &[],
                });
                let out = self
                    .driver
                    .drive_started(&mut self.exec, &limits, &mut |e, rep| {
                        record_step(e, rep, stats, record_curve, observer)
                    });
                self.last.rescues += out.rescues;
                self.last.policy_actions += out.policy_actions;
                match out.end {
                    DriveEnd::Reached => self.last.reached += 1,
                    DriveEnd::Budget => {
                        self.last.budget_ends += 1;
                        if !self.avoid.contains(&g) {
                            self.avoid.push(g);
                        }
                    }
                    DriveEnd::TargetGone => self.last.target_gone += 1,
                    DriveEnd::Covered | DriveEnd::EpisodeBudget | DriveEnd::Unreachable => {}
                }
            }
            if used {
                stats.decisions += 1;
            } else {
                self.last.wasted += 1;
            }
            self.history.insert(0, (g, used));
            self.history.truncate(HISTORY);
        }
        stats.steps = self.exec.steps();
        stats.coverage = self.exec.coverage().fraction();
        stats.covered = covered(&self.exec);
    }
}

impl HierarchicalExplorer {
    /// When nothing is left to propose but a frontier cluster's reach pose is a turn on the
    /// agent's own cell (a dead end at the start: the unseen cell behind, walls either side),
    /// which no cell goal expresses and the local policy cannot drive, the explorer turns there
    /// itself by the planner's plan, as the driver toggles doors: one sub-goal, its actions
    /// recorded like the policy's. Returns whether it turned.
    fn turn_on_the_spot(
        &mut self,
        stats: &mut EpisodeStats,
        observer: &mut dyn EpisodeObserver,
    ) -> bool {
        if !self.proposer.uses_frontiers() {
            return false;
        }
        let agent = self.exec.map().agent();
        let Some((k, reach)) = (0..self.frontiers.clusters().len())
            .filter_map(|k| {
                let c = &self.frontiers.clusters()[k];
                c.reach
                    .filter(|r| r.pos == agent.pos && *r != agent)
                    .map(|r| (c.reach_cost, k, r))
            })
            .min_by_key(|&(cost, k, _)| (cost, k))
            .map(|(_, k, r)| (k, r))
        else {
            return false;
        };
        let mut plan = Vec::new();
        if !self.planner.path(reach, &mut plan) || plan.is_empty() {
            return false;
        }
        observer.on_decision(&DecisionRecord {
            index: stats.decisions,
            step: self.exec.steps(),
            map: self.exec.map(),
            agent,
            frontiers: &self.frontiers,
            chosen: k,
            target: agent.pos,
            reach,
            plan: &plan,
        });
        for &a in &plan {
            if self.exec.steps() >= self.cfg.explore.max_steps {
                break;
            }
            let rep = self.exec.step(a);
            record_step(
                &self.exec,
                &rep,
                stats,
                self.cfg.explore.record_curve,
                observer,
            );
        }
        stats.decisions += 1;
        self.last.turns += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proposer::NearestFrontierProposer;
    use fnav_mapping::ObservedMap;
    use fnav_world::make;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn driver() -> LocalDriver {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/local_policy.safetensors");
        LocalDriver::load(&path).expect("shipped local policy loads")
    }

    fn explorer(p: Box<dyn Proposer>, cfg: HierarchicalConfig) -> HierarchicalExplorer {
        HierarchicalExplorer::new(make("MiniGrid-FourRooms-v0").unwrap(), cfg, driver(), p).unwrap()
    }

    /// Bad proposers: `Unseen` proposes unseen or off-canvas cells (always wasted), `Far`
    /// proposes the seen free cell farthest from the agent (a long drive every time), `Random`
    /// any canvas cell (mostly wasted, sometimes a long drive).
    #[derive(Debug)]
    enum Bad {
        Unseen,
        Far,
        Random(Box<ChaCha8Rng>),
    }

    fn far_cell(map: &ObservedMap) -> Pos {
        let a = map.agent().pos;
        let side = map.side() as i32;
        (0..side)
            .flat_map(|x| (0..side).map(move |y| Pos::new(x, y)))
            .filter(|&p| map.is_seen(p) && map.passage_at(p).traversable())
            .max_by_key(|&p| ((p - a).x.abs() + (p - a).y.abs(), p.x, p.y))
            .unwrap_or(a)
    }

    impl Proposer for Bad {
        fn name(&self) -> &'static str {
            "bad"
        }
        fn uses_frontiers(&self) -> bool {
            false
        }
        fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
            Some(match self {
                Bad::Unseen if ctx.proposals.is_multiple_of(2) => Pos::new(-3, 7),
                Bad::Unseen => Pos::new(0, 0),
                Bad::Far => far_cell(ctx.map),
                Bad::Random(rng) => Pos::new(rng.random_range(-2..42), rng.random_range(-2..42)),
            })
        }
    }

    /// A dead-end start facing the wall: the only frontier is the agent's own cell (the cell
    /// behind it is unseen), whose reach pose is a turn on the spot that no cell goal
    /// expresses. The explorer turns there itself (two turns: left, left) and then explores
    /// the map to the end; before, the episode ended stuck after 0 steps.
    #[test]
    fn a_dead_end_start_turns_on_the_spot() {
        let state = fnav_world::textmap::parse(
            "#######\n#.....#\n#.#.#.#\n#.#v#.#\n#######\n",
            std::path::Path::new("dead_end.txt"),
        )
        .unwrap();
        let layout: Arc<dyn Layout> = Arc::new(fnav_world::layout::FixedLayout::new(state));
        let mut h = HierarchicalExplorer::new(
            layout,
            HierarchicalConfig::default(),
            driver(),
            Box::new(NearestFrontierProposer),
        )
        .unwrap();
        let mut rec = Vec::new();
        struct Actions<'a>(&'a mut Vec<fnav_world::Action>);
        impl fnav_mapping::EpisodeObserver for Actions<'_> {
            fn on_step(&mut self, _: &Executor, r: &fnav_mapping::StepRecord) {
                self.0.push(r.action);
            }
        }
        let mut stats = EpisodeStats::default();
        h.run_with(0, &mut stats, &mut Actions(&mut rec));
        assert_eq!(h.last_episode().turns, 1, "{:?}", h.last_episode());
        assert_eq!(rec[..2], [fnav_world::Action::Left; 2], "{rec:?}");
        assert!(stats.covered && !stats.stuck, "{stats:?}");
    }

    #[test]
    fn the_loop_ends_within_its_budgets_even_with_bad_proposers() {
        let mut cfg = HierarchicalConfig {
            max_proposals: 150,
            ..HierarchicalConfig::default()
        };
        cfg.explore.max_steps = 200;
        // Loading (and building) the network is the slow part: once.
        let d = driver();
        for (k, seed) in [100_000u64, 100_001].into_iter().enumerate() {
            let bad = [
                Bad::Unseen,
                Bad::Far,
                Bad::Random(Box::new(ChaCha8Rng::seed_from_u64(seed))),
            ];
            for b in bad {
                let name = format!("{b:?}");
                let layout = make("MiniGrid-FourRooms-v0").unwrap();
                let mut h =
                    HierarchicalExplorer::new(layout, cfg.clone(), d.clone(), Box::new(b)).unwrap();
                let s = h.run(seed);
                let e = h.last_episode();
                assert!(s.steps <= 200 && e.proposals <= 150, "{name}: {s:?} {e:?}");
                assert_eq!(s.curve.len(), s.steps as usize);
                assert_eq!(e.proposals, s.decisions + e.wasted);
                assert!(s.steps >= s.decisions, "a used proposal takes a step");
                if name == "Unseen" {
                    assert_eq!((s.steps, e.wasted, e.proposals), (0, 150, 150), "{k}");
                } else {
                    assert!(
                        s.covered || s.steps == 200 || e.proposals == 150,
                        "{name}: {s:?}"
                    );
                }
            }
        }
    }

    /// Nearest-frontier proposals driven by the shipped local policy cover FourRooms, within a
    /// margin of the planner-executed nearest-frontier explorer measured on the same seeds.
    #[test]
    fn nearest_frontier_proposals_cover_fourrooms() {
        let mut h = explorer(
            Box::new(NearestFrontierProposer),
            HierarchicalConfig::default(),
        );
        let mut classical = fnav_mapping::EpisodeRunner::new(
            "MiniGrid-FourRooms-v0",
            fnav_mapping::ExploreConfig {
                replan: Replan::Commit,
                ..Default::default()
            },
        )
        .unwrap();
        let (mut ours, mut theirs) = (0u32, 0u32);
        for seed in 100_000u64..100_006 {
            let s = h.run(seed);
            assert!(s.covered, "seed {seed}: {s:?} {:?}", h.last_episode());
            assert!(!s.stuck && s.steps <= 2000);
            assert_eq!(s.steps_to(1.0), Some(s.steps));
            ours += s.steps;
            theirs += classical.run(seed).steps;
        }
        // The local policy is not the planner, but it is not lost either.
        assert!(
            ours < 2 * theirs,
            "hierarchical {ours} vs planner {theirs} steps"
        );
        // Deterministic: the same seed gives the same episode.
        let a = h.run(100_003);
        assert_eq!(a, h.run(100_003));
    }
}
