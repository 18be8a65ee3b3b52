//! MiniGrid's `EmptyEnv` (`MiniGrid-Empty-NxN-v0`, `MiniGrid-Empty-Random-NxN-v0`).

use super::{Layout, place_agent};
use crate::cell::Cell;
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// An empty room with the goal in the bottom-right corner. The agent starts at (1, 1) facing
/// right, or (the `Random` ids) at a uniformly drawn free cell and heading. MiniGrid gives this
/// env `see_through_walls = true` and `max_steps = 4 * size^2`.
#[derive(Clone, Debug)]
pub struct Empty {
    /// Grid side, outer wall included.
    pub size: usize,
    /// Draw the start pose instead of (1, 1) facing right.
    pub random_start: bool,
}

impl Layout for Empty {
    fn id(&self) -> String {
        if self.random_start {
            format!("MiniGrid-Empty-Random-{0}x{0}-v0", self.size)
        } else {
            format!("MiniGrid-Empty-{0}x{0}-v0", self.size)
        }
    }
    fn size(&self) -> (usize, usize) {
        (self.size, self.size)
    }
    fn max_steps(&self) -> u32 {
        4 * (self.size * self.size) as u32
    }
    fn see_through_walls(&self) -> bool {
        true
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        let s = self.size as i32;
        grid.reset(self.size, self.size);
        grid.wall_rect(0, 0, s, s);
        grid.set(Pos::new(s - 2, s - 2), Cell::GOAL);
        if self.random_start {
            place_agent(rng, grid, (0, 0), (s, s))
        } else {
            (Pos::new(1, 1), Dir::Right)
        }
    }
}
