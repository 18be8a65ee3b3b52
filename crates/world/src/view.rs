//! The egocentric observation: MiniGrid's `gen_obs_grid` + `process_vis` + `encode`.
//!
//! With view size V, heading vector F and right vector R, view cell `[i][j]` shows world cell
//! `agent + F * (V - 1 - j) + R * (i - V / 2)`; the agent sits at `[V/2][V-1]` facing up.
//! Visibility is MiniGrid's cheap two-sweep propagation, *not* ray casting (it sees diagonally
//! past corners and never spreads back towards the agent); a line-of-sight version would not
//! match MiniGrid, and two earlier reimplementations got exactly this wrong.

use crate::cell::Cell;
use crate::grid::{Dir, Grid, Pos};

/// Largest supported view side.
pub const MAX_VIEW: usize = 31;

/// The world position that view cell `(i, j)` shows.
#[inline]
pub fn view_to_world(agent: Pos, dir: Dir, view: usize, i: usize, j: usize) -> Pos {
    let f = dir.vec();
    let r = dir.right_vec();
    let a = (view - 1 - j) as i32;
    let b = i as i32 - (view / 2) as i32;
    Pos::new(agent.x + f.x * a + r.x * b, agent.y + f.y * a + r.y * b)
}

/// Fills `cells` (`[i * V + j]`) with the unmasked view and `mask` with MiniGrid's visibility.
///
/// The agent's own cell holds what lies under it here; [`write_observation`] overwrites it.
#[inline]
pub fn view_cells(
    grid: &Grid,
    agent: Pos,
    dir: Dir,
    view: usize,
    see_through_walls: bool,
    cells: &mut [Cell],
    mask: &mut [bool],
) {
    let f = dir.vec();
    let r = dir.right_vec();
    let half = (view / 2) as i32;
    for i in 0..view {
        let b = i as i32 - half;
        for j in 0..view {
            let a = (view - 1 - j) as i32;
            let p = Pos::new(agent.x + f.x * a + r.x * b, agent.y + f.y * a + r.y * b);
            cells[i * view + j] = grid.get(p);
        }
    }
    if see_through_walls {
        mask[..view * view].fill(true);
        return;
    }
    mask[..view * view].fill(false);
    mask[(view / 2) * view + view - 1] = true;
    for j in (0..view).rev() {
        for i in 0..view - 1 {
            let k = i * view + j;
            if !mask[k] || !cells[k].see_behind() {
                continue;
            }
            mask[k + view] = true;
            if j > 0 {
                mask[k + view - 1] = true;
                mask[k - 1] = true;
            }
        }
        for i in (1..view).rev() {
            let k = i * view + j;
            if !mask[k] || !cells[k].see_behind() {
                continue;
            }
            mask[k - view] = true;
            if j > 0 {
                mask[k - view - 1] = true;
                mask[k - 1] = true;
            }
        }
    }
}

/// Writes MiniGrid's `obs["image"]` into `out` (`V * V * 3` bytes, `[i][j][c]` order, i.e.
/// `out[(i * V + j) * 3 + c]`) and the visibility into `mask` (`[i * V + j]`); `cells` is
/// caller-owned scratch of at least `V * V` cells, so nothing is allocated or cleared per call.
#[inline]
pub fn write_observation(
    grid: &Grid,
    agent: Pos,
    dir: Dir,
    carrying: Option<Cell>,
    view: usize,
    see_through_walls: bool,
    out: &mut [u8],
    mask: &mut [bool],
    cells: &mut [Cell],
) {
    view_cells(grid, agent, dir, view, see_through_walls, cells, mask);
    cells[(view / 2) * view + view - 1] = carrying.unwrap_or(Cell::EMPTY);
    for k in 0..view * view {
        let e = if mask[k] {
            cells[k].encode()
        } else {
            [0, 0, 0]
        };
        out[k * 3..k * 3 + 3].copy_from_slice(&e);
    }
}
