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

pub use episode::EpisodeGif;
pub use writer::GifWriter;
