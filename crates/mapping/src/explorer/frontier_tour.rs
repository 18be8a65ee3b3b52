//! The frontier-tour explorer: the first cluster of a short open tour through the frontier
//! clusters, instead of the nearest one.
//!
//! Greedy nearest-frontier leaves pieces of frontier behind (a room corner seen through a door,
//! a dead end beside the corridor) and walks back for them later. Kulich, Faigl and Přeučil
//! ("On distance utility in the exploration task", ICRA 2011) replace the greedy distance with
//! the length of a travelling-salesman tour through all frontier goals, and FUEL (Zhou et al.,
//! RA-L 2021) plans the same kind of global tour through frontier viewpoints; both report
//! shorter exploration than nearest-frontier. This is that rule on our clusters:
//!
//! - candidates: the `max_clusters` reachable clusters with the cheapest reach poses (the
//!   cheapest always among them, so a single cluster is nearest-frontier's choice);
//! - costs: from the agent to cluster `i` its reach-pose cost (the pose-space plan length, as
//!   nearest-frontier uses); between clusters `i` and `j` the BFS length between their targets
//!   over known traversable cells (closed doors passable) plus one action, a turn's worth;
//! - the tour: an open path from the agent through every candidate, built by nearest-neighbour
//!   insertion from each possible first cluster and improved by 2-opt; the cheapest wins (ties:
//!   the earlier first cluster in reach-cost order), and the agent goes to its first cluster.
//!
//! It re-plans at every decision (the runner's replan rule), so the tour is never stale. The
//! whole search costs `max_clusters` BFS over the canvas plus `O(max_clusters^3)` per
//! decision; deterministic.

use fnav_world::Pos;

use super::{Choice, DecisionContext, Explorer};
use crate::distance_field::DistanceField;
use crate::traversable::Passage;

/// The frontier-tour explorer (see the module docs).
#[derive(Clone, Debug)]
pub struct FrontierTour {
    /// Clusters in the tour, the cheapest first (at least 1).
    pub max_clusters: usize,
    field: DistanceField,
    /// `(reach cost, target, cluster index)` of the candidates.
    cands: Vec<(u32, Pos, usize)>,
    /// `n x n` costs between candidates.
    between: Vec<u32>,
    seq: Vec<usize>,
    best: Vec<usize>,
    used: Vec<bool>,
}

impl FrontierTour {
    /// A tour through at most `max_clusters` clusters.
    pub fn new(max_clusters: usize) -> FrontierTour {
        FrontierTour {
            max_clusters: max_clusters.max(1),
            field: DistanceField::new(),
            cands: Vec::new(),
            between: Vec::new(),
            seq: Vec::new(),
            best: Vec::new(),
            used: Vec::new(),
        }
    }
}

impl Default for FrontierTour {
    fn default() -> Self {
        FrontierTour::new(16)
    }
}

/// Cost of the open path `seq` (agent first, implicit) under `first` (agent to candidate) and
/// `between` (candidate to candidate, `n x n`).
fn path_cost(seq: &[usize], first: &[(u32, Pos, usize)], between: &[u32], n: usize) -> u64 {
    let Some(&s) = seq.first() else { return 0 };
    let mut c = first[s].0 as u64;
    for w in seq.windows(2) {
        c += between[w[0] * n + w[1]] as u64;
    }
    c
}

impl FrontierTour {
    /// Nearest-neighbour path from candidate `start`, then 2-opt, into `self.seq`.
    fn build(&mut self, start: usize) {
        let n = self.cands.len();
        self.used.clear();
        self.used.resize(n, false);
        self.seq.clear();
        self.seq.push(start);
        self.used[start] = true;
        let mut cur = start;
        for _ in 1..n {
            let mut next: Option<(u32, usize)> = None;
            for j in 0..n {
                if !self.used[j] {
                    let key = (self.between[cur * n + j], j);
                    if next.is_none_or(|b| key < b) {
                        next = Some(key);
                    }
                }
            }
            let (_, j) = next.expect("an unused candidate is left");
            self.used[j] = true;
            self.seq.push(j);
            cur = j;
        }
        // 2-opt on the open path with a fixed first cluster: reversing seq[i..=j] (i >= 1)
        // changes the edges (seq[i-1], seq[i]) and (seq[j], seq[j+1]).
        let d = |a: usize, b: usize| self.between[a * n + b] as i64;
        let mut improved = true;
        let mut rounds = 0;
        while improved && rounds < 50 {
            improved = false;
            rounds += 1;
            for i in 1..n.saturating_sub(1) {
                for j in i + 1..n {
                    let (a, b, c) = (self.seq[i - 1], self.seq[i], self.seq[j]);
                    let old = d(a, b) + self.seq.get(j + 1).map_or(0, |&e| d(c, e));
                    let new = d(a, c) + self.seq.get(j + 1).map_or(0, |&e| d(b, e));
                    if new < old {
                        self.seq[i..=j].reverse();
                        improved = true;
                    }
                }
            }
        }
    }
}

impl Explorer for FrontierTour {
    fn name(&self) -> &'static str {
        "frontier-tour"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        cheapest_clusters(ctx, self.max_clusters, &mut self.cands);
        if let Some(choice) = without_choice(&self.cands) {
            return choice;
        }
        let n = self.cands.len();
        distances_between(ctx, &self.cands, &mut self.field, &mut self.between);
        let mut best_cost = u64::MAX;
        for start in 0..n {
            self.build(start);
            let c = path_cost(&self.seq, &self.cands, &self.between, n);
            if c < best_cost {
                best_cost = c;
                self.best.clone_from(&self.seq);
            }
        }
        Choice::Cluster(self.cands[self.best[0]].2)
    }
}

/// The reachable clusters as `(reach cost, target, cluster index)`, in nearest-frontier's
/// order (reach cost, then target `(x, y)`), the cheapest `max` kept: the candidates of
/// `frontier-tour` and `distance-advantage`.
pub(super) fn cheapest_clusters(
    ctx: &DecisionContext<'_>,
    max: usize,
    cands: &mut Vec<(u32, Pos, usize)>,
) {
    cands.clear();
    for (k, c) in ctx.frontiers.clusters().iter().enumerate() {
        if let (Some(t), Some(_)) = (c.target, c.reach) {
            cands.push((c.reach_cost, t, k));
        }
    }
    cands.sort_by_key(|&(cost, t, _)| (cost, t.x, t.y));
    cands.truncate(max);
}

/// The index of the lowest of `scores`, the earliest on ties (candidates come in
/// nearest-frontier order, so ties go its way); `None` when there are none. The pick rule of
/// the explorers that score nearest-frontier's candidates (distance-advantage, room-first).
pub(super) fn lowest_score(scores: impl Iterator<Item = f64>) -> Option<usize> {
    let mut best: Option<(f64, usize)> = None;
    for (k, score) in scores.enumerate() {
        if best.is_none_or(|(b, _)| score < b) {
            best = Some((score, k));
        }
    }
    best.map(|(_, k)| k)
}

/// The choice when there is nothing to weigh: stop without candidates, the only one with one.
pub(super) fn without_choice(cands: &[(u32, Pos, usize)]) -> Option<Choice> {
    match cands {
        [] => Some(Choice::Stop),
        [only] => Some(Choice::Cluster(only.2)),
        _ => None,
    }
}

/// `between[i * n + j]`: the BFS length between candidates `i` and `j`'s targets over known
/// traversable cells (closed doors passable) plus one action, a turn's worth (0 on the
/// diagonal).
pub(super) fn distances_between(
    ctx: &DecisionContext<'_>,
    cands: &[(u32, Pos, usize)],
    field: &mut DistanceField,
    between: &mut Vec<u32>,
) {
    let n = cands.len();
    between.clear();
    between.resize(n * n, 0);
    let grid = ctx.map.plan_grid();
    for i in 0..n {
        field.compute(grid, &[cands[i].1], |p| {
            p == Passage::Free || p == Passage::Door
        });
        for j in 0..n {
            if i != j {
                // Targets are reachable from the agent, so from each other; a miss (not
                // expected) costs as much as a detour can.
                between[i * n + j] = field.get(cands[j].1).map_or(u32::MAX / 4, |d| d + 1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exhaustive search over every order of up to 7 candidates: the heuristic tour is never
    /// shorter than the optimum (it is a real tour) and, on these small random instances,
    /// within 10% of it on average; its first cluster starts a tour of that cost.
    #[test]
    fn tours_are_real_and_near_the_exhaustive_optimum() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut ratio_sum = 0.0;
        let trials = 60;
        for _ in 0..trials {
            let n = rng.random_range(2..=7usize);
            // Points on a plane: Manhattan distances (a metric, like BFS lengths).
            let pts: Vec<(i32, i32)> = (0..n)
                .map(|_| (rng.random_range(0..30), rng.random_range(0..30)))
                .collect();
            let agent = (15, 15);
            let l1 = |a: (i32, i32), b: (i32, i32)| ((a.0 - b.0).abs() + (a.1 - b.1).abs()) as u32;
            let mut t = FrontierTour::new(16);
            t.cands = pts
                .iter()
                .enumerate()
                .map(|(k, &p)| (l1(agent, p), Pos::new(p.0, p.1), k))
                .collect();
            t.between = (0..n * n).map(|k| l1(pts[k / n], pts[k % n])).collect();
            let mut best = u64::MAX;
            for s in 0..n {
                t.build(s);
                let mut sorted = t.seq.clone();
                sorted.sort();
                assert_eq!(
                    sorted,
                    (0..n).collect::<Vec<_>>(),
                    "a tour visits every cluster once"
                );
                best = best.min(path_cost(&t.seq, &t.cands, &t.between, n));
            }
            // Exhaustive optimum over all permutations.
            let mut perm: Vec<usize> = (0..n).collect();
            let mut opt = u64::MAX;
            permute(&mut perm, 0, &mut |p| {
                opt = opt.min(path_cost(p, &t.cands, &t.between, n));
            });
            assert!(best >= opt);
            ratio_sum += best as f64 / opt.max(1) as f64;
        }
        let mean = ratio_sum / trials as f64;
        assert!(mean < 1.10, "mean tour / optimum {mean}");
    }

    fn permute(p: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
        if k == p.len() {
            f(p);
            return;
        }
        for i in k..p.len() {
            p.swap(k, i);
            permute(p, k + 1, f);
            p.swap(k, i);
        }
    }
}
