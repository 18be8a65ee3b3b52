//! Shortest paths in pose space `(x, y, heading)`, the action counts of MiniGrid.
//!
//! Edges: `left` and `right` turn in place (cost 1); `forward` enters a free cell (cost 1); a
//! closed door ahead costs `toggle` + `forward` (2, emitted as both actions; a shortest path never
//! re-enters a cell, so the door is opened exactly once). Costs are 1 or 2, so a three-bucket
//! Dial queue replaces the heap. One [`PosePlanner::search`] gives the cost of every pose, which
//! frontier targets need; [`PosePlanner::search_until`] stops at the first goal pose (a
//! multi-target query). All buffers are kept between calls and stamped by generation, so a
//! search costs only the poses it visits, not the canvas size.

use fnav_world::{Action, Dir, Pos};

use crate::pose::Pose;
use crate::traversable::{Passage, PlanGrid};

const VIA_LEFT: u8 = 0;
const VIA_RIGHT: u8 = 1;
const VIA_FORWARD: u8 = 2;
const VIA_DOOR: u8 = 3;

/// A reusable pose-space planner (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct PosePlanner {
    width: usize,
    height: usize,
    cost: Vec<u32>,
    via: Vec<u8>,
    stamp: Vec<u32>,
    generation: u32,
    buckets: [Vec<u32>; 3],
    start: Pose,
    visited: u32,
    /// Per cell, bit `d` set when the neighbour in heading `d` is on the grid (recomputed only
    /// when the grid size changes), so the hot loop needs no division or bounds arithmetic.
    inbound: Vec<u8>,
    step: [isize; 4],
}

impl PosePlanner {
    /// Empty buffers; they grow on first use.
    pub fn new() -> PosePlanner {
        PosePlanner::default()
    }

    fn prepare(&mut self, grid: PlanGrid<'_>, start: Pose) {
        let n = grid.width() * grid.height() * 4;
        if self.stamp.len() != n || self.height != grid.height() {
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.cost.resize(n, 0);
            self.via.resize(n, 0);
            self.generation = 0;
            let (w, h) = (grid.width(), grid.height());
            self.inbound.clear();
            for x in 0..w {
                for y in 0..h {
                    let mut b = 0u8;
                    b |= ((x + 1 < w) as u8) << Dir::Right as u8;
                    b |= ((y + 1 < h) as u8) << Dir::Down as u8;
                    b |= ((x > 0) as u8) << Dir::Left as u8;
                    b |= ((y > 0) as u8) << Dir::Up as u8;
                    self.inbound.push(b);
                }
            }
            let hh = h as isize;
            self.step = [hh, 1, -hh, -1];
        }
        self.width = grid.width();
        self.height = grid.height();
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        self.start = start;
        self.visited = 0;
        for b in &mut self.buckets {
            b.clear();
        }
    }

    #[inline]
    fn state(&self, p: Pos, d: Dir) -> Option<usize> {
        if p.in_bounds(self.width, self.height) {
            Some(((p.x as usize * self.height + p.y as usize) << 2) | d as usize)
        } else {
            None
        }
    }

    #[inline(always)]
    fn relax(&mut self, s: usize, c: u32, via: u8) {
        if self.stamp[s] != self.generation || c < self.cost[s] {
            self.stamp[s] = self.generation;
            self.cost[s] = c;
            self.via[s] = via;
            self.buckets[(c % 3) as usize].push(s as u32);
        }
    }

    /// The search loop: `visit(cell, heading, cost)` sees every pose as it is popped (final
    /// cost, non-decreasing order) and returns true to stop there.
    fn run(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pose,
        mut visit: impl FnMut(usize, Dir, u32) -> bool,
    ) -> Option<(usize, Dir, u32)> {
        self.prepare(grid, start);
        let s0 = self.state(start.pos, start.dir)?;
        self.relax(s0, 0, VIA_FORWARD);
        let class = grid.classes();
        let mut c = 0u32;
        let mut empty_rounds = 0;
        while empty_rounds < 3 {
            let b = (c % 3) as usize;
            if self.buckets[b].is_empty() {
                empty_rounds += 1;
                c += 1;
                continue;
            }
            empty_rounds = 0;
            // Take the bucket out so relaxations into the other two can push freely.
            let mut bucket = std::mem::take(&mut self.buckets[b]);
            for &s in &bucket {
                let s = s as usize;
                if self.cost[s] != c {
                    continue; // stale entry
                }
                self.visited += 1;
                let cell = s >> 2;
                let d = s & 3;
                if visit(cell, Dir::ALL[d], c) {
                    self.buckets[b] = bucket;
                    return Some((cell, Dir::ALL[d], c));
                }
                self.relax((cell << 2) | ((d + 3) & 3), c + 1, VIA_LEFT);
                self.relax((cell << 2) | ((d + 1) & 3), c + 1, VIA_RIGHT);
                if self.inbound[cell] & (1 << d) != 0 {
                    let qc = (cell as isize + self.step[d]) as usize;
                    match class[qc] {
                        Passage::Free => self.relax((qc << 2) | d, c + 1, VIA_FORWARD),
                        Passage::Door => self.relax((qc << 2) | d, c + 2, VIA_DOOR),
                        _ => {}
                    }
                }
            }
            bucket.clear();
            self.buckets[b] = bucket;
            c += 1;
        }
        None
    }

    /// Searches from `start`, calling `visit(cell, heading, cost)` on every pose as its cost
    /// becomes final (non-decreasing cost; `cell` is the grid's flat index) until it returns
    /// true. Costs are exact for the poses visited; others may be unset or provisional. This is
    /// the hook for early-exit queries such as [`crate::Frontiers::update_nearest`].
    pub fn search_with(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pose,
        visit: impl FnMut(usize, Dir, u32) -> bool,
    ) {
        self.run(grid, start, visit);
    }

    /// Costs from `start` to every reachable pose (one full pass).
    pub fn search(&mut self, grid: PlanGrid<'_>, start: Pose) {
        self.run(grid, start, |_, _, _| false);
    }

    /// Searches from `start` until the cheapest pose for which `goal` holds is popped, returning
    /// it and its cost (ties: the first popped, deterministic). Costs of poses popped before it
    /// stay valid.
    pub fn search_until(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pose,
        mut goal: impl FnMut(Pose) -> bool,
    ) -> Option<(Pose, u32)> {
        let (cell, d, c) =
            self.run(grid, start, |cell, d, _| goal(Pose::new(grid.pos(cell), d)))?;
        Some((Pose::new(grid.pos(cell), d), c))
    }

    /// Cheapest plan to any of `goals` cells with any final heading: writes its actions into
    /// `plan` and returns its cost.
    pub fn plan_to_cells(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pose,
        goals: &[Pos],
        plan: &mut Vec<Action>,
    ) -> Option<u32> {
        let (g, c) = self.search_until(grid, start, |p| goals.contains(&p.pos))?;
        self.path(g, plan);
        Some(c)
    }

    /// Cheapest plan to any of the `goals` poses: writes its actions into `plan` and returns its
    /// cost.
    pub fn plan_to_poses(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pose,
        goals: &[Pose],
        plan: &mut Vec<Action>,
    ) -> Option<u32> {
        let (g, c) = self.search_until(grid, start, |p| goals.contains(&p))?;
        self.path(g, plan);
        Some(c)
    }

    /// The start of the last search.
    #[inline]
    pub fn start(&self) -> Pose {
        self.start
    }

    /// Number of poses the last search expanded (for benches and tuning).
    #[inline]
    pub fn visited(&self) -> u32 {
        self.visited
    }

    /// Cost of `pose` from the last search's start, `None` if it was not reached.
    #[inline]
    pub fn cost(&self, pose: Pose) -> Option<u32> {
        let s = self.state(pose.pos, pose.dir)?;
        (self.stamp[s] == self.generation).then(|| self.cost[s])
    }

    /// Cheapest cost over the four headings on cell `p`, with that heading (ties: lower heading
    /// index).
    #[inline]
    pub fn cell_cost(&self, p: Pos) -> Option<(u32, Dir)> {
        let mut best: Option<(u32, Dir)> = None;
        for d in Dir::ALL {
            if let Some(c) = self.cost(Pose::new(p, d))
                && best.is_none_or(|(b, _)| c < b)
            {
                best = Some((c, d));
            }
        }
        best
    }

    /// Writes the actions from the last search's start to `goal` into `plan` (cleared first).
    /// Returns false, leaving `plan` empty, if `goal` was not reached.
    pub fn path(&self, goal: Pose, plan: &mut Vec<Action>) -> bool {
        plan.clear();
        if self.cost(goal).is_none() {
            return false;
        }
        let mut p = goal.pos;
        let mut d = goal.dir;
        while Pose::new(p, d) != self.start {
            let s = self.state(p, d).expect("reached poses are on the grid");
            match self.via[s] {
                VIA_LEFT => {
                    plan.push(Action::Left);
                    d = d.right();
                }
                VIA_RIGHT => {
                    plan.push(Action::Right);
                    d = d.left();
                }
                VIA_FORWARD => {
                    plan.push(Action::Forward);
                    p = p - d.vec();
                }
                _ => {
                    plan.push(Action::Forward);
                    plan.push(Action::Toggle);
                    p = p - d.vec();
                }
            }
        }
        plan.reverse();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::{Color, DoorState};

    fn corridor(n: usize) -> Vec<Passage> {
        // n x 1 free corridor.
        vec![Passage::Free; n]
    }

    #[test]
    fn straight_and_turning_costs() {
        let class = corridor(5);
        let g = PlanGrid::new(5, 1, &class).unwrap();
        let mut p = PosePlanner::new();
        let start = Pose::new(Pos::new(0, 0), Dir::Right);
        p.search(g, start);
        assert_eq!(p.cost(Pose::new(Pos::new(4, 0), Dir::Right)), Some(4));
        assert_eq!(p.cost(Pose::new(Pos::new(4, 0), Dir::Left)), Some(6));
        assert_eq!(p.cost(Pose::new(Pos::new(0, 0), Dir::Left)), Some(2));
        assert_eq!(
            p.cell_cost(Pos::new(2, 0)),
            Some((2, Dir::Right)),
            "any heading"
        );
        let mut plan = Vec::new();
        assert!(p.path(Pose::new(Pos::new(1, 0), Dir::Up), &mut plan));
        assert_eq!(plan, vec![Action::Forward, Action::Left]);
    }

    #[test]
    fn closed_door_costs_a_toggle() {
        let mut class = corridor(4);
        class[2] = Passage::of_cell(fnav_world::Cell::door(Color::Red, DoorState::Closed));
        let g = PlanGrid::new(4, 1, &class).unwrap();
        let mut p = PosePlanner::new();
        let mut plan = Vec::new();
        let c = p
            .plan_to_cells(
                g,
                Pose::new(Pos::new(0, 0), Dir::Right),
                &[Pos::new(3, 0)],
                &mut plan,
            )
            .unwrap();
        assert_eq!(c, 4);
        assert_eq!(
            plan,
            vec![
                Action::Forward,
                Action::Toggle,
                Action::Forward,
                Action::Forward
            ]
        );
        class[2] = Passage::Blocked;
        let g = PlanGrid::new(4, 1, &class).unwrap();
        assert!(
            p.plan_to_cells(
                g,
                Pose::new(Pos::new(0, 0), Dir::Right),
                &[Pos::new(3, 0)],
                &mut plan
            )
            .is_none()
        );
        assert!(plan.is_empty() || p.cost(Pose::new(Pos::new(3, 0), Dir::Right)).is_none());
    }
}
