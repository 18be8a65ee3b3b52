//! A pose: a cell and a heading, the state space of the pose planner.
//!
//! Turning costs an action in MiniGrid, so planning over cells alone undercounts; every planner
//! that returns actions works on poses.

use fnav_world::{Dir, Pos};

/// A cell position and a heading (canvas or world coordinates, as the caller's map is).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Pose {
    /// Cell.
    pub pos: Pos,
    /// Heading.
    pub dir: Dir,
}

impl Pose {
    /// A pose.
    pub const fn new(pos: Pos, dir: Dir) -> Pose {
        Pose { pos, dir }
    }

    /// The cell in front.
    #[inline]
    pub fn front(self) -> Pos {
        self.pos + self.dir.vec()
    }
}
