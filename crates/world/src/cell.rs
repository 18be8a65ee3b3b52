//! Cells and objects with MiniGrid's integer encodings.
//!
//! Every enum here carries MiniGrid 3.2.0's own index as its discriminant, so encoding a cell is a
//! cast and decoding is a checked table lookup. The values are checked against the tables that
//! MiniGrid itself wrote into the reference traces (`tests/conformance.rs`).

use crate::error::{Error, Result};

/// Declares one of MiniGrid's integer encodings as a `repr(u8)` enum from one table of rows
/// `Variant = index` (optionally `=> "name"`, MiniGrid's key for it): the discriminants are
/// MiniGrid's indices, `ALL` lists every value in index order (checked when compiling), and
/// `from_index` is the checked decode, whose error names `$what` and the valid range. With
/// names, `name()` returns them.
macro_rules! minigrid_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($index:ty, $what:literal) {
            $($(#[$vmeta:meta])* $variant:ident = $value:literal => $label:literal,)+
        }
    ) => {
        $crate::cell::minigrid_enum! {
            $(#[$meta])*
            $vis enum $name ($index, $what) {
                $($(#[$vmeta])* $variant = $value,)+
            }
        }

        impl $name {
            /// MiniGrid's name for the value (its key in MiniGrid's `*_TO_IDX` table).
            pub fn name(self) -> &'static str {
                [$($label),+][self as usize]
            }
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($index:ty, $what:literal) {
            $($(#[$vmeta:meta])* $variant:ident = $value:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[repr(u8)]
        $vis enum $name {
            $($(#[$vmeta])* $variant = $value,)+
        }

        impl $name {
            /// Every value in index order.
            pub const ALL: [$name; [$($name::$variant),+].len()] = [$($name::$variant),+];

            /// Decodes MiniGrid's index (an error names the valid range).
            pub fn from_index(i: $index) -> $crate::error::Result<Self> {
                Self::ALL.get(i as usize).copied().ok_or_else(|| {
                    $crate::error::Error::Encoding(format!(
                        concat!($what, " {} is not in 0..={}"),
                        i,
                        Self::ALL.len() - 1
                    ))
                })
            }
        }

        // `ALL[k]` has index `k`, so decoding and naming may index by the discriminant.
        const _: () = {
            let mut k = 0;
            while k < $name::ALL.len() {
                assert!($name::ALL[k] as usize == k, "rows out of index order");
                k += 1;
            }
        };
    };
}
pub(crate) use minigrid_enum;

minigrid_enum! {
    /// Object type, with MiniGrid's `OBJECT_TO_IDX` values.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum Object (u8, "object index") {
        /// Never observed (only in observations and observed maps).
        Unseen = 0 => "unseen",
        /// Empty cell (MiniGrid's `None`).
        Empty = 1 => "empty",
        /// Wall: opaque, blocks movement.
        Wall = 2 => "wall",
        /// Floor tile: walkable, coloured.
        Floor = 3 => "floor",
        /// Door: open, closed or locked (see [`DoorState`]).
        Door = 4 => "door",
        /// Key: can be picked up, unlocks the door of its colour.
        Key = 5 => "key",
        /// Ball: can be picked up, blocks movement.
        Ball = 6 => "ball",
        /// Box: can be picked up, blocks movement; toggling replaces it with its (empty) contents.
        Box = 7 => "box",
        /// Goal: walkable, ends the MiniGrid task with a reward.
        Goal = 8 => "goal",
        /// Lava: walkable, ends the MiniGrid task with no reward.
        Lava = 9 => "lava",
        /// The agent (MiniGrid has the index; it never appears in a grid or an observation).
        Agent = 10 => "agent",
    }
}

minigrid_enum! {
    /// Colour, with MiniGrid's `COLOR_TO_IDX` values.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum Color (u8, "colour index") {
        /// `red` = 0
        Red = 0 => "red",
        /// `green` = 1
        Green = 1 => "green",
        /// `blue` = 2
        Blue = 2 => "blue",
        /// `purple` = 3
        Purple = 3 => "purple",
        /// `yellow` = 4
        Yellow = 4 => "yellow",
        /// `grey` = 5
        Grey = 5 => "grey",
    }
}

minigrid_enum! {
    /// Door state, with MiniGrid's `STATE_TO_IDX` values. Non-door cells always encode state 0.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum DoorState (u8, "state index") {
        /// `open` = 0 (also the state of every non-door cell)
        Open = 0 => "open",
        /// `closed` = 1
        Closed = 1 => "closed",
        /// `locked` = 2
        Locked = 2 => "locked",
    }
}

impl Object {
    /// Whether the object can be picked up (key, ball, box).
    pub fn can_pickup(self) -> bool {
        matches!(self, Object::Key | Object::Ball | Object::Box)
    }
}

impl Color {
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

    /// `ALL`, `from_index` and `name` agree with the discriminants, and a bad index names the
    /// valid range.
    #[test]
    fn encoding_tables_round_trip() {
        for (k, o) in Object::ALL.into_iter().enumerate() {
            assert_eq!((o as usize, Object::from_index(k as u8).unwrap()), (k, o));
        }
        for (k, c) in Color::ALL.into_iter().enumerate() {
            assert_eq!((c as usize, Color::from_index(k as u8).unwrap()), (k, c));
        }
        for (k, s) in DoorState::ALL.into_iter().enumerate() {
            assert_eq!(
                (s as usize, DoorState::from_index(k as u8).unwrap()),
                (k, s)
            );
        }
        assert_eq!(
            (
                Object::Box.name(),
                Color::Purple.name(),
                DoorState::Locked.name()
            ),
            ("box", "purple", "locked")
        );
        let err = |r: Result<Object>| r.unwrap_err().to_string();
        assert!(err(Object::from_index(11)).contains("object index 11 is not in 0..=10"));
        let err = Color::from_index(6).unwrap_err().to_string();
        assert!(err.contains("colour index 6 is not in 0..=5"), "{err}");
        let err = DoorState::from_index(3).unwrap_err().to_string();
        assert!(err.contains("state index 3 is not in 0..=2"), "{err}");
        let err = crate::Action::from_index(7).unwrap_err().to_string();
        assert!(err.contains("action 7 is not in 0..=6"), "{err}");
        let err = crate::Dir::from_index(4).unwrap_err().to_string();
        assert!(err.contains("direction 4 is not in 0..=3"), "{err}");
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
