//! A* in cell space (4-connected, unit steps, Manhattan heuristic).
//!
//! The classic point-to-point planner of the frontier literature; cheaper than a full
//! [`crate::distance_field`] pass when one goal is known. The heuristic is admissible and
//! consistent on unit 4-connected grids, so the returned length equals the BFS distance (an
//! oracle test checks this).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use fnav_world::{Dir, Pos};

use crate::traversable::{Passage, PlanGrid};

/// Reusable A* buffers (g-costs with generation stamps, parents, the open heap).
#[derive(Clone, Debug, Default)]
pub struct AStar {
    g: Vec<u32>,
    stamp: Vec<u32>,
    parent: Vec<u32>,
    generation: u32,
    open: BinaryHeap<Reverse<(u32, u32, u32)>>,
}

impl AStar {
    /// Empty buffers; they grow on first use.
    pub fn new() -> AStar {
        AStar::default()
    }

    /// Shortest path from `start` to `goal` over cells where `passable` holds (the start is
    /// always allowed). Writes the cells from start to goal inclusive into `path` and returns the
    /// number of moves, or `None` if the goal cannot be reached.
    pub fn path(
        &mut self,
        grid: PlanGrid<'_>,
        start: Pos,
        goal: Pos,
        passable: impl Fn(Passage) -> bool,
        path: &mut Vec<Pos>,
    ) -> Option<u32> {
        path.clear();
        let n = grid.width() * grid.height();
        if self.stamp.len() != n {
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.g.resize(n, 0);
            self.parent.resize(n, 0);
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let s = grid.index(start)?;
        let t = grid.index(goal)?;
        if s != t && !passable(grid.classes()[t]) {
            return None;
        }
        let h = |p: Pos| ((p.x - goal.x).abs() + (p.y - goal.y).abs()) as u32;
        let gen_ = self.generation;
        self.open.clear();
        self.stamp[s] = gen_;
        self.g[s] = 0;
        self.parent[s] = s as u32;
        self.open.push(Reverse((h(start), 0, s as u32)));
        let class = grid.classes();
        while let Some(Reverse((_, gc, i))) = self.open.pop() {
            let i = i as usize;
            if gc != self.g[i] {
                continue;
            }
            if i == t {
                let mut k = t;
                loop {
                    path.push(grid.pos(k));
                    if k == s {
                        break;
                    }
                    k = self.parent[k] as usize;
                }
                path.reverse();
                return Some(gc);
            }
            let p = grid.pos(i);
            for d in Dir::ALL {
                let q = p + d.vec();
                let Some(j) = grid.index(q) else { continue };
                if !passable(class[j]) {
                    continue;
                }
                let ng = gc + 1;
                if self.stamp[j] != gen_ || ng < self.g[j] {
                    self.stamp[j] = gen_;
                    self.g[j] = ng;
                    self.parent[j] = i as u32;
                    self.open.push(Reverse((ng + h(q), ng, j as u32)));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_is_connected_and_of_the_returned_length() {
        let mut class = vec![Passage::Free; 25];
        for y in 0..4 {
            class[2 * 5 + y] = Passage::Blocked;
        }
        let g = PlanGrid::new(5, 5, &class).unwrap();
        let mut a = AStar::new();
        let mut path = Vec::new();
        let len = a
            .path(
                g,
                Pos::new(0, 0),
                Pos::new(4, 0),
                Passage::traversable,
                &mut path,
            )
            .unwrap();
        assert_eq!(len, 12);
        assert_eq!(path.len(), 13);
        for w in path.windows(2) {
            assert_eq!((w[0].x - w[1].x).abs() + (w[0].y - w[1].y).abs(), 1);
            assert!(g.get(w[1]).traversable());
        }
        assert!(
            a.path(
                g,
                Pos::new(0, 0),
                Pos::new(2, 0),
                Passage::traversable,
                &mut path
            )
            .is_none()
        );
    }
}
