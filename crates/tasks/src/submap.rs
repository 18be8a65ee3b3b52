//! A submap: a snapshot of an observed map on which the local policy navigates (DESIGN.md,
//! "Local policy task").
//!
//! The whole submap is visible; unseen cells are not traversable. The local task's actions are
//! left, right and forward only, so *traversable* here means free (empty, floor, goal, open
//! door): a closed door cannot be opened and is a wall to the local policy. Start and goal are
//! drawn uniformly among ordered pairs of distinct, mutually reachable (4-connected) known
//! traversable cells, the start heading uniformly; the optimal action count is the pose-space
//! shortest path (left/right/forward, each 1, any final heading) and the budget
//! `2 * optimal + 10`.

use crate::local_map::LocalMap;
use fnav_mapping::{DistanceField, MapView, ObservedMap, Passage, PlanGrid, Pose, PosePlanner};
use fnav_world::{Dir, Pos};
use rand::Rng;

use crate::error::{Error, Result};

/// Where a submap comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SubmapOrigin {
    /// Env seed of the expert episode.
    pub seed: u64,
    /// Decision index in the episode; `None` for the episode's final map.
    pub decision: Option<u32>,
    /// The expert's canvas pose at that moment (`None` for a final map).
    pub agent: Option<Pose>,
}

/// A start, a goal and the optimal action count between them on a submap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NavTask {
    /// Start pose (canvas).
    pub start: Pose,
    /// Goal cell (canvas); reached in any heading.
    pub goal: Pos,
    /// Shortest pose-space action count from start to goal.
    pub optimal: u32,
}

impl NavTask {
    /// DESIGN.md's action budget, `2 * optimal + 10`.
    pub fn budget(&self) -> u32 {
        2 * self.optimal + 10
    }
}

/// A submap (see the module docs). Arrays are flat `[x][y]` (index `x * side + y`), like the
/// observed map's.
#[derive(Clone, Debug, PartialEq)]
pub struct Submap {
    side: usize,
    cells: Vec<[u8; 3]>,
    objects: Vec<u8>,
    mask: Vec<bool>,
    passage: Vec<Passage>,
    known_cells: u32,
    /// Traversable cells grouped by connected component.
    free: Vec<u32>,
    /// Component `k` is `free[comp_start[k]..comp_start[k + 1]]`.
    comp_start: Vec<u32>,
    /// Component label per cell (`u32::MAX` when not traversable).
    comp: Vec<u32>,
    /// Cumulative ordered-pair counts `n_k * (n_k - 1)` over components.
    pair_cum: Vec<u64>,
    origin: SubmapOrigin,
}

/// BFS distances (4-connected, unit steps, free cells only) from `goal` over any
/// [`LocalMap`] into `field` ([`Submap::distance_to`]).
pub fn distance_to(map: &impl LocalMap, goal: Pos, field: &mut DistanceField) {
    field.compute(map.plan_grid(), &[goal], |p| p == Passage::Free);
}

/// The local task's passage class of an encoding: the planners' class with closed doors
/// blocked (the local task cannot open them).
#[inline]
pub(crate) fn local_passage(enc: [u8; 3]) -> Passage {
    match Passage::of_encoding(enc) {
        Passage::Door => Passage::Blocked,
        p => p,
    }
}

impl Submap {
    /// A submap from `side * side` MiniGrid encodings (`[x][y]`, `[0, 0, 0]` = unseen).
    pub fn from_cells(side: usize, cells: &[[u8; 3]], origin: SubmapOrigin) -> Result<Submap> {
        if side == 0 || cells.len() != side * side {
            return Err(Error::Format(format!(
                "submap of side {side} needs {} cells, got {}",
                side * side,
                cells.len()
            )));
        }
        let objects: Vec<u8> = cells.iter().map(|c| c[0]).collect();
        let mask: Vec<bool> = objects.iter().map(|&o| o != 0).collect();
        let passage: Vec<Passage> = cells.iter().map(|&c| local_passage(c)).collect();
        let known_cells = mask.iter().filter(|&&m| m).count() as u32;
        let mut s = Submap {
            side,
            cells: cells.to_vec(),
            objects,
            mask,
            passage,
            known_cells,
            free: Vec::new(),
            comp_start: Vec::new(),
            comp: Vec::new(),
            pair_cum: Vec::new(),
            origin,
        };
        s.label_components();
        Ok(s)
    }

    /// A submap from flat bytes, `side * side * 3` (a row of a shard's `cells` array).
    pub fn from_bytes(side: usize, bytes: &[u8], origin: SubmapOrigin) -> Result<Submap> {
        if bytes.len() != side * side * 3 {
            return Err(Error::Format(format!(
                "submap of side {side} needs {} bytes, got {}",
                side * side * 3,
                bytes.len()
            )));
        }
        let cells: Vec<[u8; 3]> = bytes.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Submap::from_cells(side, &cells, origin)
    }

    /// The current state of an observed map.
    pub fn from_map(map: &ObservedMap, origin: SubmapOrigin) -> Submap {
        Submap::from_cells(map.side(), map.cells(), origin).expect("a map's cells fit its side")
    }

    fn label_components(&mut self) {
        let n = self.side * self.side;
        self.comp = vec![u32::MAX; n];
        self.free.clear();
        self.comp_start.clear();
        self.pair_cum.clear();
        let mut total = 0u64;
        for i0 in 0..n {
            if !self.passage[i0].traversable() || self.comp[i0] != u32::MAX {
                continue;
            }
            let k = self.comp_start.len() as u32;
            let start = self.free.len();
            self.comp_start.push(start as u32);
            self.comp[i0] = k;
            self.free.push(i0 as u32);
            let mut head = start;
            while head < self.free.len() {
                let p = self.pos(self.free[head] as usize);
                head += 1;
                for d in Dir::ALL {
                    if let Some(j) = self.index(p + d.vec())
                        && self.passage[j].traversable()
                        && self.comp[j] == u32::MAX
                    {
                        self.comp[j] = k;
                        self.free.push(j as u32);
                    }
                }
            }
            let size = (self.free.len() - start) as u64;
            total += size * (size - 1);
            self.pair_cum.push(total);
        }
        self.comp_start.push(self.free.len() as u32);
    }

    /// Canvas side.
    #[inline]
    pub fn side(&self) -> usize {
        self.side
    }

    /// Flat index of a cell, `None` off the canvas.
    #[inline]
    pub fn index(&self, p: Pos) -> Option<usize> {
        fnav_mapping::observed_map::canvas_index(self.side, p)
    }

    /// The cell of a flat index.
    #[inline]
    pub fn pos(&self, i: usize) -> Pos {
        fnav_mapping::observed_map::canvas_pos(self.side, i)
    }

    /// MiniGrid encodings, `[x][y]`.
    #[inline]
    pub fn cells(&self) -> &[[u8; 3]] {
        &self.cells
    }

    /// Object index per cell (the canvas encoding; 0 = unseen), `[x][y]`.
    #[inline]
    pub fn objects(&self) -> &[u8] {
        &self.objects
    }

    /// Known (seen) mask, `[x][y]`.
    #[inline]
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }

    /// The local task's passage classes (closed doors are blocked), `[x][y]`.
    #[inline]
    pub fn passages(&self) -> &[Passage] {
        &self.passage
    }

    /// The submap as the planners see it.
    #[inline]
    pub fn plan_grid(&self) -> PlanGrid<'_> {
        PlanGrid::new(self.side, self.side, &self.passage).expect("square and sized")
    }

    /// Whether `p` is known (false off the canvas).
    #[inline]
    pub fn is_known(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.mask[i])
    }

    /// Whether the local policy may stand on `p`: known and free (false off the canvas).
    #[inline]
    pub fn is_traversable(&self, p: Pos) -> bool {
        self.index(p)
            .is_some_and(|i| self.passage[i] == Passage::Free)
    }

    /// Known cells: the curriculum's known-area size.
    #[inline]
    pub fn known_cells(&self) -> u32 {
        self.known_cells
    }

    /// Known traversable cells.
    #[inline]
    pub fn free_cells(&self) -> u32 {
        self.free.len() as u32
    }

    /// Provenance.
    #[inline]
    pub fn origin(&self) -> SubmapOrigin {
        self.origin
    }

    /// Connected component of a traversable cell.
    #[inline]
    pub fn component(&self, p: Pos) -> Option<u32> {
        self.index(p)
            .map(|i| self.comp[i])
            .filter(|&k| k != u32::MAX)
    }

    /// Whether `a` and `b` are traversable and 4-connected through traversable cells.
    pub fn connected(&self, a: Pos, b: Pos) -> bool {
        matches!((self.component(a), self.component(b)), (Some(x), Some(y)) if x == y)
    }

    /// Number of ordered pairs of distinct, mutually reachable traversable cells (0: no task
    /// can be drawn).
    pub fn pair_count(&self) -> u64 {
        self.pair_cum.last().copied().unwrap_or(0)
    }

    /// BFS distances (4-connected, unit steps, traversable cells only) from `goal` into
    /// `field`: the `shortest-path` reward's `d` is `field.get(agent)`.
    pub fn distance_to(&self, goal: Pos, field: &mut DistanceField) {
        distance_to(self, goal, field);
    }

    /// Shortest pose-space action count (left/right/forward) from `start` to `goal` in any
    /// final heading; `None` if unreachable.
    pub fn optimal_actions(
        &self,
        planner: &mut PosePlanner,
        start: Pose,
        goal: Pos,
    ) -> Option<u32> {
        planner
            .search_until(self.plan_grid(), start, |p| p.pos == goal)
            .map(|(_, c)| c)
    }

    /// Draws a start pose and goal uniformly (see the module docs), with the optimal action
    /// count. `None` when no two distinct cells are mutually reachable.
    pub fn sample_task(&self, rng: &mut impl Rng, planner: &mut PosePlanner) -> Option<NavTask> {
        let total = self.pair_count();
        if total == 0 {
            return None;
        }
        let r = rng.random_range(0..total);
        let k = self.pair_cum.partition_point(|&c| c <= r);
        let cells = &self.free[self.comp_start[k] as usize..self.comp_start[k + 1] as usize];
        let n = cells.len();
        let s = rng.random_range(0..n);
        let mut g = rng.random_range(0..n - 1);
        if g >= s {
            g += 1;
        }
        let dir = Dir::ALL[rng.random_range(0..4usize)];
        let start = Pose::new(self.pos(cells[s] as usize), dir);
        let goal = self.pos(cells[g] as usize);
        let optimal = self
            .optimal_actions(planner, start, goal)
            .expect("cells of one component are mutually reachable");
        Some(NavTask {
            start,
            goal,
            optimal,
        })
    }
}

impl MapView for Submap {
    #[inline]
    fn side(&self) -> usize {
        self.side
    }

    /// Known cells are the seen ones.
    #[inline]
    fn is_seen_at(&self, i: usize) -> bool {
        self.mask[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const W: [u8; 3] = [2, 5, 0];
    const E: [u8; 3] = [1, 0, 0];
    const U: [u8; 3] = [0, 0, 0];

    /// A 5x5 canvas: a free 3x1 strip and a lone free cell, walls, a closed door, unseen.
    fn tiny() -> Submap {
        let mut cells = vec![U; 25];
        let idx = |x: usize, y: usize| x * 5 + y;
        for x in 0..5 {
            cells[idx(x, 0)] = W;
        }
        for x in 0..3 {
            cells[idx(x, 1)] = E;
        }
        cells[idx(3, 1)] = [4, 0, 1]; // closed door: blocked for the local task
        cells[idx(4, 1)] = E;
        Submap::from_cells(5, &cells, SubmapOrigin::default()).unwrap()
    }

    #[test]
    fn classes_components_and_pairs() {
        let s = tiny();
        assert_eq!(s.known_cells(), 10);
        assert_eq!(s.free_cells(), 4);
        assert!(s.is_traversable(Pos::new(0, 1)) && !s.is_traversable(Pos::new(3, 1)));
        assert!(!s.is_traversable(Pos::new(0, 0)) && !s.is_traversable(Pos::new(0, 4)));
        assert!(s.is_known(Pos::new(0, 0)) && !s.is_known(Pos::new(0, 4)));
        assert!(s.connected(Pos::new(0, 1), Pos::new(2, 1)));
        assert!(!s.connected(Pos::new(0, 1), Pos::new(4, 1)));
        assert_eq!(s.pair_count(), 6, "3 * 2 + 1 * 0");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pl = PosePlanner::new();
        for _ in 0..50 {
            let t = s.sample_task(&mut rng, &mut pl).unwrap();
            assert!(t.start.pos.x < 3 && t.goal.x < 3 && t.start.pos != t.goal);
            assert!(t.optimal >= 1 && t.budget() == 2 * t.optimal + 10);
        }
        let mut f = DistanceField::new();
        s.distance_to(Pos::new(0, 1), &mut f);
        assert_eq!(f.get(Pos::new(2, 1)), Some(2));
        assert_eq!(f.get(Pos::new(4, 1)), None);
        let lone = Submap::from_cells(1, &[E], SubmapOrigin::default()).unwrap();
        assert!(lone.sample_task(&mut rng, &mut pl).is_none());
        assert!(Submap::from_cells(2, &[E], SubmapOrigin::default()).is_err());
    }
}
