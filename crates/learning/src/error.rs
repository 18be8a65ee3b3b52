//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the learning stack, with enough context to act on it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range or inconsistent with another one.
    #[error("invalid config: {0}")]
    Config(String),
    /// The environment and the policy disagree (observation size, action space, masks).
    #[error("environment/policy mismatch: {0}")]
    Mismatch(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file that could not be read or written.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A checkpoint file exists but cannot be used (corrupt, truncated, wrong network shape).
    #[error("checkpoint {}: {problem}", path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// Writing a metrics line failed.
    #[error("metrics {}: {problem}", path.display())]
    Metrics {
        /// The metrics file.
        path: PathBuf,
        /// What went wrong.
        problem: String,
    },
    /// Training produced non-finite losses or weights (too large a learning rate or gradient
    /// norm); nothing of that update is kept.
    #[error("training diverged: {0}")]
    Diverged(String),
    /// The environment reported an error while stepping or resetting.
    #[error("environment: {0}")]
    Env(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
