//! Positions, headings and the grid of cells.

use crate::cell::{Cell, Object, minigrid_enum};
use crate::error::{Error, Result};

/// A cell position; `x` is the column (right), `y` the row (down), as in MiniGrid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Pos {
    /// Column.
    pub x: i32,
    /// Row (increasing downwards).
    pub y: i32,
}

impl Pos {
    /// A position.
    pub const fn new(x: i32, y: i32) -> Pos {
        Pos { x, y }
    }

    /// Whether `0 <= x < width` and `0 <= y < height`: the bounds test of every `[x][y]` array
    /// (one unsigned compare per axis, a negative coordinate wraps to a huge value).
    #[inline]
    pub const fn in_bounds(self, width: usize, height: usize) -> bool {
        (self.x as u32 as usize) < width && (self.y as u32 as usize) < height
    }
}

impl std::ops::Add for Pos {
    type Output = Pos;
    fn add(self, o: Pos) -> Pos {
        Pos::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for Pos {
    type Output = Pos;
    fn sub(self, o: Pos) -> Pos {
        Pos::new(self.x - o.x, self.y - o.y)
    }
}

minigrid_enum! {
    /// A heading, MiniGrid's `agent_dir`: 0 = +x (right), 1 = +y (down), 2 = -x, 3 = -y.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
    pub enum Dir (u8, "direction") {
        /// 0: +x.
        #[default]
        Right = 0,
        /// 1: +y.
        Down = 1,
        /// 2: -x.
        Left = 2,
        /// 3: -y.
        Up = 3,
    }
}

impl Dir {
    /// MiniGrid's `DIR_TO_VEC[dir]`.
    #[inline]
    pub fn vec(self) -> Pos {
        match self {
            Dir::Right => Pos::new(1, 0),
            Dir::Down => Pos::new(0, 1),
            Dir::Left => Pos::new(-1, 0),
            Dir::Up => Pos::new(0, -1),
        }
    }

    /// The agent's right-hand side, `R = (-F.y, F.x)`.
    #[inline]
    pub fn right_vec(self) -> Pos {
        let f = self.vec();
        Pos::new(-f.y, f.x)
    }

    /// Heading after turning left (`(d + 3) % 4`).
    #[inline]
    pub fn left(self) -> Dir {
        Dir::ALL[(self as usize + 3) % 4]
    }

    /// Heading after turning right (`(d + 1) % 4`).
    #[inline]
    pub fn right(self) -> Dir {
        Dir::ALL[(self as usize + 1) % 4]
    }
}

/// A `width x height` grid of cells, stored row-major (`y * width + x`) in one flat vector.
///
/// MiniGrid indexes its encoding `[x][y]`; [`Grid::encode`] and [`Grid::from_encoding`] convert.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Grid {
    width: usize,
    height: usize,
    cells: Vec<Cell>,
}

impl Grid {
    /// An all-empty grid. Fails on a zero dimension or one above 1024.
    pub fn new(width: usize, height: usize) -> Result<Grid> {
        if width == 0 || height == 0 || width > 1024 || height > 1024 {
            return Err(Error::State(format!(
                "grid size {width}x{height} is not in 1..=1024 x 1..=1024"
            )));
        }
        Ok(Grid {
            width,
            height,
            cells: vec![Cell::EMPTY; width * height],
        })
    }

    /// Width (number of columns).
    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height (number of rows).
    #[inline]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Whether `p` lies inside the grid.
    #[inline]
    pub fn contains(&self, p: Pos) -> bool {
        p.in_bounds(self.width, self.height)
    }

    /// The cell at `p`; outside the grid reads as a wall, as MiniGrid's slices do.
    #[inline]
    pub fn get(&self, p: Pos) -> Cell {
        if self.contains(p) {
            self.cells[p.y as usize * self.width + p.x as usize]
        } else {
            Cell::WALL
        }
    }

    /// Sets the cell at `p` (ignored outside the grid).
    #[inline]
    pub fn set(&mut self, p: Pos, c: Cell) {
        if self.contains(p) {
            self.cells[p.y as usize * self.width + p.x as usize] = c;
        }
    }

    /// All cells, row-major.
    #[inline]
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// A hash of the grid's *structure*: its size and which cells are walls, doors or lava
    /// (everything else, goals and objects that move included, counts as free). Two seeds of
    /// one layout family with the same structure are the same map to an explorer, whatever
    /// the start pose and goal; the held-out-layout rule of the tasks layer is built on it.
    /// FNV-1a over the codes, finished with a bit mixer so every bit is usable; stable
    /// across machines and versions (tested against fixed values).
    pub fn structure_hash(&self) -> u64 {
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |b: u8| {
            h ^= b as u64;
            h = h.wrapping_mul(PRIME);
        };
        for b in (self.width as u32).to_le_bytes() {
            eat(b);
        }
        for b in (self.height as u32).to_le_bytes() {
            eat(b);
        }
        for c in &self.cells {
            eat(match c.object {
                Object::Wall | Object::Door | Object::Lava => c.object as u8,
                _ => Object::Empty as u8,
            });
        }
        fnav_base::mix_seed(h, 0x5eed)
    }

    /// Resizes to `width x height` and fills with empty cells, reusing the allocation.
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.cells.clear();
        self.cells.resize(width * height, Cell::EMPTY);
    }

    /// MiniGrid's `horz_wall(x, y, length)`: `length` walls rightwards from `(x, y)`.
    pub fn horz_wall(&mut self, x: i32, y: i32, length: Option<i32>) {
        let len = length.unwrap_or(self.width as i32 - x);
        for i in 0..len {
            self.set(Pos::new(x + i, y), Cell::WALL);
        }
    }

    /// MiniGrid's `vert_wall(x, y, length)`: `length` walls downwards from `(x, y)`.
    pub fn vert_wall(&mut self, x: i32, y: i32, length: Option<i32>) {
        let len = length.unwrap_or(self.height as i32 - y);
        for j in 0..len {
            self.set(Pos::new(x, y + j), Cell::WALL);
        }
    }

    /// MiniGrid's `wall_rect(x, y, w, h)`: the outline of a rectangle.
    pub fn wall_rect(&mut self, x: i32, y: i32, w: i32, h: i32) {
        self.horz_wall(x, y, Some(w));
        self.horz_wall(x, y + h - 1, Some(w));
        self.vert_wall(x, y, Some(h));
        self.vert_wall(x + w - 1, y, Some(h));
    }

    /// MiniGrid's `grid.encode()`: `out[x][y] = [object, colour, state]`.
    pub fn encode(&self) -> Vec<Vec<[u8; 3]>> {
        (0..self.width)
            .map(|x| {
                (0..self.height)
                    .map(|y| self.get(Pos::new(x as i32, y as i32)).encode())
                    .collect()
            })
            .collect()
    }

    /// Builds a grid from MiniGrid's `[x][y][3]` encoding (outer length = width).
    pub fn from_encoding(enc: &[Vec<[u8; 3]>]) -> Result<Grid> {
        let width = enc.len();
        let height = enc.first().map(|c| c.len()).unwrap_or(0);
        let mut g = Grid::new(width, height)?;
        for (x, col) in enc.iter().enumerate() {
            if col.len() != height {
                return Err(Error::State(format!(
                    "grid column {x} has {} cells, column 0 has {height}",
                    col.len()
                )));
            }
            for (y, v) in col.iter().enumerate() {
                let c = Cell::decode(*v)
                    .map_err(|e| Error::Encoding(format!("cell ({x}, {y}): {e}")))?;
                if c.object == crate::cell::Object::Unseen {
                    return Err(Error::Encoding(format!("cell ({x}, {y}) is unseen (0)")));
                }
                g.set(Pos::new(x as i32, y as i32), c);
            }
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The structure hash sees walls, doors and lava and nothing else: moving the goal or a
    /// key keeps it, adding a wall or a door (in any state) changes it, as does the size.
    #[test]
    fn structure_hash_sees_walls_doors_and_lava_only() {
        let mut g = Grid::new(9, 7).unwrap();
        g.wall_rect(0, 0, 9, 7);
        let base = g.structure_hash();
        let mut moved = g.clone();
        moved.set(Pos::new(3, 3), Cell::GOAL);
        moved.set(Pos::new(2, 4), Cell::new(Object::Key, crate::Color::Red));
        assert_eq!(moved.structure_hash(), base);
        for c in [
            Cell::WALL,
            Cell::LAVA,
            Cell::door(crate::Color::Blue, crate::DoorState::Open),
            Cell::door(crate::Color::Blue, crate::DoorState::Locked),
        ] {
            let mut h = g.clone();
            h.set(Pos::new(4, 2), c);
            assert_ne!(h.structure_hash(), base, "{c:?}");
        }
        let mut big = Grid::new(7, 9).unwrap();
        big.wall_rect(0, 0, 7, 9);
        assert_ne!(big.structure_hash(), base);
    }

    #[test]
    fn turning_is_modular_and_right_is_perpendicular() {
        for d in Dir::ALL {
            assert_eq!(d.left().right(), d);
            assert_eq!(d.right().right().right().right(), d);
            let f = d.vec();
            let r = d.right_vec();
            assert_eq!(f.x * r.x + f.y * r.y, 0);
            assert_eq!(
                d.right().vec(),
                r,
                "turning right faces the right-hand side"
            );
        }
    }

    #[test]
    fn outside_reads_as_wall_and_encoding_roundtrips() {
        let mut g = Grid::new(4, 3).unwrap();
        g.wall_rect(0, 0, 4, 3);
        g.set(Pos::new(1, 1), Cell::GOAL);
        assert_eq!(g.get(Pos::new(-1, 0)), Cell::WALL);
        assert_eq!(g.get(Pos::new(4, 1)), Cell::WALL);
        let enc = g.encode();
        assert_eq!(enc.len(), 4);
        assert_eq!(enc[1][1], [8, 1, 0]);
        assert_eq!(Grid::from_encoding(&enc).unwrap(), g);
        assert!(Grid::new(0, 3).is_err());
    }
}
