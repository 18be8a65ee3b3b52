//! The seven MiniGrid actions.

use crate::cell::minigrid_enum;

minigrid_enum! {
    /// MiniGrid's `Actions` enum, same indices.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Action (u32, "action") {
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
}

impl Action {
    /// A wandering action from 64 random bits (tests and demos of map updates): forward half
    /// the time, toggle a quarter (doors open and close), a turn the rest.
    pub fn wander(bits: u64) -> Action {
        match bits % 8 {
            0 => Action::Left,
            1 => Action::Right,
            2 | 3 => Action::Toggle,
            _ => Action::Forward,
        }
    }
}
