//! The world crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the world layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An integer encoding that MiniGrid does not define.
    #[error("invalid encoding: {0}")]
    Encoding(String),
    /// A state that cannot exist (agent outside the grid or on an opaque cell, bad size, ...).
    #[error("invalid state: {0}")]
    State(String),
    /// An unknown or malformed environment id or parameter.
    #[error("invalid environment: {0}")]
    Env(String),
    /// A map or trace file that cannot be parsed; names the file and, where known, the line.
    #[error("{}{}: {msg}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line, when the problem is on one line.
        line: Option<usize>,
        /// What is wrong.
        msg: String,
    },
    /// An I/O failure, with the file it concerns.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A rendering failure (image encoding).
    #[error("render: {0}")]
    Render(String),
}

/// `Result` with the world [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
