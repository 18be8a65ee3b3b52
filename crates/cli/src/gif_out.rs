//! Animated GIFs of exploration episodes: one frame per low-level step (plus the first
//! observation), each showing the true map beside the observed map (see [`crate::map_render`])
//! over a status bar with the step count and the coverage.
//!
//! Frames are encoded as they arrive, so memory stays at one frame. A frame whose colours fit a
//! 255-entry palette (the usual case: tiles are few flat colours) is written exactly, its pixels
//! that did not change since the previous frame transparent (so the GIF stays small); otherwise
//! it is quantised with NeuQuant (`gif::Frame::from_rgb_speed`, speed 10) and written whole.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use fnav_mapping::{DecisionRecord, EpisodeObserver, Executor, Frontiers, StepRecord};
use fnav_world::render::TileRenderer;
use fnav_world::{Action, Pos};
use image::RgbImage;

use crate::map_render::{self, Overlay, Window};

/// Display time of a frame, in hundredths of a second.
pub const FRAME_DELAY: u16 = 12;
/// Palette index of pixels that did not change since the previous frame (transparent).
const UNCHANGED: u8 = 255;
/// The last frame is held this long (hundredths of a second) before the loop restarts.
pub const LAST_DELAY: u16 = 200;

/// A GIF being encoded into memory.
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    width: u16,
    height: u16,
    frames: usize,
    index: Vec<u8>,
    palette: Vec<u8>,
    lookup: HashMap<[u8; 3], u8>,
    previous: Option<RgbImage>,
    /// The last frame, held back so that its delay can be set when the GIF is finished.
    pending: Option<gif::Frame<'static>>,
}

impl GifWriter {
    /// A looping GIF of `width x height` frames.
    pub fn new(width: u32, height: u32) -> Result<GifWriter> {
        let (w, h) = (
            u16::try_from(width).context("GIF wider than 65535 px")?,
            u16::try_from(height).context("GIF taller than 65535 px")?,
        );
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[]).context("starting the GIF")?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .context("GIF repeat")?;
        Ok(GifWriter {
            encoder,
            width: w,
            height: h,
            frames: 0,
            index: Vec::new(),
            palette: Vec::new(),
            lookup: HashMap::new(),
            previous: None,
            pending: None,
        })
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds a frame (must have the GIF's size).
    pub fn push(&mut self, img: &RgbImage) -> Result<()> {
        if img.dimensions() != (self.width as u32, self.height as u32) {
            return Err(anyhow!(
                "GIF frame is {:?}, the GIF is {}x{}",
                img.dimensions(),
                self.width,
                self.height
            ));
        }
        let mut frame = match self.exact(img) {
            true => gif::Frame::from_palette_pixels(
                self.width,
                self.height,
                std::mem::take(&mut self.index),
                self.palette.clone(),
                self.previous.is_some().then_some(UNCHANGED),
            ),
            false => gif::Frame::from_rgb_speed(self.width, self.height, img.as_raw(), 10),
        };
        // Each frame is drawn over the previous one (its transparent pixels keep it).
        frame.dispose = gif::DisposalMethod::Keep;
        frame.delay = FRAME_DELAY;
        match &mut self.previous {
            Some(p) => p.clone_from(img),
            None => self.previous = Some(img.clone()),
        }
        if let Some(prev) = self.pending.replace(frame) {
            self.encoder
                .write_frame(&prev)
                .context("encoding a GIF frame")?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Builds an exact palette and index buffer when the image has at most 255 colours (index
    /// 255 is kept for "unchanged since the previous frame", drawn transparent over it).
    fn exact(&mut self, img: &RgbImage) -> bool {
        self.lookup.clear();
        self.palette.clear();
        self.index.clear();
        self.index.reserve(img.as_raw().len() / 3);
        let prev = self.previous.as_ref().map(|p| p.as_raw().as_slice());
        for (k, px) in img.as_raw().chunks_exact(3).enumerate() {
            if prev.is_some_and(|p| &p[k * 3..k * 3 + 3] == px) {
                self.index.push(UNCHANGED);
                continue;
            }
            let c = [px[0], px[1], px[2]];
            let n = self.lookup.len();
            let i = match self.lookup.get(&c) {
                Some(&i) => i,
                None if n < UNCHANGED as usize => {
                    self.lookup.insert(c, n as u8);
                    self.palette.extend_from_slice(&c);
                    n as u8
                }
                None => return false,
            };
            self.index.push(i);
        }
        // The palette must hold the transparent index.
        self.palette.resize(256 * 3, 0);
        true
    }

    /// Finishes the GIF and returns its bytes.
    pub fn finish(mut self) -> Result<Vec<u8>> {
        if let Some(mut last) = self.pending.take() {
            last.delay = LAST_DELAY;
            self.encoder
                .write_frame(&last)
                .context("encoding a GIF frame")?;
        }
        self.encoder.into_inner().context("finishing the GIF")
    }

    /// Finishes the GIF and writes it atomically to `path`; returns its size in bytes.
    pub fn save(self, path: &Path) -> Result<usize> {
        let bytes = self.finish()?;
        crate::util::write_atomic(path, &bytes).with_context(|| format!("{}", path.display()))?;
        Ok(bytes.len())
    }
}

/// An [`EpisodeObserver`] that renders every step of an episode into a [`GifWriter`].
pub struct EpisodeGif {
    renderer: TileRenderer,
    gif: Option<GifWriter>,
    /// Frame 0 (after the first observation), held until the first plan is known.
    first: Option<Executor>,
    frontiers: Frontiers,
    plan: Vec<Action>,
    plan_step: u32,
    /// Cells the agent drove through since a decision that came without a plan (local policy).
    trail: Vec<Pos>,
    driven: bool,
    target: Option<Pos>,
    error: Option<anyhow::Error>,
}

impl EpisodeGif {
    /// A recorder drawing `tile`-pixel tiles.
    pub fn new(tile: u32) -> EpisodeGif {
        EpisodeGif {
            renderer: TileRenderer::new(tile),
            gif: None,
            first: None,
            frontiers: Frontiers::new(),
            plan: Vec::new(),
            plan_step: 0,
            trail: Vec::new(),
            driven: false,
            target: None,
            error: None,
        }
    }

    /// The frame for the executor's current state.
    fn frame(&mut self, exec: &Executor) -> RgbImage {
        let map = exec.map();
        self.frontiers.detect(map);
        let done = (exec.steps() - self.plan_step) as usize;
        let plan = self.plan.get(done..).unwrap_or(&[]);
        let t = self.renderer.tile_size();
        let truth = map_render::true_map(&mut self.renderer, exec.env());
        let overlay = Overlay {
            frontiers: Some(&self.frontiers),
            target: self.target,
            plan,
            trail: &self.trail,
            agent: true,
        };
        let seen = map_render::observed_map(&mut self.renderer, map, Window::world(map), &overlay);
        let both = map_render::side_by_side(&[&truth, &seen], t / 2);
        map_render::with_status(&both, t, exec.steps(), exec.coverage().fraction())
    }

    fn emit(&mut self, exec: &Executor) {
        if self.error.is_some() {
            return;
        }
        let img = self.frame(exec);
        let res = match &mut self.gif {
            Some(g) => g.push(&img),
            None => GifWriter::new(img.width(), img.height()).and_then(|mut g| {
                let r = g.push(&img);
                self.gif = Some(g);
                r
            }),
        };
        if let Err(e) = res {
            self.error = Some(e);
        }
    }

    fn flush_first(&mut self) {
        if let Some(exec) = self.first.take() {
            self.emit(&exec);
        }
    }

    /// Writes the GIF to `path` atomically; returns `(frames, bytes)`.
    pub fn save(mut self, path: &Path) -> Result<(usize, usize)> {
        self.flush_first();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let gif = self.gif.take().context("the episode produced no frame")?;
        let frames = gif.frames();
        Ok((frames, gif.save(path)?))
    }
}

impl EpisodeObserver for EpisodeGif {
    fn on_reset(&mut self, exec: &Executor) {
        self.plan.clear();
        self.target = None;
        self.plan_step = 0;
        self.trail.clear();
        self.driven = false;
        // Cloning the executor once per episode keeps frame 0 until the first plan is known.
        self.first = Some(exec.clone());
    }

    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        self.plan.clear();
        self.plan.extend_from_slice(rec.plan);
        self.plan_step = rec.step;
        self.trail.clear();
        self.driven = rec.plan.is_empty();
        self.target = Some(rec.target);
        self.flush_first();
    }

    fn on_step(&mut self, exec: &Executor, rec: &StepRecord) {
        if self.driven && self.trail.last() != Some(&rec.agent.pos) {
            self.trail.push(rec.agent.pos);
        }
        self.flush_first();
        self.emit(exec);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a GIF, compositing each frame over the previous (disposal `Keep`), to RGB frames.
    fn decode(bytes: &[u8]) -> Vec<Vec<u8>> {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(bytes).unwrap();
        let (w, h) = (d.width() as usize, d.height() as usize);
        let mut canvas = vec![0u8; w * h * 3];
        let mut out = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!((f.left, f.top), (0, 0));
            for (k, px) in f.buffer.chunks_exact(4).enumerate() {
                if px[3] != 0 {
                    canvas[k * 3..k * 3 + 3].copy_from_slice(&px[..3]);
                }
            }
            out.push(canvas.clone());
        }
        out
    }

    #[test]
    fn frames_decode_to_what_was_pushed_exact_and_quantised() {
        let (w, h) = (37, 11);
        let mut imgs = Vec::new();
        // Few colours (exact palette, unchanged pixels transparent) ...
        for f in 0..3u8 {
            imgs.push(RgbImage::from_fn(w, h, |x, y| {
                image::Rgb([(x as u8 * 7) % 50, if y > 5 { f * 40 } else { 3 }, 9])
            }));
        }
        let mut g = GifWriter::new(w, h).unwrap();
        for img in &imgs {
            g.push(img).unwrap();
        }
        assert_eq!(g.frames(), 3);
        let frames = decode(&g.finish().unwrap());
        assert_eq!(frames.len(), 3);
        for (f, img) in frames.iter().zip(&imgs) {
            assert_eq!(f, img.as_raw());
        }
        // ... and many colours (NeuQuant, approximately).
        let many = RgbImage::from_fn(64, 64, |x, y| image::Rgb([x as u8 * 4, y as u8 * 4, 128]));
        let mut g = GifWriter::new(64, 64).unwrap();
        g.push(&many).unwrap();
        g.push(&imgs[0].clone()).unwrap_err();
        let frames = decode(&g.finish().unwrap());
        assert_eq!(frames.len(), 1);
        let err: u64 = frames[0]
            .iter()
            .zip(many.as_raw())
            .map(|(&a, &b)| (a as i64 - b as i64).unsigned_abs())
            .sum();
        assert!(
            err / (64 * 64 * 3) < 8,
            "mean error {}",
            err / (64 * 64 * 3)
        );
    }
}
