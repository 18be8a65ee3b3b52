//! MiniGrid's `DoorKeyEnv` (`MiniGrid-DoorKey-NxN-v0`).

use super::{Layout, place_agent, place_obj};
use crate::cell::{Cell, Color, DoorState, Object};
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// A wall column with a locked yellow door; the agent and the yellow key are left of it, the goal
/// in the bottom-right corner. `max_steps = 10 * size^2`.
#[derive(Clone, Debug)]
pub struct DoorKey {
    /// Grid side, outer wall included (at least 5).
    pub size: usize,
}

impl Layout for DoorKey {
    fn id(&self) -> String {
        format!("MiniGrid-DoorKey-{0}x{0}-v0", self.size)
    }
    fn size(&self) -> (usize, usize) {
        (self.size, self.size)
    }
    fn max_steps(&self) -> u32 {
        10 * (self.size * self.size) as u32
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        let s = self.size as i32;
        grid.reset(self.size, self.size);
        grid.wall_rect(0, 0, s, s);
        grid.set(Pos::new(s - 2, s - 2), Cell::GOAL);
        let split = rng.integers(2, (s - 2) as i64) as i32;
        grid.vert_wall(split, 0, None);
        let (pos, dir) = place_agent(rng, grid, (0, 0), (split, s));
        let door = rng.integers(1, (s - 2) as i64) as i32;
        grid.set(
            Pos::new(split, door),
            Cell::door(Color::Yellow, DoorState::Locked),
        );
        let key = Cell::new(Object::Key, Color::Yellow);
        place_obj(rng, grid, Some(key), (0, 0), (split, s), pos, |_| false);
        (pos, dir)
    }
}
