//! MiniGrid-compatible gridworld: the first layer of frontier-nav.
//!
//! [`Env`] holds one environment and MiniGrid 3.2.0's rules cell for cell: the seven actions,
//! reward, termination and truncation, the egocentric view with MiniGrid's occlusion sweep
//! ([`view`]). [`layout`] generates grids exactly as MiniGrid does for the same seed (numpy's
//! SeedSequence + PCG64 in [`np_rng`]); beyond MiniGrid it generates procedural floorplans,
//! mazes and MultiRoom chains of any size under `FrontierNav-<Family>-<size>-v0` ids that take
//! parameters after a `:` ([`layout::registry`]). [`vec_env`] steps many envs in parallel into
//! caller-owned buffers. [`render`] draws MiniGrid-like RGB images, [`textmap`] reads plain-text
//! maps and [`trace`] replays MiniGrid's recorded episodes (the conformance check).
#![warn(missing_docs)]

pub mod action;
pub mod cell;
pub mod env;
pub mod error;
pub mod grid;
pub mod layout;
pub mod np_rng;
pub mod render;
pub mod state;
pub mod textmap;
pub mod trace;
pub mod vec_env;
pub mod view;

pub use action::Action;
pub use cell::{Cell, Color, DoorState, Object};
pub use env::{Env, StepOutcome};
pub use error::{Error, Result};
pub use grid::{Dir, Grid, Pos};
pub use layout::{Layout, make};
pub use state::State;
pub use vec_env::VecEnv;
