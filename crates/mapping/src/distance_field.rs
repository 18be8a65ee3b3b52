//! BFS distance fields in cell space (4-connected, unit steps).
//!
//! One pass gives the distance from a set of sources to every cell, which is what both
//! reachability (coverage, "cut off" proposals) and the local policy's shortest-path reward
//! (`-gamma * d` with `d` the distance *to the goal*: run it from the goal) need. Turns are not
//! counted here; see [`crate::pose_planner`] for action counts.

use std::collections::VecDeque;

use fnav_world::{Dir, Pos};

use crate::traversable::{Passage, PlanGrid};

/// Distance of a cell no source reaches.
pub const UNREACHED: u32 = u32::MAX;

/// A reusable BFS: holds the distance array and the queue so repeated calls do not allocate.
/// Entries are stamped with the pass that wrote them, so a pass costs the cells it reaches,
/// not the grid size (a local goal's field on a large canvas touches a small part of it).
#[derive(Clone, Debug, Default)]
pub struct DistanceField {
    height: usize,
    len: usize,
    dist: Vec<u32>,
    stamp: Vec<u32>,
    generation: u32,
    queue: VecDeque<u32>,
}

impl DistanceField {
    /// An empty field; buffers grow on first use.
    pub fn new() -> DistanceField {
        DistanceField::default()
    }

    /// Computes distances from `sources` over cells for which `passable` holds (sources are
    /// expanded whatever their class). Unreached cells read `None` ([`DistanceField::get`]).
    pub fn compute(
        &mut self,
        grid: PlanGrid<'_>,
        sources: &[Pos],
        passable: impl Fn(Passage) -> bool,
    ) {
        let n = grid.width() * grid.height();
        self.height = grid.height();
        self.len = n;
        if self.stamp.len() < n {
            self.stamp.resize(n, 0);
            self.dist.resize(n, UNREACHED);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let g = self.generation;
        self.queue.clear();
        for &s in sources {
            if let Some(i) = grid.index(s)
                && !(self.stamp[i] == g && self.dist[i] == 0)
            {
                self.stamp[i] = g;
                self.dist[i] = 0;
                self.queue.push_back(i as u32);
            }
        }
        let class = grid.classes();
        while let Some(i) = self.queue.pop_front() {
            let p = grid.pos(i as usize);
            let d = self.dist[i as usize] + 1;
            for dir in Dir::ALL {
                let Some(j) = grid.index(p + dir.vec()) else {
                    continue;
                };
                if self.stamp[j] != g && passable(class[j]) {
                    self.stamp[j] = g;
                    self.dist[j] = d;
                    self.queue.push_back(j as u32);
                }
            }
        }
    }

    /// Distance of flat index `i` (`x * height + y`) from the nearest source, `None` if
    /// unreached or outside.
    #[inline]
    pub fn at(&self, i: usize) -> Option<u32> {
        (i < self.len && self.stamp[i] == self.generation && self.generation != 0)
            .then(|| self.dist[i])
    }

    /// Distance to `p` from the nearest source, `None` if unreached or outside.
    #[inline]
    pub fn get(&self, p: Pos) -> Option<u32> {
        if self.height == 0 || p.x < 0 || p.y < 0 || p.y as usize >= self.height {
            return None;
        }
        self.at(p.x as usize * self.height + p.y as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_go_around_walls() {
        // 5x3, a wall column at x = 2 except y = 2.
        let mut class = vec![Passage::Free; 15];
        class[2 * 3] = Passage::Blocked;
        class[2 * 3 + 1] = Passage::Blocked;
        let g = PlanGrid::new(5, 3, &class).unwrap();
        let mut f = DistanceField::new();
        f.compute(g, &[Pos::new(0, 0)], Passage::traversable);
        assert_eq!(f.get(Pos::new(0, 0)), Some(0));
        assert_eq!(f.get(Pos::new(4, 0)), Some(8));
        assert_eq!(f.get(Pos::new(2, 0)), None);
        assert_eq!(f.get(Pos::new(-1, 0)), None);
    }
}
