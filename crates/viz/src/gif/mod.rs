//! Animated GIFs of exploration episodes: one frame per low-level step (plus the first
//! observation), each showing the true map beside the observed map (see [`crate::map_render`])
//! over a status bar with the step count and the coverage.
//!
//! Frames are encoded as they arrive, so memory stays at one frame. A frame whose colours fit a
//! 255-entry palette (the usual case: tiles are few flat colours) is written exactly, its pixels
//! that did not change since the previous frame transparent (so the GIF stays small); otherwise
//! it is quantised with NeuQuant (`gif::Frame::from_rgb_speed`, speed 10) and written whole.

mod episode;
mod writer;

use std::path::Path;

use fnav_mapping::{EpisodeStats, RunEpisode};

pub use episode::EpisodeGif;
pub use writer::GifWriter;

use crate::Result;

/// Runs episode `seed` on `runner` (any explorer's) and renders it to a GIF at `path`;
/// returns `(stats, frames, bytes)`.
pub fn record_episode(
    runner: &mut dyn RunEpisode,
    seed: u64,
    tile: u32,
    path: &Path,
) -> Result<(EpisodeStats, usize, usize)> {
    let mut rec = EpisodeGif::new(tile);
    let mut stats = EpisodeStats::default();
    runner.run_with(seed, &mut stats, &mut rec);
    let (frames, bytes) = rec.save(path)?;
    Ok((stats, frames, bytes))
}
