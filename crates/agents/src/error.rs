//! The crate's error type: the lower layers' errors, the agents' own, and context that names
//! the file or option a problem came from.
//!
//! [`Error::Context`] keeps the error it wraps as its `source`, so a binary that prints the
//! chain (`error: context: cause: ...`) shows where and what, as `anyhow` would.

use std::path::PathBuf;

/// Everything that can go wrong in an agent's job.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the learning stack (networks, PPO, checkpoints).
    #[error(transparent)]
    Learning(#[from] fnav_learning::Error),
    /// The burn-free acting layer's errors.
    #[error(transparent)]
    Infer(#[from] fnav_infer::Error),
    /// From the tasks layer (datasets, submaps, task configs).
    #[error(transparent)]
    Tasks(#[from] fnav_tasks::Error),
    /// From the mapping layer (explorer settings).
    #[error(transparent)]
    Mapping(#[from] fnav_mapping::Error),
    /// From the world layer (layouts, text maps).
    #[error(transparent)]
    World(#[from] fnav_world::Error),
    /// A configuration value is out of range or inconsistent with another one.
    #[error("invalid config: {0}")]
    Config(String),
    /// The environment and the policy disagree (observation size, action space, masks).
    #[error("environment/policy mismatch: {0}")]
    Mismatch(String),
    /// The environment reported an error while stepping or resetting.
    #[error("environment: {0}")]
    Env(String),
    /// A problem stated in full (an option, a run folder, a file's contents).
    #[error("{0}")]
    Msg(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// An I/O error whose file the context names.
    #[error(transparent)]
    StdIo(#[from] std::io::Error),
    /// A TOML file that does not parse as the config it should be.
    #[error(transparent)]
    TomlRead(#[from] toml::de::Error),
    /// A config that cannot be written as TOML.
    #[error(transparent)]
    TomlWrite(#[from] toml::ser::Error),
    /// What was being done when `source` went wrong (names the file or option).
    #[error("{context}")]
    Context {
        /// The file, option or step.
        context: String,
        /// The error it caused.
        #[source]
        source: Box<Error>,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Error {
        Error::Msg(e.to_string())
    }
}

/// `.context(..)` and `.with_context(..)` on results, as `anyhow` spells them.
pub trait ResultExt<T> {
    /// Wraps the error with `context`.
    fn context(self, context: impl std::fmt::Display) -> Result<T>;
    /// Wraps the error with the context `f` makes (only called on error).
    fn with_context<C: std::fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> ResultExt<T> for std::result::Result<T, E> {
    fn context(self, context: impl std::fmt::Display) -> Result<T> {
        self.map_err(|e| Error::Context {
            context: context.to_string(),
            source: Box::new(e.into()),
        })
    }

    fn with_context<C: std::fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| Error::Context {
            context: f().to_string(),
            source: Box::new(e.into()),
        })
    }
}

/// Returns early with an [`Error::Msg`] built like `format!`.
#[macro_export]
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::Error::Msg(format!($($arg)*)))
    };
}

/// An [`Error::Msg`] built like `format!`.
#[macro_export]
macro_rules! msg {
    ($($arg:tt)*) => {
        $crate::Error::Msg(format!($($arg)*))
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_keeps_the_cause_as_source() {
        let e: Result<()> = Err(Error::Config("gamma must be > 0".into()));
        let e = e.context("config run.toml").unwrap_err();
        assert_eq!(e.to_string(), "config run.toml");
        let cause = std::error::Error::source(&e).unwrap();
        assert_eq!(cause.to_string(), "invalid config: gamma must be > 0");
    }
}
