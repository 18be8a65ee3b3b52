//! The distance-advantage explorer: nearest-frontier, with a bonus for the frontiers that the
//! agent would otherwise have to come back for.
//!
//! Greedy nearest-frontier walks to the cheapest cluster, and a cluster left behind (a room
//! corner, a dead end beside the corridor) costs a walk back later. How far back is about the
//! cluster's *isolation*: its distance to the nearest other frontier, since the agent will be
//! somewhere near the other frontiers when it finally returns. Visiting a cluster now saves
//! about its isolation later, at the price of its reach cost now. So each reachable cluster `k`
//! scores
//!
//! ```text
//! score_k = cost_k - weight * isolation_k
//! ```
//!
//! and the lowest score wins (ties: nearest-frontier's order, reach cost then target `(x, y)`).
//! `cost_k` is the reach-pose cost nearest-frontier uses (actions); `isolation_k` is the BFS
//! length from `k`'s target to the nearest other candidate's target over known traversable
//! cells (closed doors passable), plus one action, as [`super::FrontierTour`] measures between
//! clusters. `weight = 0` is nearest-frontier; a weight of 1 visits a cluster first whenever
//! it costs less than its isolation more than the cheapest does. With one cluster there is
//! nothing to come back from, and it is taken.
//!
//! This is the rule issue 14 names ("prefer frontiers the agent would otherwise have to come
//! back for"): the one-step insertion argument of a tour heuristic, without the tour. The
//! candidates are the `max_clusters` cheapest, as for the tour; it costs one BFS per candidate
//! per decision and is deterministic.

use fnav_world::Pos;

use super::frontier_tour::{cheapest_clusters, distances_between, lowest_score, without_choice};
use super::{Choice, DecisionContext, Explorer};
use crate::distance_field::DistanceField;

/// The distance-advantage explorer (see the module docs).
#[derive(Clone, Debug)]
pub struct DistanceAdvantage {
    /// Weight of a cluster's isolation against its reach cost (0 = nearest-frontier).
    pub weight: f64,
    /// Candidates, the cheapest first (at least 1).
    pub max_clusters: usize,
    field: DistanceField,
    /// `(reach cost, target, cluster index)` of the candidates.
    cands: Vec<(u32, Pos, usize)>,
    /// `n x n` BFS lengths between candidates.
    between: Vec<u32>,
}

impl DistanceAdvantage {
    /// A distance-advantage explorer over at most `max_clusters` candidates.
    pub fn new(weight: f64, max_clusters: usize) -> DistanceAdvantage {
        DistanceAdvantage {
            weight,
            max_clusters: max_clusters.max(1),
            field: DistanceField::new(),
            cands: Vec::new(),
            between: Vec::new(),
        }
    }
}

/// The winner among candidates `(reach cost, isolation)` in nearest-frontier order: the lowest
/// `cost - weight * isolation`, the earliest on ties.
pub(crate) fn pick(costs: impl Iterator<Item = (u32, u32)>, weight: f64) -> Option<usize> {
    lowest_score(costs.map(|(cost, isolation)| cost as f64 - weight * isolation as f64))
}

impl Explorer for DistanceAdvantage {
    fn name(&self) -> &'static str {
        "distance-advantage"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        cheapest_clusters(ctx, self.max_clusters, &mut self.cands);
        if let Some(choice) = without_choice(&self.cands) {
            return choice;
        }
        let n = self.cands.len();
        distances_between(ctx, &self.cands, &mut self.field, &mut self.between);
        let between = &self.between;
        let scored = self.cands.iter().enumerate().map(|(i, c)| {
            let isolation = (0..n)
                .filter(|&j| j != i)
                .map(|j| between[i * n + j])
                .min()
                .expect("n >= 2");
            (c.0, isolation)
        });
        let k = pick(scored, self.weight).expect("n >= 2");
        Choice::Cluster(self.cands[k].2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule against a direct reading of its definition on random instances: weight 0 is
    /// always the cheapest (nearest-frontier's pick, the first in order), and every pick has
    /// the lowest score, the earliest among equal scores.
    #[test]
    fn the_pick_has_the_lowest_score_and_weight_zero_is_nearest_frontier() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..500 {
            let n = rng.random_range(1..=8usize);
            let mut c: Vec<(u32, u32)> = (0..n)
                .map(|_| (rng.random_range(1..40), rng.random_range(1..40)))
                .collect();
            c.sort_by_key(|x| x.0);
            assert_eq!(pick(c.iter().copied(), 0.0), Some(0));
            for w in [0.25, 0.5, 1.0, 2.0] {
                let k = pick(c.iter().copied(), w).unwrap();
                let s = |i: usize| c[i].0 as f64 - w * c[i].1 as f64;
                for i in 0..n {
                    assert!(s(k) <= s(i), "pick {k} is not the lowest score");
                    if s(i) == s(k) {
                        assert!(k <= i, "ties go to the earlier candidate");
                    }
                }
            }
        }
        assert_eq!(pick(std::iter::empty(), 1.0), None);
    }
}
