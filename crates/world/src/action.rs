//! The seven MiniGrid actions.

use crate::error::{Error, Result};

/// MiniGrid's `Actions` enum, same indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Action {
    /// 0: turn left.
    Left = 0,
    /// 1: turn right.
    Right = 1,
    /// 2: move forward.
    Forward = 2,
    /// 3: pick up the object in front.
    Pickup = 3,
    /// 4: drop the carried object in front.
    Drop = 4,
    /// 5: toggle (open/close/unlock) the object in front.
    Toggle = 5,
    /// 6: done (a no-op that does not end the episode).
    Done = 6,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 7] = [
        Action::Left,
        Action::Right,
        Action::Forward,
        Action::Pickup,
        Action::Drop,
        Action::Toggle,
        Action::Done,
    ];

    /// Decodes an action index.
    pub fn from_index(i: u32) -> Result<Action> {
        Action::ALL
            .get(i as usize)
            .copied()
            .ok_or_else(|| Error::Encoding(format!("action {i} is not in 0..=6")))
    }
}
