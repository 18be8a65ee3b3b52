//! A complete environment state: what MiniGrid traces record and map files describe.
//!
//! Its own module so that both the env core ([`crate::env`]) and the layouts ([`crate::layout`],
//! whose [`crate::layout::FixedLayout`] restores one) can use it without depending on each other.

use crate::cell::Cell;
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};

/// A complete environment state, as recorded in MiniGrid traces; see [`crate::Env::from_state`].
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// The grid (without the agent).
    pub grid: Grid,
    /// Agent position.
    pub agent_pos: Pos,
    /// Agent heading.
    pub agent_dir: Dir,
    /// Carried object, if any.
    pub carrying: Option<Cell>,
    /// Steps taken so far in the episode.
    pub step_count: u32,
    /// Truncation limit.
    pub max_steps: u32,
    /// MiniGrid's `see_through_walls`.
    pub see_through_walls: bool,
}

impl State {
    /// Checks that an env can hold this state: the agent inside the grid on a cell it can
    /// occupy, carrying only what can be picked up, and a positive `max_steps`.
    pub(crate) fn validate(&self) -> Result<()> {
        if !self.grid.contains(self.agent_pos) {
            return Err(Error::State(format!(
                "agent position ({}, {}) is outside the {}x{} grid",
                self.agent_pos.x,
                self.agent_pos.y,
                self.grid.width(),
                self.grid.height()
            )));
        }
        let c = self.grid.get(self.agent_pos);
        if !c.can_overlap() {
            return Err(Error::State(format!(
                "agent at ({}, {}) stands on a {} the agent cannot occupy",
                self.agent_pos.x,
                self.agent_pos.y,
                c.object.name()
            )));
        }
        if let Some(c) = self.carrying
            && !c.object.can_pickup()
        {
            return Err(Error::State(format!("cannot carry a {}", c.object.name())));
        }
        if self.max_steps == 0 {
            return Err(Error::State("max_steps must be at least 1".into()));
        }
        Ok(())
    }
}
