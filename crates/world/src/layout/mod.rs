//! Layouts: each generates a grid and a start pose; the [`crate::Env`] core steps them all.
//!
//! This mirrors MiniGrid (one env core, each env only writes `_gen_grid`). Generation draws from
//! [`NpRandom`] in exactly MiniGrid's order, so `reset(seed)` gives MiniGrid's layout for the
//! same seed. [`registry`] maps MiniGrid ids such as `MiniGrid-FourRooms-v0` to layouts.
//!
//! Beyond MiniGrid, procedural families of any size are registered under `FrontierNav-` ids
//! (see [`registry`]): [`Floorplan`] (rooms, corridors and doors), [`Maze`] (perfect and
//! braided) and [`MultiRoom`] at any number of rooms and grid size. Each has a documented serde
//! parameter struct whose fields can be set in the id itself ([`params`]).

mod doorkey;
mod empty;
pub mod floorplan;
mod fourrooms;
pub mod maze;
mod multiroom;
pub mod params;
pub mod registry;
#[cfg(test)]
pub(crate) mod testutil;

pub use doorkey::DoorKey;
pub use empty::Empty;
pub use floorplan::{Floorplan, FloorplanParams};
pub use fourrooms::FourRooms;
pub use maze::{Maze, MazeParams};
pub use multiroom::{MultiRoom, MultiRoomParams};
pub use params::FamilyParams;
pub use registry::{make, parse_env_id, registered_ids};

use crate::cell::Cell;
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;
use crate::state::State;

/// A generator of grids and start poses, MiniGrid's `_gen_grid`.
pub trait Layout: Send + Sync + std::fmt::Debug {
    /// The MiniGrid id (or a descriptive name for custom layouts).
    fn id(&self) -> String;
    /// Grid `(width, height)`.
    fn size(&self) -> (usize, usize);
    /// MiniGrid's default `max_steps` for this layout.
    fn max_steps(&self) -> u32;
    /// MiniGrid's default `see_through_walls` for this layout.
    fn see_through_walls(&self) -> bool {
        false
    }
    /// Writes a fresh grid into `grid` (resizing it) and returns the start pose, drawing from
    /// `rng` exactly as MiniGrid 3.2.0 does.
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir);
}

/// A layout that always restores one fixed state (loaded maps and traces).
#[derive(Clone, Debug)]
pub struct FixedLayout {
    state: State,
}

impl FixedLayout {
    /// A layout whose every reset restores `state`.
    pub fn new(state: State) -> FixedLayout {
        FixedLayout { state }
    }
}

impl Layout for FixedLayout {
    fn id(&self) -> String {
        format!(
            "fixed-{}x{}",
            self.state.grid.width(),
            self.state.grid.height()
        )
    }
    fn size(&self) -> (usize, usize) {
        (self.state.grid.width(), self.state.grid.height())
    }
    fn max_steps(&self) -> u32 {
        self.state.max_steps
    }
    fn see_through_walls(&self) -> bool {
        self.state.see_through_walls
    }
    fn generate(&self, _rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        grid.clone_from(&self.state.grid);
        (self.state.agent_pos, self.state.agent_dir)
    }
}

/// MiniGrid's `place_obj`: rejection-sample a cell in the rectangle `top .. top + size`
/// (clipped to the grid) that is empty and not the agent's, and that `reject` does not refuse;
/// put `obj` there. Draws x then y with `integers`, as Python evaluates the tuple.
pub(crate) fn place_obj(
    rng: &mut NpRandom,
    grid: &mut Grid,
    obj: Option<Cell>,
    top: (i32, i32),
    size: (i32, i32),
    agent: Pos,
    reject: impl Fn(Pos) -> bool,
) -> Pos {
    let top = (top.0.max(0), top.1.max(0));
    let (w, h) = (grid.width() as i32, grid.height() as i32);
    loop {
        let x = rng.integers(top.0 as i64, (top.0 + size.0).min(w) as i64) as i32;
        let y = rng.integers(top.1 as i64, (top.1 + size.1).min(h) as i64) as i32;
        let p = Pos::new(x, y);
        if grid.get(p) != Cell::EMPTY || p == agent || reject(p) {
            continue;
        }
        if let Some(o) = obj {
            grid.set(p, o);
        }
        return p;
    }
}

/// MiniGrid's `place_agent(top, size, rand_dir=True)`: a free cell, then a heading in 0..4.
pub(crate) fn place_agent(
    rng: &mut NpRandom,
    grid: &mut Grid,
    top: (i32, i32),
    size: (i32, i32),
) -> (Pos, Dir) {
    let pos = place_obj(rng, grid, None, top, size, Pos::new(-1, -1), |_| false);
    let dir = Dir::ALL[rng.integers(0, 4) as usize];
    (pos, dir)
}

/// A uniformly drawn empty cell (by its rank among the empty cells, row-major) and a uniform
/// heading: the start pose of the procedural families. Two draws; `(1, 1)` facing right if the
/// grid has no empty cell (parameter validation rules that out).
pub(crate) fn random_free_pose(rng: &mut NpRandom, grid: &Grid) -> (Pos, Dir) {
    let free = grid.cells().iter().filter(|&&c| c == Cell::EMPTY).count();
    if free == 0 {
        return (Pos::new(1, 1), Dir::Right);
    }
    let k = rng.integers(0, free as i64) as usize;
    let i = grid
        .cells()
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == Cell::EMPTY)
        .nth(k)
        .map_or(0, |(i, _)| i);
    let w = grid.width();
    let dir = Dir::ALL[rng.integers(0, 4) as usize];
    (Pos::new((i % w) as i32, (i / w) as i32), dir)
}
