//! The utility explorer: information gain against path cost.

use fnav_world::view::view_to_world;

use super::{Choice, DecisionContext, Explorer};
use crate::map_view::MapView;
use crate::pose::Pose;

/// The gain of standing at `pose`: the number of unseen canvas cells inside the `view x view`
/// footprint of the egocentric view there (the agent's own cell excluded). Occlusion is ignored,
/// on purpose: what a wall hides is unknown before going, so the footprint is an optimistic,
/// cheap upper bound of what the view can reveal (cells off the canvas do not count). Works on
/// any canvas: the observed map, a submap, the frontier task's rebuilt snapshots.
pub fn view_gain(map: &impl MapView, pose: Pose, view: usize) -> u32 {
    let mut n = 0;
    for i in 0..view {
        for j in 0..view {
            if i == view / 2 && j == view - 1 {
                continue;
            }
            let p = view_to_world(pose.pos, pose.dir, view, i, j);
            n += map.is_unseen(p) as u32;
        }
    }
    n
}

/// Scores each reachable cluster by `gain - lambda * cost`, gain = [`view_gain`] of its reach
/// pose, cost = the reach pose's pose-space cost, and goes to the best (ties: cheaper, then the
/// smaller target `(x, y)`).
#[derive(Clone, Copy, Debug)]
pub struct Utility {
    /// Weight of one action of path cost against one cell of gain.
    pub lambda: f64,
    /// View side used for the gain footprint.
    pub view: usize,
}

impl Utility {
    /// A utility explorer.
    pub fn new(lambda: f64, view: usize) -> Utility {
        Utility { lambda, view }
    }
}

impl Explorer for Utility {
    fn name(&self) -> &'static str {
        "utility"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        let mut best: Option<(f64, u32, (i32, i32), usize)> = None;
        for (k, c) in ctx.frontiers.clusters().iter().enumerate() {
            let (Some(t), Some(r)) = (c.target, c.reach) else {
                continue;
            };
            let score = view_gain(ctx.map, r, self.view) as f64 - self.lambda * c.reach_cost as f64;
            let better = match best {
                None => true,
                Some((s, cost, tt, _)) => {
                    score > s || (score == s && (c.reach_cost, (t.x, t.y)) < (cost, tt))
                }
            };
            if better {
                best = Some((score, c.reach_cost, (t.x, t.y), k));
            }
        }
        best.map_or(Choice::Stop, |(_, _, _, k)| Choice::Cluster(k))
    }
}
