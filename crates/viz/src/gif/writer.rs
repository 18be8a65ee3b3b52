//! [`GifWriter`]: frames encoded into a looping GIF as they arrive (see the module docs of
//! [`crate::gif`] for the palette and transparency rules).

use std::collections::HashMap;
use std::path::Path;

use image::RgbImage;

use crate::{Error, Result};

/// An encoder error, with what was being done.
fn gif_err(what: &str) -> impl FnOnce(gif::EncodingError) -> Error + '_ {
    move |e| Error::Gif(format!("{what}: {e}"))
}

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
            u16::try_from(width).map_err(|_| Error::Gif("GIF wider than 65535 px".into()))?,
            u16::try_from(height).map_err(|_| Error::Gif("GIF taller than 65535 px".into()))?,
        );
        let mut encoder =
            gif::Encoder::new(Vec::new(), w, h, &[]).map_err(gif_err("starting the GIF"))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_err("GIF repeat"))?;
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
            return Err(Error::Gif(format!(
                "GIF frame is {:?}, the GIF is {}x{}",
                img.dimensions(),
                self.width,
                self.height
            )));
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
                .map_err(gif_err("encoding a GIF frame"))?;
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
                .map_err(gif_err("encoding a GIF frame"))?;
        }
        self.encoder
            .into_inner()
            .map_err(|e| Error::Gif(format!("finishing the GIF: {e}")))
    }

    /// Finishes the GIF and writes it atomically to `path`; returns its size in bytes.
    pub fn save(self, path: &Path) -> Result<usize> {
        let bytes = self.finish()?;
        fnav_base::write_atomic(path, &bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(bytes.len())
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
