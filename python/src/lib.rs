//! Python bindings of frontier-nav's world: the native core of the `frontier_nav` package.
//!
//! The gymnasium classes live in Python (`python/frontier_nav/`); this module holds only what
//! must be fast or must not be duplicated: [`single::CoreEnv`] (one MiniGrid-compatible env,
//! with MiniGrid's seeding across resets) and [`vector::CoreVecEnv`] (N envs stepped in Rust
//! with the GIL released, into numpy arrays it owns), and [`explore::explore`] (the classical
//! explorers, as the CLI's `explore --json`). Every Rust error becomes a Python
//! exception ([`errors`]); nothing here panics on input from Python.
#![warn(missing_docs)]

mod errors;
mod expert;
mod explore;
mod layout;
mod single;
mod tasks;
mod vector;

use pyo3::prelude::*;

/// The MiniGrid 3.2.0 ids this package builds, in MiniGrid's registration order: the families
/// that `fnav-world` reproduces seed for seed (FourRooms, Empty, DoorKey, MultiRoom).
const MINIGRID_IDS: &[&str] = &[
    "MiniGrid-Empty-5x5-v0",
    "MiniGrid-Empty-Random-5x5-v0",
    "MiniGrid-Empty-6x6-v0",
    "MiniGrid-Empty-Random-6x6-v0",
    "MiniGrid-Empty-8x8-v0",
    "MiniGrid-Empty-16x16-v0",
    "MiniGrid-FourRooms-v0",
    "MiniGrid-DoorKey-5x5-v0",
    "MiniGrid-DoorKey-6x6-v0",
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-DoorKey-16x16-v0",
    "MiniGrid-MultiRoom-N2-S4-v0",
    "MiniGrid-MultiRoom-N4-S5-v0",
    "MiniGrid-MultiRoom-N4-S5-v1",
    "MiniGrid-MultiRoom-N6-v0",
];

/// The MiniGrid ids that MiniGrid 3.2.0 registers and this package reproduces exactly.
#[pyfunction]
fn minigrid_ids() -> Vec<&'static str> {
    MINIGRID_IDS.to_vec()
}

/// The documented procedural `FrontierNav-*` ids (any other size or `:key=value` set parses
/// too; see `frontier_nav.make`).
#[pyfunction]
fn frontiernav_ids() -> Vec<String> {
    fnav_world::layout::registered_ids()
}

/// The canonical id of a layout id (`FrontierNav-Floorplan-v0:width=80` names its size), or a
/// `ValueError` that says what is wrong with it.
#[pyfunction]
fn canonical_id(layout: &str) -> PyResult<String> {
    Ok(fnav_world::make(layout).map_err(errors::to_py)?.id())
}

/// The compiled core of `frontier_nav`.
#[pymodule]
fn _frontier_nav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<single::CoreEnv>()?;
    m.add_class::<vector::CoreVecEnv>()?;
    m.add_class::<tasks::CoreTask>()?;
    m.add_class::<tasks::CoreTaskVec>()?;
    m.add_function(wrap_pyfunction!(minigrid_ids, m)?)?;
    m.add_function(wrap_pyfunction!(frontiernav_ids, m)?)?;
    m.add_function(wrap_pyfunction!(canonical_id, m)?)?;
    m.add_function(wrap_pyfunction!(explore::explore, m)?)?;
    m.add_function(wrap_pyfunction!(expert::generate_expert, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
