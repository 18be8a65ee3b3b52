//! Yamauchi's nearest-frontier explorer.

use super::{Choice, DecisionContext, Explorer};

/// Goes to the reachable cluster whose reach pose is cheapest in pose space (ties: the smaller
/// target `(x, y)`). Deterministic; this is the expert of the imitation data and the bar the
/// learned explorers must beat.
#[derive(Clone, Copy, Debug, Default)]
pub struct NearestFrontier;

impl Explorer for NearestFrontier {
    fn name(&self) -> &'static str {
        "nearest-frontier"
    }

    fn needs_all_targets(&self) -> bool {
        false
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        let mut best: Option<(u32, (i32, i32), usize)> = None;
        for (k, c) in ctx.frontiers.clusters().iter().enumerate() {
            let (Some(t), Some(_)) = (c.target, c.reach) else {
                continue;
            };
            let key = (c.reach_cost, (t.x, t.y), k);
            if best.is_none_or(|b| key < b) {
                best = Some(key);
            }
        }
        best.map_or(Choice::Stop, |(_, _, k)| Choice::Cluster(k))
    }
}
