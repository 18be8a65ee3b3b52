//! The mapping crate's error type.

/// Everything that can go wrong in the mapping layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value outside its documented range (names the field).
    #[error("invalid config: {0}")]
    Config(String),
    /// A buffer or grid whose size does not match what the call needs.
    #[error("size mismatch: {0}")]
    Size(String),
    /// A start from which only the agent's own cell is reachable: nothing to explore (every
    /// episode would count as covered in 0 steps).
    #[error(
        "nothing is reachable from the agent's start (layout seed {seed}): only its own cell, so \
         there is nothing to explore"
    )]
    NothingToExplore {
        /// The layout seed checked.
        seed: u64,
    },
    /// A failure in the world layer (unknown env id, bad state, ...).
    #[error(transparent)]
    World(#[from] fnav_world::Error),
}

/// `Result` with the mapping [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
