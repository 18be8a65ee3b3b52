//! The frontier-selection policy as a [`Proposer`] of the hierarchical explorer: it ranks the
//! frontier clusters exactly as [`LearnedFrontier`](super::LearnedFrontier) does
//! ([`FrontierScorer`]) and proposes the best one's cell goal ([`cluster_goal`]: its target, or
//! its cheapest other cell when the target is the agent's own cell or avoided), for the local
//! policy to drive to. Deterministic (argmax); a goal the local policy just failed to reach on the same
//! map is skipped for the next-ranked one (see [`ProposalContext::avoid`]).

use std::path::Path;

use fnav_learning::burn::tensor::Device;
use fnav_world::Pos;

use super::learned::{FrontierScorer, load_scorer};
use crate::Result;
use crate::explore::proposer::{ProposalContext, Proposer, cluster_goal, first_goal};

/// The frontier-selection policy proposing cells (see the module docs).
#[derive(Clone, Debug)]
pub struct FrontierProposer {
    scorer: FrontierScorer,
}

impl FrontierProposer {
    /// A proposer with `scorer`'s policy.
    pub fn new(scorer: FrontierScorer) -> FrontierProposer {
        FrontierProposer { scorer }
    }

    /// Loads frontier-policy weights; errors name the file.
    pub fn load(path: &Path, device: &Device) -> Result<FrontierProposer> {
        Ok(FrontierProposer::new(load_scorer(path, device)?))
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
