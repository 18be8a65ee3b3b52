//! Rust errors → Python exceptions, so that bad input never takes the interpreter down.
//!
//! Errors in what the caller passed (an id, a map, an action, a size) are `ValueError`s with
//! the world crate's message, which names the id, key, line or value; misuse of an env's life
//! cycle (step before reset, use after close) is a `RuntimeError`. The Python layer raises
//! gymnasium's own `ResetNeeded` / `ClosedEnvironmentError` before these are reached.

use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

/// A world error as a `ValueError` carrying its message.
pub fn to_py(e: fnav_world::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A life-cycle error (`what` says which call and why).
pub fn lifecycle(what: &str) -> PyErr {
    PyRuntimeError::new_err(what.to_string())
}

/// A `ValueError` with `msg`.
pub fn value(msg: String) -> PyErr {
    PyValueError::new_err(msg)
}
