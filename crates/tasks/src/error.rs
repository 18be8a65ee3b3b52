//! The tasks crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the tasks layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value outside its documented range (names the field).
    #[error("invalid config: {0}")]
    Config(String),
    /// A file that is not what its reader expects (bad NPY header, missing array, schema
    /// mismatch); names the file or array.
    #[error("bad data: {0}")]
    Format(String),
    /// An output directory that cannot be used (exists and is not empty, not a directory).
    #[error("output directory {}: {reason}", path.display())]
    OutDir {
        /// The directory.
        path: PathBuf,
        /// Why it cannot be used.
        reason: String,
    },
    /// An I/O failure, with the path it concerns.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A zip container failure, with the path it concerns.
    #[error("{}: {source}", path.display())]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The underlying error.
        source: zip::result::ZipError,
    },
    /// A manifest that does not parse, with the path.
    #[error("{}: {source}", path.display())]
    Json {
        /// The manifest.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// A failure in the mapping layer (unknown env id, bad explore config, ...).
    #[error(transparent)]
    Mapping(#[from] fnav_mapping::Error),
}

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An [`Error::Zip`] for `path`.
    pub fn zip(path: impl Into<PathBuf>, source: zip::result::ZipError) -> Error {
        Error::Zip {
            path: path.into(),
            source,
        }
    }
}

/// `Result` with the tasks [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
