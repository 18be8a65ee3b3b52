//! What a planner may walk on: DESIGN.md's "traversable", as one byte per cell.
//!
//! Planners never look at full cell encodings; they read a flat array of [`Passage`] classes so
//! that the hot loops touch one byte per cell. Cells are indexed `x * height + y` (MiniGrid's
//! `[x][y]` order), the same layout as the observed map's exported arrays.

use fnav_world::{Cell, DoorState, Grid, Object, Pos};

use crate::error::{Error, Result};

/// How a planner treats a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum Passage {
    /// Never observed: not traversable (planners stay on the known map).
    #[default]
    Unseen = 0,
    /// Empty, floor, goal or open door: one `forward` enters it.
    Free = 1,
    /// Closed unlocked door: traversable at the cost of one `toggle` before the `forward`.
    Door = 2,
    /// Wall, locked door, lava, key, ball, box: never entered (planners do not fetch keys).
    Blocked = 3,
}

impl Passage {
    /// The class of a MiniGrid encoding `[object, colour, state]`.
    #[inline]
    pub fn of_encoding(enc: [u8; 3]) -> Passage {
        const EMPTY: u8 = Object::Empty as u8;
        const FLOOR: u8 = Object::Floor as u8;
        const GOAL: u8 = Object::Goal as u8;
        const DOOR: u8 = Object::Door as u8;
        match enc[0] {
            0 => Passage::Unseen,
            EMPTY | FLOOR | GOAL => Passage::Free,
            DOOR => match enc[2] {
                s if s == DoorState::Open as u8 => Passage::Free,
                s if s == DoorState::Closed as u8 => Passage::Door,
                _ => Passage::Blocked,
            },
            _ => Passage::Blocked,
        }
    }

    /// The class of a world cell.
    #[inline]
    pub fn of_cell(c: Cell) -> Passage {
        Passage::of_encoding(c.encode())
    }

    /// Traversable for planning (free, or a closed door the planner will open).
    #[inline]
    pub fn traversable(self) -> bool {
        matches!(self, Passage::Free | Passage::Door)
    }
}

/// A read-only view of a flat `[x][y]` array of passage classes: what every planner runs on,
/// whether it comes from the observed map or from the true world grid.
#[derive(Clone, Copy, Debug)]
pub struct PlanGrid<'a> {
    width: usize,
    height: usize,
    class: &'a [Passage],
}

impl<'a> PlanGrid<'a> {
    /// A view of `class` (`width * height` cells, index `x * height + y`).
    pub fn new(width: usize, height: usize, class: &'a [Passage]) -> Result<PlanGrid<'a>> {
        if width == 0 || height == 0 || class.len() != width * height {
            return Err(Error::Size(format!(
                "plan grid {width}x{height} needs {} cells, got {}",
                width * height,
                class.len()
            )));
        }
        Ok(PlanGrid {
            width,
            height,
            class,
        })
    }

    /// Width (x extent).
    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height (y extent).
    #[inline]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The flat classes.
    #[inline]
    pub fn classes(&self) -> &'a [Passage] {
        self.class
    }

    /// Flat index of `p`, or `None` outside.
    #[inline]
    pub fn index(&self, p: Pos) -> Option<usize> {
        if p.in_bounds(self.width, self.height) {
            Some(p.x as usize * self.height + p.y as usize)
        } else {
            None
        }
    }

    /// Position of a flat index.
    #[inline]
    pub fn pos(&self, idx: usize) -> Pos {
        Pos::new((idx / self.height) as i32, (idx % self.height) as i32)
    }

    /// The class at `p`; outside the grid is [`Passage::Blocked`].
    #[inline]
    pub fn get(&self, p: Pos) -> Passage {
        match self.index(p) {
            Some(i) => self.class[i],
            None => Passage::Blocked,
        }
    }
}

/// Writes the classes of a true world grid into `out` (`[x][y]`, resized), for planning on the
/// full map (coverage, oracles, the local task's submaps).
pub fn grid_classes(grid: &Grid, out: &mut Vec<Passage>) {
    let (w, h) = (grid.width(), grid.height());
    out.clear();
    out.reserve(w * h);
    for x in 0..w {
        for y in 0..h {
            out.push(Passage::of_cell(grid.get(Pos::new(x as i32, y as i32))));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::Color;

    #[test]
    fn classes_follow_design_traversable() {
        assert_eq!(Passage::of_cell(Cell::EMPTY), Passage::Free);
        assert_eq!(Passage::of_cell(Cell::GOAL), Passage::Free);
        assert_eq!(
            Passage::of_cell(Cell::new(Object::Floor, Color::Blue)),
            Passage::Free
        );
        assert_eq!(
            Passage::of_cell(Cell::door(Color::Red, DoorState::Open)),
            Passage::Free
        );
        assert_eq!(
            Passage::of_cell(Cell::door(Color::Red, DoorState::Closed)),
            Passage::Door
        );
        assert_eq!(
            Passage::of_cell(Cell::door(Color::Red, DoorState::Locked)),
            Passage::Blocked
        );
        for c in [
            Cell::WALL,
            Cell::LAVA,
            Cell::new(Object::Key, Color::Yellow),
            Cell::new(Object::Ball, Color::Red),
            Cell::new(Object::Box, Color::Red),
        ] {
            assert_eq!(Passage::of_cell(c), Passage::Blocked, "{c:?}");
        }
        assert_eq!(Passage::of_encoding([0, 0, 0]), Passage::Unseen);
    }

    #[test]
    fn plan_grid_indexes_x_major_and_blocks_outside() {
        let class = vec![Passage::Free; 6];
        assert!(PlanGrid::new(2, 4, &class).is_err());
        let g = PlanGrid::new(2, 3, &class).unwrap();
        assert_eq!(g.index(Pos::new(1, 2)), Some(5));
        assert_eq!(g.pos(5), Pos::new(1, 2));
        assert_eq!(g.get(Pos::new(-1, 0)), Passage::Blocked);
        assert_eq!(g.get(Pos::new(0, 3)), Passage::Blocked);
    }
}
