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

/// The grid as packed codes (`object | colour << 8 | state << 16 | transparent << 24`) with a
/// border of walls `pad` cells wide, so the view's gather is one load per cell with no bounds
/// test and no decoding. [`crate::Env`] keeps it in sync with its grid.
#[derive(Clone, Debug, Default)]
pub struct CodeGrid {
    codes: Vec<u32>,
    /// The same cells as plain encodings, row-major (`y * stride + x`) and column-major
    /// (`x * height + y`): every view column is then a contiguous run in one of the two, so the
    /// gather is a slice copy.
    enc: Vec<[u8; 3]>,
    enc_t: Vec<[u8; 3]>,
    /// Padded height.
    height: i32,
    stride: i32,
    pad: i32,
    /// Transparency as bits: `row_bits[y]` bit x and `col_bits[x]` bit y (padded coordinates),
    /// so a view row's transparency is one shift (two for reversed headings), not seven loads.
    /// Only kept when the padded grid fits 64 bits each way.
    row_bits: Vec<u64>,
    col_bits: Vec<u64>,
}

#[inline]
fn code(c: Cell) -> u32 {
    let e = c.encode();
    e[0] as u32 | (e[1] as u32) << 8 | (e[2] as u32) << 16 | (c.see_behind() as u32) << 24
}

impl CodeGrid {
    /// Rebuilds from `grid` with a wall border `pad` cells wide (the view's reach).
    pub fn rebuild(&mut self, grid: &Grid, pad: usize) {
        let pad = pad as i32;
        let (w, h) = (grid.width() as i32, grid.height() as i32);
        let (stride, height) = (w + 2 * pad, h + 2 * pad);
        let n = (stride * height) as usize;
        let bits = stride <= 64 && height <= 64;
        // Same size as before: the border is already wall and only the interior is rewritten
        // (every reset of a layout takes this path).
        if (stride, height, pad) != (self.stride, self.height, self.pad) || self.codes.len() != n {
            self.stride = stride;
            self.height = height;
            self.pad = pad;
            self.codes.clear();
            self.codes.resize(n, code(Cell::WALL));
            self.enc.clear();
            self.enc.resize(n, Cell::WALL.encode());
            self.enc_t.clear();
            self.enc_t.resize(n, Cell::WALL.encode());
            self.row_bits.clear();
            self.col_bits.clear();
            if bits {
                self.row_bits.resize(height as usize, 0);
                self.col_bits.resize(stride as usize, 0);
            }
        }
        if bits {
            // Border cells are walls: opaque, so no bits outside the interior.
            self.row_bits.fill(0);
            self.col_bits.fill(0);
        }
        for (y, row) in grid.cells().chunks_exact(w as usize).enumerate() {
            let (py, base) = (y + pad as usize, ((y as i32 + pad) * stride + pad) as usize);
            for (x, &c) in row.iter().enumerate() {
                let px = x + pad as usize;
                let e = c.encode();
                let t = c.see_behind();
                if !bits {
                    self.codes[base + x] = code(c);
                }
                self.enc[base + x] = e;
                self.enc_t[px * height as usize + py] = e;
                if bits && t {
                    self.row_bits[py] |= 1 << px;
                    self.col_bits[px] |= 1 << py;
                }
            }
        }
    }

    /// Updates one cell (inside the grid).
    #[inline]
    pub fn set(&mut self, p: Pos, c: Cell) {
        let k = ((p.y + self.pad) * self.stride + p.x + self.pad) as usize;
        self.codes[k] = code(c);
        self.enc[k] = c.encode();
        let kt = ((p.x + self.pad) * self.height + p.y + self.pad) as usize;
        self.enc_t[kt] = c.encode();
        if !self.row_bits.is_empty() {
            let (x, y) = ((p.x + self.pad) as usize, (p.y + self.pad) as usize);
            let t = c.see_behind() as u64;
            self.row_bits[y] = (self.row_bits[y] & !(1 << x)) | t << x;
            self.col_bits[x] = (self.col_bits[x] & !(1 << y)) | t << y;
        }
    }

    #[inline]
    fn index(&self, p: Pos) -> i32 {
        (p.y + self.pad) * self.stride + p.x + self.pad
    }
}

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
/// caller-owned scratch of at least `V * V` cells, used only for view sizes without a
/// specialised path, so nothing is allocated per call.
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
    codes: &CodeGrid,
) {
    // Fixed sizes let the compiler unroll the sweeps and drop every bounds check; this is the
    // hot path of every rollout (about 3x faster than the dynamic version for V = 7).
    match view {
        3 => write_fixed::<3>(codes, agent, dir, carrying, see_through_walls, out, mask),
        5 => write_fixed::<5>(codes, agent, dir, carrying, see_through_walls, out, mask),
        7 => write_fixed::<7>(codes, agent, dir, carrying, see_through_walls, out, mask),
        9 => write_fixed::<9>(codes, agent, dir, carrying, see_through_walls, out, mask),
        11 => write_fixed::<11>(codes, agent, dir, carrying, see_through_walls, out, mask),
        _ => write_dynamic(
            grid,
            agent,
            dir,
            carrying,
            view,
            see_through_walls,
            out,
            mask,
            cells,
        ),
    }
}

/// One view row of MiniGrid's visibility sweep for V = 7, tabulated: index `m | c << 7` (m =
/// cells of the row already visible, c = transparent cells), entry = the row's final visibility
/// `| (cells it makes visible in the row ahead) << 8`. A table lookup per row replaces a chain
/// of dependent bit operations (the occluded view is the hottest code of every rollout).
static ROW7: [u16; 1 << 14] = row_table7();

const fn row_table7() -> [u16; 1 << 14] {
    let mut t = [0u16; 1 << 14];
    let mut idx = 0;
    while idx < (1 << 14) {
        let mut m = (idx & 0x7f) as u32;
        let c = (idx >> 7) as u32;
        let mut up = 0u32;
        // Exactly MiniGrid's sequential sweeps over one row.
        let mut i = 0;
        while i < 6 {
            if (m >> i) & 1 == 1 && (c >> i) & 1 == 1 {
                m |= 1 << (i + 1);
                up |= (1 << (i + 1)) | (1 << i);
            }
            i += 1;
        }
        let mut i = 6;
        while i >= 1 {
            if (m >> i) & 1 == 1 && (c >> i) & 1 == 1 {
                m |= 1 << (i - 1);
                up |= (1 << (i - 1)) | (1 << i);
            }
            i -= 1;
        }
        t[idx] = (m | up << 8) as u16;
        idx += 1;
    }
    t
}

/// Grows `seed` towards higher bits through `pass` (every reached bit is in `pass`).
#[inline(always)]
fn fill_up(mut seed: u32, mut pass: u32) -> u32 {
    seed |= pass & (seed << 1);
    pass &= pass << 1;
    seed |= pass & (seed << 2);
    pass &= pass << 2;
    seed |= pass & (seed << 4);
    pass &= pass << 4;
    seed | (pass & (seed << 8))
}

/// Grows `seed` towards lower bits through `pass`.
#[inline(always)]
fn fill_down(mut seed: u32, mut pass: u32) -> u32 {
    seed |= pass & (seed >> 1);
    pass &= pass >> 1;
    seed |= pass & (seed >> 2);
    pass &= pass >> 2;
    seed |= pass & (seed >> 4);
    pass &= pass >> 4;
    seed | (pass & (seed >> 8))
}

#[inline(always)]
fn write_fixed<const V: usize>(
    codes: &CodeGrid,
    agent: Pos,
    dir: Dir,
    carrying: Option<Cell>,
    see_through_walls: bool,
    out: &mut [u8],
    mask_out: &mut [bool],
) {
    let out = &mut out[..V * V * 3];
    let mask_out = &mut mask_out[..V * V];
    let f = dir.vec();
    let r = dir.right_vec();
    let half = (V / 2) as i32;
    // Steps through the padded code array: one view column is a walk from the agent's far
    // corner towards it along -F.
    let df = f.x + f.y * codes.stride;
    let dr = r.x + r.y * codes.stride;
    let corner = codes.index(agent) + df * (V as i32 - 1) - dr * half;
    let table = &codes.codes[..];
    let full: u32 = (1 << V) - 1;
    // Row j of the view as bit masks over i: which cells are transparent.
    let mut clear = [0u32; V];
    if !see_through_walls {
        if codes.row_bits.is_empty() {
            for (j, row) in clear.iter_mut().enumerate() {
                let base = corner - df * j as i32;
                for i in 0..V {
                    *row |= (table[(base + dr * i as i32) as usize] >> 24) << i;
                }
            }
        } else {
            let (px, py) = (agent.x + codes.pad, agent.y + codes.pad);
            let rev = |b: u32| b.reverse_bits() >> (32 - V);
            for (j, row) in clear.iter_mut().enumerate() {
                let a = (V - 1 - j) as i32;
                *row = match dir {
                    Dir::Up => (codes.row_bits[(py - a) as usize] >> (px - half)) as u32 & full,
                    Dir::Down => {
                        rev((codes.row_bits[(py + a) as usize] >> (px - half)) as u32 & full)
                    }
                    Dir::Right => (codes.col_bits[(px + a) as usize] >> (py - half)) as u32 & full,
                    Dir::Left => {
                        rev((codes.col_bits[(px - a) as usize] >> (py - half)) as u32 & full)
                    }
                };
            }
        }
    }
    let mut mask = [full; V];
    if !see_through_walls {
        // MiniGrid's two sweeps per row, as bit operations. The left-to-right sweep spreads a
        // visible transparent cell to its right neighbour (which chains through runs of
        // transparent cells) and to the row ahead, diagonally and straight; the right-to-left
        // sweep does the mirror image. Fixpoint iteration of the shifts reproduces the sequential
        // sweep exactly, because each sweep only moves in its own direction.
        mask = [0; V];
        // The agent's own cell is transparent (it can only stand on transparent cells).
        clear[V - 1] |= 1 << (V / 2);
        mask[V - 1] = 1 << (V / 2);
        if V == 7 {
            for j in (0..V).rev() {
                let e = ROW7[(mask[j] | clear[j] << 7) as usize] as u32;
                mask[j] = e & 0x7f;
                if j > 0 {
                    mask[j - 1] |= e >> 8;
                }
            }
        } else {
            for j in (0..V).rev() {
                let c = clear[j];
                let m = mask[j];
                // Transparent visible cells, grown along runs of transparent cells (Kogge-Stone
                // doubling), spread one step further in the sweep direction.
                let q = fill_up(m & c, c);
                let m = m | ((q << 1) & full);
                let p_lr = m & c & (full >> 1);
                let q = fill_down(m & c & !1, c & !1);
                let m = m | (q >> 1);
                let p_rl = m & c & !1;
                mask[j] = m;
                if j > 0 {
                    mask[j - 1] |= (p_lr | (p_lr << 1) | p_rl | (p_rl >> 1)) & full;
                }
            }
        }
    }
    // Copy every cell, then blank the hidden ones (typically a minority), visiting only their
    // bits.
    // Written straight into the caller's buffers: `[i][j][c]` is `out[(i * V + j) * 3 + c]`.
    let (obs, _) = out.as_chunks_mut::<3>();
    mask_out.fill(true);
    let (px, py) = (agent.x + codes.pad, agent.y + codes.pad);
    let (st, ht) = (codes.stride, codes.height);
    let far = (V - 1) as i32;
    for (i, col) in obs.chunks_exact_mut(V).enumerate() {
        let b = i as i32 - half;
        // View column i: cells j = 0..V from the farthest ahead to the agent's row.
        match dir {
            Dir::Up => {
                let s = ((px + b) * ht + py - far) as usize;
                col.copy_from_slice(&codes.enc_t[s..s + V]);
            }
            Dir::Down => {
                let s = ((px - b) * ht + py) as usize;
                for (d, e) in col.iter_mut().zip(codes.enc_t[s..s + V].iter().rev()) {
                    *d = *e;
                }
            }
            Dir::Left => {
                let s = ((py - b) * st + px - far) as usize;
                col.copy_from_slice(&codes.enc[s..s + V]);
            }
            Dir::Right => {
                let s = ((py + b) * st + px) as usize;
                for (d, e) in col.iter_mut().zip(codes.enc[s..s + V].iter().rev()) {
                    *d = *e;
                }
            }
        }
    }
    for (j, &m) in mask.iter().enumerate() {
        let mut hidden = !m & full;
        while hidden != 0 {
            let i = hidden.trailing_zeros() as usize;
            obs[i * V + j] = [0; 3];
            mask_out[i * V + j] = false;
            hidden &= hidden - 1;
        }
    }
    obs[(V / 2) * V + V - 1] = carrying.unwrap_or(Cell::EMPTY).encode();
}

fn write_dynamic(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::{Color, DoorState, Object};

    /// The specialised and the dynamic paths agree on random grids, headings and view sizes.
    #[test]
    fn fixed_and_dynamic_views_agree() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        let palette = [
            Cell::EMPTY,
            Cell::EMPTY,
            Cell::WALL,
            Cell::GOAL,
            Cell::door(Color::Red, DoorState::Open),
            Cell::door(Color::Blue, DoorState::Closed),
            Cell::new(Object::Key, Color::Yellow),
        ];
        for _ in 0..300 {
            let (w, h) = (3 + next() as usize % 14, 3 + next() as usize % 14);
            let mut g = Grid::new(w, h).unwrap();
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    g.set(Pos::new(x, y), palette[next() as usize % palette.len()]);
                }
            }
            let agent = Pos::new((next() as usize % w) as i32, (next() as usize % h) as i32);
            g.set(agent, Cell::EMPTY);
            let dir = Dir::ALL[next() as usize % 4];
            let carrying = (next() % 2 == 0).then_some(Cell::new(Object::Ball, Color::Purple));
            for view in [3, 5, 7, 9, 11] {
                for stw in [false, true] {
                    let n = view * view;
                    let (mut o1, mut o2) = (vec![9u8; n * 3], vec![7u8; n * 3]);
                    let (mut m1, mut m2) = (vec![false; n], vec![true; n]);
                    let mut cells = vec![Cell::EMPTY; n];
                    let mut codes = CodeGrid::default();
                    codes.rebuild(&g, view);
                    write_observation(
                        &g, agent, dir, carrying, view, stw, &mut o1, &mut m1, &mut cells, &codes,
                    );
                    write_dynamic(
                        &g, agent, dir, carrying, view, stw, &mut o2, &mut m2, &mut cells,
                    );
                    assert_eq!((o1, m1), (o2, m2), "view {view} see-through {stw}");
                }
            }
        }
    }
}
