//! Building an [`Env`] from what Python passes: a layout id or a text map, plus MiniGrid's
//! constructor kwargs (`max_steps`, `agent_view_size`, `see_through_walls`).

use std::path::Path;

use fnav_world::action::Action;
use fnav_world::{Env, textmap};
use pyo3::PyResult;

use crate::errors;

/// What an env is made from; exactly one of `layout` and `text` is set.
pub struct Spec<'a> {
    /// A registered id (`MiniGrid-FourRooms-v0`, `FrontierNav-Maze-31x31-v0:braid=0.2`).
    pub layout: Option<&'a str>,
    /// A text map in `fnav_world::textmap`'s format.
    pub text: Option<&'a str>,
    /// Truncation limit; `None` keeps the layout's (MiniGrid's default for the id).
    pub max_steps: Option<u32>,
    /// Side of the egocentric view (odd, 3..=31; MiniGrid's default 7).
    pub agent_view_size: usize,
    /// `None` keeps the layout's (MiniGrid's default for the id).
    pub see_through_walls: Option<bool>,
}

impl Spec<'_> {
    /// A fresh env, not reset yet. Errors (unknown id, bad map text, bad sizes) are
    /// `ValueError`s naming what is wrong.
    pub fn build(&self) -> PyResult<Env> {
        let mut env = match (self.layout, self.text) {
            (Some(id), None) => {
                let layout = fnav_world::make(id).map_err(errors::to_py)?;
                Env::new(layout, self.agent_view_size).map_err(errors::to_py)?
            }
            (None, Some(text)) => {
                let state = textmap::parse(text, Path::new("<text map>")).map_err(errors::to_py)?;
                Env::from_state(state, self.agent_view_size).map_err(errors::to_py)?
            }
            _ => {
                return Err(errors::value(
                    "give exactly one of a layout id and a text map".into(),
                ));
            }
        };
        if let Some(m) = self.max_steps {
            env.set_max_steps(m).map_err(errors::to_py)?;
        }
        if let Some(s) = self.see_through_walls {
            env.set_see_through_walls(s);
        }
        Ok(env)
    }
}

/// MiniGrid's action index as an [`Action`], or a `ValueError` naming the value.
#[inline]
pub fn action(a: i64) -> PyResult<Action> {
    if !(0..Action::ALL.len() as i64).contains(&a) {
        return Err(errors::value(format!(
            "action {a} is not a MiniGrid action (0..=6: left, right, forward, pickup, drop, \
             toggle, done)"
        )));
    }
    Ok(Action::ALL[a as usize])
}
