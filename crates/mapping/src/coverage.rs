//! Coverage against the true map: DESIGN.md's reachable area and the covered fraction.
//!
//! The reachable area is the set of traversable cells of the *true* grid reachable from the start
//! by 4-connected moves, closed doors counted as traversable (the agent can open them) and locked
//! ones not (explorers do not fetch keys). Coverage is the fraction of those cells that the
//! observed map has seen. [`Coverage::observe`] updates it from the map's newly seen cells, so
//! tracking costs O(newly seen) per step.

use fnav_world::{Grid, Pos};

use crate::distance_field::DistanceField;
use crate::observed_map::ObservedMap;
use crate::traversable::{Passage, PlanGrid, grid_classes};

/// Reachable area of one episode and how much of it has been seen.
#[derive(Clone, Debug, Default)]
pub struct Coverage {
    width: usize,
    height: usize,
    reachable: Vec<bool>,
    total: u32,
    seen: u32,
    class: Vec<Passage>,
    field: DistanceField,
}

impl Coverage {
    /// Empty; call [`Coverage::reset`].
    pub fn new() -> Coverage {
        Coverage::default()
    }

    /// Computes the reachable area of `grid` from `start` (world coordinates) and zeroes the
    /// seen count. Reuses buffers.
    pub fn reset(&mut self, grid: &Grid, start: Pos) {
        self.width = grid.width();
        self.height = grid.height();
        grid_classes(grid, &mut self.class);
        let g = PlanGrid::new(self.width, self.height, &self.class).expect("grid sized");
        self.field.compute(g, &[start], Passage::traversable);
        self.reachable.clear();
        self.reachable
            .extend((0..self.width * self.height).map(|i| self.field.at(i).is_some()));
        self.total = self.reachable.iter().filter(|&&r| r).count() as u32;
        self.seen = 0;
    }

    /// Whether world cell `p` is in the reachable area.
    #[inline]
    pub fn is_reachable(&self, p: Pos) -> bool {
        p.in_bounds(self.width, self.height)
            && self.reachable[p.x as usize * self.height + p.y as usize]
    }

    /// Counts the cells `map` saw in its last integration (or reset); returns how many of them
    /// were reachable. Call once per integration.
    #[inline]
    pub fn observe(&mut self, map: &ObservedMap) -> u32 {
        let mut n = 0;
        for &i in map.newly_seen() {
            let w = map.to_world(map.pos(i as usize));
            n += self.is_reachable(w) as u32;
        }
        self.seen += n;
        n
    }

    /// Recounts from scratch: the seen reachable cells of `map` (the naive definition, for
    /// tests and after arbitrary map edits).
    pub fn recount(&mut self, map: &ObservedMap) -> u32 {
        let mut n = 0;
        for x in 0..self.width as i32 {
            for y in 0..self.height as i32 {
                let w = Pos::new(x, y);
                if self.is_reachable(w) && map.is_seen(map.to_canvas(w)) {
                    n += 1;
                }
            }
        }
        self.seen = n;
        n
    }

    /// Number of reachable cells.
    #[inline]
    pub fn reachable_cells(&self) -> u32 {
        self.total
    }

    /// Number of seen reachable cells.
    #[inline]
    pub fn seen_cells(&self) -> u32 {
        self.seen
    }

    /// Seen reachable / reachable (1 when nothing is reachable).
    #[inline]
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.seen as f64 / self.total as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::{Env, make};

    #[test]
    fn fourrooms_reachable_area_is_260_cells() {
        let mut env = Env::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        let mut cov = Coverage::new();
        for seed in 100000..100050 {
            env.reset(seed);
            cov.reset(env.grid(), env.agent_pos());
            assert_eq!(cov.reachable_cells(), 260, "seed {seed}");
        }
    }

    #[test]
    fn doorkey_stops_at_the_locked_door() {
        let mut env = Env::new(make("MiniGrid-DoorKey-8x8-v0").unwrap(), 7).unwrap();
        let mut cov = Coverage::new();
        let mut checked = 0;
        for seed in 0..40 {
            env.reset(seed);
            cov.reset(env.grid(), env.agent_pos());
            let g = env.grid();
            let wall = |x, y| g.get(Pos::new(x, y)).object == fnav_world::Object::Wall;
            let split = (1..7)
                .find(|&x| (1..7).filter(|&y| wall(x, y)).count() >= 5)
                .unwrap();
            for x in 0..8 {
                for y in 0..8 {
                    if cov.is_reachable(Pos::new(x, y)) {
                        assert!(x < split, "seed {seed}: reachable beyond the locked door");
                    }
                }
            }
            if split > 2 {
                // A room at least two wide: the key cannot cut it, every free cell is reachable.
                let free_left = (1..split)
                    .flat_map(|x| (1..7).map(move |y| Pos::new(x, y)))
                    .filter(|&p| Passage::of_cell(g.get(p)).traversable())
                    .count() as u32;
                assert_eq!(cov.reachable_cells(), free_left, "seed {seed}");
                checked += 1;
            }
        }
        assert!(checked > 10);
    }
}
