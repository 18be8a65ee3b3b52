//! Pictures of exploration, shared by every command that draws an episode (`explore --gif`,
//! `demo`, `render --figure`, `eval local --gif`): the observed map with its frontiers, target
//! and plan beside the true map ([`map_render`]), the local policy's views and heatmaps, and
//! animated GIFs of whole episodes ([`gif`]). It depends on the world, mapping and tasks
//! layers only: an episode is recorded from any [`fnav_mapping::RunEpisode`] runner, classical
//! or learned.

#![warn(missing_docs)]

pub mod gif;
pub mod map_render;

use std::path::PathBuf;

/// What can go wrong drawing or writing a picture.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The GIF cannot be made (its size, its encoder, an episode with no frame).
    #[error("{0}")]
    Gif(String),
    /// Writing the file failed.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, Error>;
