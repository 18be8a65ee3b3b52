//! The room-first explorer: nearest-frontier that finishes the room it is in before it leaves.
//!
//! Greedy nearest-frontier leaves a room as soon as a frontier behind a door is cheaper than
//! the room's last corner, and walks back for the corner at the end. Room-aware exploration
//! (the "room-aware term" issue 14 names; segment-then-explore planners in the manner of
//! Bormann et al. 2016 and Luperto et al. 2020) keeps the agent in its room while the room
//! still has something to see. The rooms come from the observed map alone: the agent's room is
//! every known traversable cell that it reaches without crossing a door (open or closed; the
//! cell it stands on counts as inside, so on a doorway both rooms are). A cluster whose
//! target, the reach pose's cell, lies outside the room pays `penalty` extra actions:
//!
//! ```text
//! score_k = cost_k + penalty * [target_k outside the agent's room]
//! ```
//!
//! and the lowest score wins (ties: nearest-frontier's order, reach cost then target `(x, y)`).
//! `penalty = 0` is nearest-frontier; a large one finishes every room first. On a map without
//! doors (FourRooms' gaps, mazes) every target is inside and the rule is nearest-frontier.
//! Deterministic; one BFS over the known map per decision.

use fnav_world::{Object, Pos};

use super::frontier_tour::{cheapest_clusters, lowest_score, without_choice};
use super::{Choice, DecisionContext, Explorer};
use crate::distance_field::DistanceField;
use crate::traversable::{Passage, PlanGrid};

/// The room-first explorer (see the module docs).
#[derive(Clone, Debug)]
pub struct RoomFirst {
    /// Extra actions charged to a cluster outside the agent's room (0 = nearest-frontier).
    pub penalty: f64,
    field: DistanceField,
    /// The observed map's passages with every door cell blocked.
    walls: Vec<Passage>,
    /// `(reach cost, target, cluster index)` of the candidates.
    cands: Vec<(u32, Pos, usize)>,
}

impl RoomFirst {
    /// A room-first explorer with `penalty` actions for leaving the room.
    pub fn new(penalty: f64) -> RoomFirst {
        RoomFirst {
            penalty,
            field: DistanceField::new(),
            walls: Vec::new(),
            cands: Vec::new(),
        }
    }
}

impl Explorer for RoomFirst {
    fn name(&self) -> &'static str {
        "room-first"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        cheapest_clusters(ctx, usize::MAX, &mut self.cands);
        if let Some(choice) = without_choice(&self.cands) {
            return choice;
        }
        let map = ctx.map;
        self.walls.clear();
        self.walls
            .extend(map.passages().iter().zip(map.objects()).map(|(&p, &o)| {
                if o == Object::Door as u8 {
                    Passage::Blocked
                } else {
                    p
                }
            }));
        let side = map.side();
        let grid = PlanGrid::new(side, side, &self.walls).expect("the map's own size");
        self.field
            .compute(grid, &[map.agent().pos], |p| p == Passage::Free);
        let (field, penalty) = (&self.field, self.penalty);
        let scores = self.cands.iter().map(|&(cost, target, _)| {
            let outside = field.get(target).is_none();
            cost as f64 + if outside { penalty } else { 0.0 }
        });
        Choice::Cluster(self.cands[lowest_score(scores).expect("n >= 2")].2)
    }
}
