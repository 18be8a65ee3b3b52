//! What the local task reads of a map ([`LocalMap`]), and a submap kept in step with a live
//! observed map ([`LiveSubmap`]).
//!
//! The local task was trained on frozen [`Submap`]s. The hierarchical explorer's local driver
//! runs it on the live map, which changes at most steps; rebuilding a `Submap` there (a copy of
//! the whole canvas and a labelling of its components at every change) made a step cost the
//! canvas, not what changed. A [`LiveSubmap`] holds only what the local task reads (the cells,
//! the known mask and the local passage classes, closed doors blocked) and rewrites the cells
//! the map's journal ([`ObservedMap::journal`]) lists since its last update.

use fnav_mapping::{ObservedMap, Passage, PlanGrid};
use fnav_world::Pos;

use crate::submap::{Submap, local_passage};

/// A square canvas as the local task reads it (a [`Submap`] or a [`LiveSubmap`]): the same
/// answers give the same observations, rewards and oracle costs.
pub trait LocalMap {
    /// Canvas side.
    fn side(&self) -> usize;

    /// Known (seen) cells: the curriculum's known-area size.
    fn known_cells(&self) -> u32;

    /// MiniGrid encodings, `[x][y]` (`[0, 0, 0]` unseen).
    fn cells(&self) -> &[[u8; 3]];

    /// The local task's passage classes (closed doors are blocked), `[x][y]`.
    fn passages(&self) -> &[Passage];

    /// The cell of a flat index.
    #[inline]
    fn pos(&self, i: usize) -> Pos {
        fnav_mapping::observed_map::canvas_pos(self.side(), i)
    }

    /// Flat index of a cell, `None` off the canvas.
    #[inline]
    fn index(&self, p: Pos) -> Option<usize> {
        fnav_mapping::observed_map::canvas_index(self.side(), p)
    }

    /// Whether `p` is known (false off the canvas).
    #[inline]
    fn is_known(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.cells()[i][0] != 0)
    }

    /// Whether the local policy may stand on `p`: known and free (false off the canvas).
    #[inline]
    fn is_traversable(&self, p: Pos) -> bool {
        self.index(p)
            .is_some_and(|i| self.passages()[i] == Passage::Free)
    }

    /// The map as the planners see it (closed doors blocked).
    #[inline]
    fn plan_grid(&self) -> PlanGrid<'_> {
        PlanGrid::new(self.side(), self.side(), self.passages()).expect("square and sized")
    }
}

impl LocalMap for Submap {
    #[inline]
    fn side(&self) -> usize {
        Submap::side(self)
    }

    #[inline]
    fn known_cells(&self) -> u32 {
        Submap::known_cells(self)
    }

    #[inline]
    fn cells(&self) -> &[[u8; 3]] {
        Submap::cells(self)
    }

    #[inline]
    fn passages(&self) -> &[Passage] {
        Submap::passages(self)
    }
}

/// A submap of a live observed map, updated from its journal (see the module docs): after
/// [`LiveSubmap::update`] it answers every [`LocalMap`] question as `Submap::from_map` of the
/// same map would.
#[derive(Clone, Debug, Default)]
pub struct LiveSubmap {
    side: usize,
    cells: Vec<[u8; 3]>,
    passage: Vec<Passage>,
    known_cells: u32,
    /// The map history and journal length reflected (history 0: none yet).
    history: u64,
    read: usize,
}

impl LiveSubmap {
    /// An empty submap; the first update copies the map.
    pub fn new() -> LiveSubmap {
        LiveSubmap::default()
    }

    /// Brings the submap up to date with `map`: rewrites the cells written since the last
    /// update (all of them for another map, after a reset or on a new side). Returns whether
    /// anything changed.
    pub fn update(&mut self, map: &ObservedMap) -> bool {
        let side = map.side();
        if map.history() != self.history || side != self.side {
            let n = side * side;
            self.side = side;
            self.cells.clear();
            self.cells.resize(n, [0; 3]);
            self.passage.clear();
            self.passage.resize(n, Passage::Unseen);
            self.known_cells = 0;
            self.history = map.history();
            self.read = 0;
        }
        let new = &map.journal()[self.read..];
        for &i in new {
            let i = i as usize;
            let enc = map.cells()[i];
            self.known_cells += (self.cells[i][0] == 0 && enc[0] != 0) as u32;
            self.cells[i] = enc;
            self.passage[i] = local_passage(enc);
        }
        self.read = map.journal().len();
        !new.is_empty()
    }
}

impl LocalMap for LiveSubmap {
    #[inline]
    fn side(&self) -> usize {
        self.side
    }

    #[inline]
    fn known_cells(&self) -> u32 {
        self.known_cells
    }

    #[inline]
    fn cells(&self) -> &[[u8; 3]] {
        &self.cells
    }

    #[inline]
    fn passages(&self) -> &[Passage] {
        &self.passage
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::submap::SubmapOrigin;
    use fnav_mapping::{DistanceField, Executor};
    use fnav_world::{Action, make};

    /// Updated along random walks (doors toggled, resets, two map sizes), a live submap
    /// answers every question as a submap rebuilt from the map: cells, passage classes (closed
    /// doors blocked), known cells, and the BFS field of the local task's reward.
    #[test]
    fn a_live_submap_equals_a_rebuilt_one() {
        let mut live = LiveSubmap::new();
        let (mut f_live, mut f_sub) = (DistanceField::new(), DistanceField::new());
        let mut rng = fnav_base::fuzz::Mix(0x5DEE_CE66_D1CE_4E5B);
        let (mut checks, mut doors) = (0u32, 0u32);
        for (id, seeds) in [
            ("MiniGrid-MultiRoom-N6-v0", 0..3u64),
            ("FrontierNav-Floorplan-32x32-v0", 0..2),
        ] {
            let mut exec = Executor::new(make(id).unwrap(), 7).unwrap();
            for seed in seeds {
                exec.reset(seed);
                for step in 0..300 {
                    let changed = live.update(exec.map());
                    assert!(changed || step > 0, "a new history is a change");
                    let sub = Submap::from_map(exec.map(), SubmapOrigin::default());
                    assert_eq!(LocalMap::cells(&live), LocalMap::cells(&sub));
                    assert_eq!(LocalMap::passages(&live), LocalMap::passages(&sub));
                    assert_eq!(LocalMap::known_cells(&live), sub.known_cells());
                    let goal = exec.map().agent().pos;
                    crate::submap::distance_to(&live, goal, &mut f_live);
                    sub.distance_to(goal, &mut f_sub);
                    let n = sub.side() * sub.side();
                    assert!(
                        (0..n).all(|i| f_live.at(i) == f_sub.at(i)),
                        "{id} {seed} {step}"
                    );
                    checks += 1;
                    doors += sub
                        .cells()
                        .iter()
                        .filter(|c| c[0] == 4 && c[2] != 0)
                        .count() as u32;
                    let a = Action::wander(rng.next_u64());
                    exec.step(a);
                }
            }
        }
        assert!(checks == 1500 && doors > 0, "{checks} {doors}");
    }
}
