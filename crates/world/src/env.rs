//! The environment core: MiniGrid's step rules, reset through a [`Layout`]; the [`State`] it
//! holds is defined in [`crate::state`] and re-exported here.

use std::sync::Arc;

use crate::action::Action;
use crate::cell::{Cell, DoorState, Object};
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};
use crate::layout::Layout;
use crate::np_rng::NpRandom;
use crate::view::{self, CodeGrid, MAX_VIEW};

pub use crate::state::State;

/// What one [`Env::step`] returns, exactly MiniGrid's `(reward, terminated, truncated)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// `1 - 0.9 * step_count / max_steps` on reaching the goal, else 0.
    pub reward: f64,
    /// The goal or lava was entered.
    pub terminated: bool,
    /// `step_count >= max_steps` (independent of `terminated`).
    pub truncated: bool,
}

impl StepOutcome {
    /// Whether the episode ended (terminated or truncated).
    #[inline]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A MiniGrid environment: one layout, the agent, and MiniGrid's rules.
///
/// Stepping and observing allocate nothing; `reset` reuses the grid's storage.
#[derive(Clone, Debug)]
pub struct Env {
    layout: Arc<dyn Layout>,
    grid: Grid,
    agent_pos: Pos,
    agent_dir: Dir,
    carrying: Option<Cell>,
    step_count: u32,
    max_steps: u32,
    see_through_walls: bool,
    view_size: usize,
    scratch_cells: Vec<Cell>,
    mask: Vec<bool>,
    /// Mirror of `grid` for the view's fast gather; every grid write goes through `set_cell`.
    codes: CodeGrid,
}

impl Env {
    /// An environment for `layout` with the layout's `max_steps` and `see_through_walls` and a
    /// view of `view_size` (odd, 3..=31). Call [`Env::reset`] before stepping.
    pub fn new(layout: Arc<dyn Layout>, view_size: usize) -> Result<Env> {
        check_view_size(view_size)?;
        let (w, h) = layout.size();
        let max_steps = layout.max_steps();
        let see_through_walls = layout.see_through_walls();
        let mut env = Env {
            grid: Grid::new(w, h)?,
            layout,
            agent_pos: Pos::new(1, 1),
            agent_dir: Dir::Right,
            carrying: None,
            step_count: 0,
            max_steps,
            see_through_walls,
            view_size,
            scratch_cells: vec![Cell::EMPTY; view_size * view_size],
            mask: vec![false; view_size * view_size],
            codes: CodeGrid::default(),
        };
        env.codes.rebuild(&env.grid, view_size);
        Ok(env)
    }

    /// Overrides the truncation limit (MiniGrid's `max_steps` kwarg). Must be positive.
    pub fn set_max_steps(&mut self, max_steps: u32) -> Result<()> {
        if max_steps == 0 {
            return Err(Error::Env("max_steps must be at least 1".into()));
        }
        self.max_steps = max_steps;
        Ok(())
    }

    /// Overrides MiniGrid's `see_through_walls`.
    pub fn set_see_through_walls(&mut self, on: bool) {
        self.see_through_walls = on;
    }

    /// MiniGrid's `reset(seed=seed)`: a fresh layout drawn with numpy's
    /// `Generator(PCG64(SeedSequence(seed)))`, nothing carried, step count 0.
    pub fn reset(&mut self, seed: u64) {
        self.reset_with_rng(&mut NpRandom::from_seed(seed));
    }

    /// MiniGrid's `reset()` without a seed: a fresh layout drawn from `rng`, which the caller
    /// keeps between episodes, as MiniGrid keeps `np_random`. A gymnasium user who seeds only
    /// the first reset gets MiniGrid's later layouts too (the Python package relies on this).
    pub fn reset_with_rng(&mut self, rng: &mut NpRandom) {
        let (pos, dir) = self.layout.generate(rng, &mut self.grid);
        self.agent_pos = pos;
        self.agent_dir = dir;
        self.carrying = None;
        self.step_count = 0;
        self.codes.rebuild(&self.grid, self.view_size);
    }

    #[inline]
    fn set_cell(&mut self, p: Pos, c: Cell) {
        if self.grid.contains(p) {
            self.grid.set(p, c);
            self.codes.set(p, c);
        }
    }

    /// Replaces the whole state (e.g. from a MiniGrid trace or a map file), keeping the layout
    /// for later resets. Fails if the agent is outside the grid or on a cell it cannot occupy.
    pub fn set_state(&mut self, state: State) -> Result<()> {
        state.validate()?;
        self.grid = state.grid;
        self.agent_pos = state.agent_pos;
        self.agent_dir = state.agent_dir;
        self.carrying = state.carrying;
        self.step_count = state.step_count;
        self.max_steps = state.max_steps;
        self.see_through_walls = state.see_through_walls;
        self.codes.rebuild(&self.grid, self.view_size);
        Ok(())
    }

    /// An environment holding exactly `state`, whose resets restore that state (a fixed map).
    pub fn from_state(state: State, view_size: usize) -> Result<Env> {
        state.validate()?;
        let layout: Arc<dyn Layout> = Arc::new(crate::layout::FixedLayout::new(state.clone()));
        let mut env = Env::new(layout, view_size)?;
        env.set_state(state)?;
        Ok(env)
    }

    /// The current state (a copy).
    pub fn state(&self) -> State {
        State {
            grid: self.grid.clone(),
            agent_pos: self.agent_pos,
            agent_dir: self.agent_dir,
            carrying: self.carrying,
            step_count: self.step_count,
            max_steps: self.max_steps,
            see_through_walls: self.see_through_walls,
        }
    }

    /// The layout that resets draw from.
    pub fn layout(&self) -> &Arc<dyn Layout> {
        &self.layout
    }

    /// The grid (without the agent).
    #[inline]
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Agent position.
    #[inline]
    pub fn agent_pos(&self) -> Pos {
        self.agent_pos
    }

    /// Agent heading.
    #[inline]
    pub fn agent_dir(&self) -> Dir {
        self.agent_dir
    }

    /// Carried object.
    #[inline]
    pub fn carrying(&self) -> Option<Cell> {
        self.carrying
    }

    /// Steps taken in this episode.
    #[inline]
    pub fn step_count(&self) -> u32 {
        self.step_count
    }

    /// Truncation limit.
    #[inline]
    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }

    /// MiniGrid's `see_through_walls`.
    #[inline]
    pub fn see_through_walls(&self) -> bool {
        self.see_through_walls
    }

    /// Side of the square egocentric view.
    #[inline]
    pub fn view_size(&self) -> usize {
        self.view_size
    }

    /// The cell in front of the agent (MiniGrid's `front_pos`).
    #[inline]
    pub fn front_pos(&self) -> Pos {
        self.agent_pos + self.agent_dir.vec()
    }

    /// One MiniGrid step, with its exact rules (see the reference README): the step counts
    /// first, blocked moves cost a step, `done` is a no-op, truncation is independent of
    /// termination.
    pub fn step(&mut self, action: Action) -> StepOutcome {
        self.step_count += 1;
        let mut reward = 0.0;
        let mut terminated = false;
        let fwd = self.front_pos();
        let fwd_cell = self.grid.get(fwd);
        match action {
            Action::Left => self.agent_dir = self.agent_dir.left(),
            Action::Right => self.agent_dir = self.agent_dir.right(),
            Action::Forward => {
                if fwd_cell.can_overlap() {
                    self.agent_pos = fwd;
                }
                match fwd_cell.object {
                    Object::Goal => {
                        terminated = true;
                        reward = 1.0 - 0.9 * (self.step_count as f64 / self.max_steps as f64);
                    }
                    Object::Lava => terminated = true,
                    _ => {}
                }
            }
            Action::Pickup => {
                if fwd_cell.object.can_pickup() && self.carrying.is_none() {
                    self.carrying = Some(fwd_cell);
                    self.set_cell(fwd, Cell::EMPTY);
                }
            }
            Action::Drop => {
                if fwd_cell.object == Object::Empty
                    && self.grid.contains(fwd)
                    && let Some(c) = self.carrying.take()
                {
                    self.set_cell(fwd, c);
                }
            }
            Action::Toggle => match fwd_cell.object {
                Object::Door => {
                    let new_state = match fwd_cell.state {
                        DoorState::Locked => match self.carrying {
                            Some(k) if k.object == Object::Key && k.color == fwd_cell.color => {
                                DoorState::Open
                            }
                            _ => DoorState::Locked,
                        },
                        DoorState::Open => DoorState::Closed,
                        DoorState::Closed => DoorState::Open,
                    };
                    self.set_cell(fwd, Cell::door(fwd_cell.color, new_state));
                }
                // A box is replaced by its contents; our boxes are always empty.
                Object::Box => self.set_cell(fwd, Cell::EMPTY),
                _ => {}
            },
            Action::Done => {}
        }
        StepOutcome {
            reward,
            terminated,
            truncated: self.step_count >= self.max_steps,
        }
    }

    /// Writes MiniGrid's `obs["image"]` (`V * V * 3` bytes in `[i][j][c]` order) into `out`;
    /// the visibility mask of the same view is then available from [`Env::visibility`].
    ///
    /// # Panics
    /// If `out` is shorter than `V * V * 3`.
    #[inline]
    pub fn observe(&mut self, out: &mut [u8]) {
        view::write_observation(
            &self.grid,
            self.agent_pos,
            self.agent_dir,
            self.carrying,
            self.view_size,
            self.see_through_walls,
            out,
            &mut self.mask,
            &mut self.scratch_cells,
            &self.codes,
        );
    }

    /// The visibility mask (`[i * V + j]`) of the last [`Env::observe`].
    #[inline]
    pub fn visibility(&self) -> &[bool] {
        &self.mask
    }

    /// The observation as a fresh `[i][j] -> [o, c, s]` array (convenience for tests and tools).
    pub fn observation(&mut self) -> Vec<Vec<[u8; 3]>> {
        let v = self.view_size;
        let mut buf = vec![0u8; v * v * 3];
        self.observe(&mut buf);
        (0..v)
            .map(|i| {
                (0..v)
                    .map(|j| {
                        let k = (i * v + j) * 3;
                        [buf[k], buf[k + 1], buf[k + 2]]
                    })
                    .collect()
            })
            .collect()
    }
}

fn check_view_size(view_size: usize) -> Result<()> {
    if view_size.is_multiple_of(2) || !(3..=MAX_VIEW).contains(&view_size) {
        return Err(Error::Env(format!(
            "agent view size {view_size} must be odd and in 3..={MAX_VIEW}"
        )));
    }
    Ok(())
}
