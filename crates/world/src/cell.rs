//! Cells and objects with MiniGrid's integer encodings.
//!
//! Every enum here carries MiniGrid 3.2.0's own index as its discriminant, so encoding a cell is a
//! cast and decoding is a checked table lookup. The values are checked against the tables that
//! MiniGrid itself wrote into the reference traces (`tests/conformance.rs`).

use crate::error::{Error, Result};

/// Object type, with MiniGrid's `OBJECT_TO_IDX` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Object {
    /// Never observed (only in observations and observed maps).
    Unseen = 0,
    /// Empty cell (MiniGrid's `None`).
    Empty = 1,
    /// Wall: opaque, blocks movement.
    Wall = 2,
    /// Floor tile: walkable, coloured.
    Floor = 3,
    /// Door: open, closed or locked (see [`DoorState`]).
    Door = 4,
    /// Key: can be picked up, unlocks the door of its colour.
    Key = 5,
    /// Ball: can be picked up, blocks movement.
    Ball = 6,
    /// Box: can be picked up, blocks movement; toggling replaces it with its (empty) contents.
    Box = 7,
    /// Goal: walkable, ends the MiniGrid task with a reward.
    Goal = 8,
    /// Lava: walkable, ends the MiniGrid task with no reward.
    Lava = 9,
    /// The agent (MiniGrid has the index; it never appears in a grid or an observation).
    Agent = 10,
}

/// Colour, with MiniGrid's `COLOR_TO_IDX` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Color {
    /// `red` = 0
    Red = 0,
    /// `green` = 1
    Green = 1,
    /// `blue` = 2
    Blue = 2,
    /// `purple` = 3
    Purple = 3,
    /// `yellow` = 4
    Yellow = 4,
    /// `grey` = 5
    Grey = 5,
}

/// Door state, with MiniGrid's `STATE_TO_IDX` values. Non-door cells always encode state 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum DoorState {
    /// `open` = 0 (also the state of every non-door cell)
    Open = 0,
    /// `closed` = 1
    Closed = 1,
    /// `locked` = 2
    Locked = 2,
}

impl Object {
    /// All objects in index order.
    pub const ALL: [Object; 11] = [
        Object::Unseen,
        Object::Empty,
        Object::Wall,
        Object::Floor,
        Object::Door,
        Object::Key,
        Object::Ball,
        Object::Box,
        Object::Goal,
        Object::Lava,
        Object::Agent,
    ];

    /// MiniGrid's name for the object (the key in `OBJECT_TO_IDX`).
    pub fn name(self) -> &'static str {
        [
            "unseen", "empty", "wall", "floor", "door", "key", "ball", "box", "goal", "lava",
            "agent",
        ][self as usize]
    }

    /// Decodes an object index.
    pub fn from_index(i: u8) -> Result<Self> {
        Self::ALL
            .get(i as usize)
            .copied()
            .ok_or_else(|| Error::Encoding(format!("object index {i} is not in 0..=10")))
    }

    /// Whether the object can be picked up (key, ball, box).
    pub fn can_pickup(self) -> bool {
        matches!(self, Object::Key | Object::Ball | Object::Box)
    }
}

impl Color {
    /// All colours in index order.
    pub const ALL: [Color; 6] = [
        Color::Red,
        Color::Green,
        Color::Blue,
        Color::Purple,
        Color::Yellow,
        Color::Grey,
    ];

    /// MiniGrid's name for the colour (the key in `COLOR_TO_IDX`).
    pub fn name(self) -> &'static str {
        ["red", "green", "blue", "purple", "yellow", "grey"][self as usize]
    }

    /// Decodes a colour index.
    pub fn from_index(i: u8) -> Result<Self> {
        Self::ALL
            .get(i as usize)
            .copied()
            .ok_or_else(|| Error::Encoding(format!("colour index {i} is not in 0..=5")))
    }

    /// MiniGrid's RGB value for the colour (`COLORS` in `minigrid/core/constants.py`).
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Color::Red => [255, 0, 0],
            Color::Green => [0, 255, 0],
            Color::Blue => [0, 0, 255],
            Color::Purple => [112, 39, 195],
            Color::Yellow => [255, 255, 0],
            Color::Grey => [100, 100, 100],
        }
    }
}

impl DoorState {
    /// All states in index order.
    pub const ALL: [DoorState; 3] = [DoorState::Open, DoorState::Closed, DoorState::Locked];

    /// MiniGrid's name for the state (the key in `STATE_TO_IDX`).
    pub fn name(self) -> &'static str {
        ["open", "closed", "locked"][self as usize]
    }

    /// Decodes a state index.
    pub fn from_index(i: u8) -> Result<Self> {
        Self::ALL
            .get(i as usize)
            .copied()
            .ok_or_else(|| Error::Encoding(format!("state index {i} is not in 0..=2")))
    }
}

/// One grid cell: object, colour and state, exactly MiniGrid's `[object_idx, color_idx, state]`.
///
/// Three bytes, so a 19x19 grid is about a kilobyte and stepping stays in cache.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Cell {
    /// Object type.
    pub object: Object,
    /// Colour (0 for empty and unseen cells).
    pub color: Color,
    /// Door state (0 for every non-door cell).
    pub state: DoorState,
}

impl Cell {
    /// `[0, 0, 0]`: never observed.
    pub const UNSEEN: Cell = Cell::new(Object::Unseen, Color::Red);
    /// `[1, 0, 0]`: MiniGrid's `None`.
    pub const EMPTY: Cell = Cell::new(Object::Empty, Color::Red);
    /// `[2, 5, 0]`: a grey wall, MiniGrid's only wall.
    pub const WALL: Cell = Cell::new(Object::Wall, Color::Grey);
    /// `[8, 1, 0]`: the green goal.
    pub const GOAL: Cell = Cell::new(Object::Goal, Color::Green);
    /// `[9, 0, 0]`: lava.
    pub const LAVA: Cell = Cell::new(Object::Lava, Color::Red);

    /// A cell with state 0.
    pub const fn new(object: Object, color: Color) -> Cell {
        Cell {
            object,
            color,
            state: DoorState::Open,
        }
    }

    /// A door of the given colour and state.
    pub const fn door(color: Color, state: DoorState) -> Cell {
        Cell {
            object: Object::Door,
            color,
            state,
        }
    }

    /// MiniGrid's encoding `[object_idx, color_idx, state]`.
    pub fn encode(self) -> [u8; 3] {
        [self.object as u8, self.color as u8, self.state as u8]
    }

    /// Decodes `[object_idx, color_idx, state]`, rejecting out-of-range indices and states on
    /// objects that have none.
    pub fn decode(v: [u8; 3]) -> Result<Cell> {
        let object = Object::from_index(v[0])?;
        let color = Color::from_index(v[1])?;
        let state = DoorState::from_index(v[2])?;
        if object != Object::Door && state != DoorState::Open {
            return Err(Error::Encoding(format!(
                "state {} on a {} (only doors have a state)",
                v[2],
                object.name()
            )));
        }
        if object == Object::Agent {
            return Err(Error::Encoding(
                "object 10 (agent) cannot be in a grid".into(),
            ));
        }
        Ok(Cell {
            object,
            color,
            state,
        })
    }

    /// Whether the agent can stand on the cell (MiniGrid's `can_overlap`, with empty included).
    #[inline]
    pub fn can_overlap(self) -> bool {
        match self.object {
            Object::Empty | Object::Floor | Object::Goal | Object::Lava => true,
            Object::Door => self.state == DoorState::Open,
            _ => false,
        }
    }

    /// Whether the view sees past the cell (MiniGrid's `see_behind`): walls and doors that are
    /// not open are opaque, everything else is transparent.
    #[inline]
    pub fn see_behind(self) -> bool {
        match self.object {
            Object::Wall => false,
            Object::Door => self.state == DoorState::Open,
            _ => true,
        }
    }
}

impl Default for Cell {
    fn default() -> Self {
        Cell::EMPTY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decode_inverts_encode_for_every_valid_cell() {
        for o in 1..=9u8 {
            for c in 0..6u8 {
                for s in 0..3u8 {
                    let r = Cell::decode([o, c, s]);
                    if s == 0 || o == 4 {
                        assert_eq!(r.unwrap().encode(), [o, c, s]);
                    } else {
                        assert!(r.is_err());
                    }
                }
            }
        }
        assert!(Cell::decode([11, 0, 0]).is_err());
        assert!(Cell::decode([2, 6, 0]).is_err());
        assert!(Cell::decode([4, 0, 3]).is_err());
        assert!(Cell::decode([10, 0, 0]).is_err());
    }

    #[test]
    fn opacity_and_overlap_follow_minigrid() {
        assert!(!Cell::WALL.see_behind() && !Cell::WALL.can_overlap());
        let open = Cell::door(Color::Red, DoorState::Open);
        let closed = Cell::door(Color::Red, DoorState::Closed);
        let locked = Cell::door(Color::Red, DoorState::Locked);
        assert!(open.see_behind() && open.can_overlap());
        assert!(!closed.see_behind() && !closed.can_overlap());
        assert!(!locked.see_behind() && !locked.can_overlap());
        let key = Cell::new(Object::Key, Color::Yellow);
        assert!(key.see_behind() && !key.can_overlap() && key.object.can_pickup());
        assert!(Cell::GOAL.can_overlap() && Cell::LAVA.can_overlap());
    }
}
