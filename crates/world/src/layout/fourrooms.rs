//! MiniGrid's `FourRoomsEnv` (`MiniGrid-FourRooms-v0`).

use super::{Layout, place_agent, place_obj};
use crate::cell::Cell;
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// Four rooms separated by a wall cross with one gap in each of its four half-walls; the agent
/// and the goal are placed uniformly on free cells. 19x19 with `max_steps` 100 by default.
#[derive(Clone, Debug)]
pub struct FourRooms {
    /// Grid side (MiniGrid fixes 19).
    pub size: usize,
    /// Truncation limit (default 100).
    pub max_steps: u32,
}

impl Default for FourRooms {
    fn default() -> Self {
        FourRooms {
            size: 19,
            max_steps: 100,
        }
    }
}

impl Layout for FourRooms {
    fn id(&self) -> String {
        "MiniGrid-FourRooms-v0".into()
    }
    fn size(&self) -> (usize, usize) {
        (self.size, self.size)
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        let (width, height) = (self.size as i32, self.size as i32);
        grid.reset(self.size, self.size);
        grid.horz_wall(0, 0, None);
        grid.horz_wall(0, height - 1, None);
        grid.vert_wall(0, 0, None);
        grid.vert_wall(width - 1, 0, None);
        let room_w = width / 2;
        let room_h = height / 2;
        for j in 0..2 {
            for i in 0..2 {
                let x_l = i * room_w;
                let y_t = j * room_h;
                let x_r = x_l + room_w;
                let y_b = y_t + room_h;
                if i + 1 < 2 {
                    grid.vert_wall(x_r, y_t, Some(room_h));
                    let y = rng.integers((y_t + 1) as i64, y_b as i64) as i32;
                    grid.set(Pos::new(x_r, y), Cell::EMPTY);
                }
                if j + 1 < 2 {
                    grid.horz_wall(x_l, y_b, Some(room_w));
                    let x = rng.integers((x_l + 1) as i64, x_r as i64) as i32;
                    grid.set(Pos::new(x, y_b), Cell::EMPTY);
                }
            }
        }
        let (pos, dir) = place_agent(rng, grid, (0, 0), (width, height));
        place_obj(
            rng,
            grid,
            Some(Cell::GOAL),
            (0, 0),
            (width, height),
            pos,
            |_| false,
        );
        (pos, dir)
    }
}
