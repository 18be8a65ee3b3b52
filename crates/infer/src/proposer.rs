//! Global policies of the hierarchical explorer: each names the next sub-goal *cell*.
//!
//! A proposer sees the observed map, the frontier clusters (with every target and reach cost,
//! from one full pose search from the agent) and its last proposals; it returns a canvas cell
//! or `None` when it has nothing left to propose (the episode then ends as *stuck*). Whether
//! the cell can be driven to is the explorer's business (see [`crate::explore::hierarchical`]).
//!
//! The local policy drives to a cell in any heading, so a frontier cluster is proposed as its
//! target cell unless that is the agent's own cell — the start cell is a frontier whose reach
//! pose is a turn on the spot, which no cell goal expresses — in which case the cluster's
//! cheapest other cell is proposed ([`cluster_goal`]), as the global task's nearest-frontier
//! proposer does.

use fnav_mapping::{Frontiers, ObservedMap, PosePlanner};
use fnav_world::Pos;

use crate::FrontierScorer;

/// What a proposer sees at a proposal.
#[derive(Clone, Copy, Debug)]
pub struct ProposalContext<'a> {
    /// The observed map (agent pose included).
    pub map: &'a ObservedMap,
    /// Frontier clusters with all targets and reach costs (empty when the proposer's
    /// [`Proposer::uses_frontiers`] is false).
    pub frontiers: &'a Frontiers,
    /// The pose planner after its full search from the agent (stale when frontiers are not
    /// used).
    pub planner: &'a PosePlanner,
    /// The last proposals of this episode, most recent first (at most
    /// [`fnav_tasks::global_task::HISTORY`]), each with whether it was used.
    pub history: &'a [(Pos, bool)],
    /// Low-level steps taken so far.
    pub step: u32,
    /// Proposals made so far this episode.
    pub proposals: u32,
    /// Goals the local policy failed to reach this episode (its budget ran out): the driver is
    /// deterministic and tends to fail the same way again. Frontier proposers skip them while
    /// another goal exists.
    pub avoid: &'a [Pos],
}

/// A global policy of the hierarchical explorer (see the module docs).
pub trait Proposer: Send + std::fmt::Debug {
    /// A short name for reports.
    fn name(&self) -> &'static str;
    /// Whether proposals need the frontier clusters (false skips their computation).
    fn uses_frontiers(&self) -> bool {
        true
    }
    /// Checks that the proposer can read a canvas of side `side` (networks sized for one).
    fn check_side(&self, side: usize) -> crate::Result<()> {
        let _ = side;
        Ok(())
    }
    /// Starts an episode; sampling proposers reseed from the env seed here.
    fn reset(&mut self, env_seed: u64) {
        let _ = env_seed;
    }
    /// The next sub-goal cell (canvas), `None` when nothing is left to propose.
    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos>;
}

/// The cell goal of cluster `k`: its target, or when the target is the agent's own cell or in
/// `avoid`, its cheapest other reachable cell that is neither (ties: smaller `(x, y)`); `None`
/// if it has none.
pub fn cluster_goal(
    map: &ObservedMap,
    frontiers: &Frontiers,
    planner: &PosePlanner,
    k: usize,
    avoid: &[Pos],
) -> Option<Pos> {
    let own = map.agent().pos;
    let ok = |p: Pos| p != own && !avoid.contains(&p);
    match frontiers.clusters()[k].target {
        Some(t) if ok(t) => Some(t),
        Some(_) => frontiers
            .cluster_cells(k)
            .iter()
            .map(|&i| map.pos(i as usize))
            .filter(|&p| ok(p))
            .filter_map(|p| planner.cell_cost(p).map(|(c, _)| (c, p.x, p.y)))
            .min()
            .map(|(_, x, y)| Pos::new(x, y)),
        None => None,
    }
}

/// The nearest-frontier proposal: the cell goal ([`cluster_goal`], avoiding `avoid`) of the
/// reachable cluster with the cheapest reach pose (ties: smaller target `(x, y)`), skipping
/// clusters without one; when every goal is avoided, the same ignoring `avoid`. `frontiers` must hold all targets
/// ([`Frontiers::update`]).
pub fn frontier_goal(
    map: &ObservedMap,
    frontiers: &Frontiers,
    planner: &PosePlanner,
    avoid: &[Pos],
) -> Option<Pos> {
    let mut order: Vec<(u32, (i32, i32), usize)> = frontiers
        .clusters()
        .iter()
        .enumerate()
        .filter_map(|(k, c)| match (c.target, c.reach) {
            (Some(t), Some(_)) => Some((c.reach_cost, (t.x, t.y), k)),
            _ => None,
        })
        .collect();
    order.sort_unstable();
    first_goal(order.into_iter().map(|(_, _, k)| k), avoid, |k, avoid| {
        cluster_goal(map, frontiers, planner, k, avoid)
    })
}

/// The first cell goal (`goal(k, avoid)`) of `clusters` in order avoiding `avoid`; when every
/// cluster's goals are avoided, the first goal ignoring `avoid`.
pub fn first_goal(
    clusters: impl Iterator<Item = usize> + Clone,
    avoid: &[Pos],
    goal: impl Fn(usize, &[Pos]) -> Option<Pos>,
) -> Option<Pos> {
    clusters
        .clone()
        .find_map(|k| goal(k, avoid))
        .or_else(|| clusters.into_iter().find_map(|k| goal(k, &[])))
}

/// Proposes the nearest frontier ([`frontier_goal`], avoiding the context's failed goals): the
/// classical expert as a proposer, for tests and as the bar for the learned ones.
/// Deterministic.
#[derive(Clone, Copy, Debug, Default)]
pub struct NearestFrontierProposer;

impl Proposer for NearestFrontierProposer {
    fn name(&self) -> &'static str {
        "nearest-frontier"
    }

    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
        frontier_goal(ctx.map, ctx.frontiers, ctx.planner, ctx.avoid)
    }
}

/// The frontier-selection policy as a [`Proposer`]: it ranks the frontier clusters exactly as
/// [`LearnedFrontier`](crate::LearnedFrontier) does ([`FrontierScorer`]) and proposes the
/// best one's cell goal ([`cluster_goal`]: its target, or its cheapest other cell when the
/// target is the agent's own cell or avoided), for the local policy to drive to.
/// Deterministic (argmax); a goal the local policy just failed to reach on the same map is
/// skipped for the next-ranked one (see [`ProposalContext::avoid`]).
#[derive(Clone, Debug)]
pub struct FrontierProposer {
    scorer: FrontierScorer,
}

impl FrontierProposer {
    /// A proposer with `scorer`'s policy.
    pub fn new(scorer: FrontierScorer) -> FrontierProposer {
        FrontierProposer { scorer }
    }
}

impl Proposer for FrontierProposer {
    fn name(&self) -> &'static str {
        "frontier"
    }

    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
        // The best-ranked cluster that has a cell goal (a lone start cell has none), skipping
        // goals the local policy just failed to reach while another exists.
        let ranked = self.scorer.rank(ctx.map, ctx.frontiers);
        first_goal(ranked.iter().map(|r| r.1), ctx.avoid, |k, avoid| {
            cluster_goal(ctx.map, ctx.frontiers, ctx.planner, k, avoid)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_mapping::{Control, Executor};
    use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
    use fnav_world::make;

    /// The same proposals as the global task's nearest-frontier proposer, decision after
    /// decision, when both execute them with the planner.
    #[test]
    fn nearest_frontier_goals_equal_the_global_task_proposer() {
        for seed in [100_000u64, 100_007] {
            let mut task = GlobalTask::new(GlobalConfig::default()).unwrap();
            task.reset(seed);
            let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
            exec.reset(seed);
            let (mut fr, mut fr2) = (Frontiers::new(), Frontiers::new());
            let mut pl = PosePlanner::new();
            let mut plan = Vec::new();
            let mut n = 0;
            while !task.covered() {
                let want = task.nearest_frontier_target(&mut fr2);
                fr.update(exec.map(), &mut pl);
                let got = frontier_goal(exec.map(), &fr, &pl, &[]);
                assert_eq!(got, want, "seed {seed}, proposal {n}");
                let Some(g) = got else { break };
                task.propose(g);
                exec.navigate(&mut pl, &[g], &mut plan, |e, _| {
                    if e.coverage().fraction() >= 1.0 {
                        Control::Stop
                    } else {
                        Control::Continue
                    }
                });
                assert_eq!(exec.map().agent(), task.executor().map().agent());
                n += 1;
            }
            assert!(n > 3 && task.covered());
        }
    }
}
