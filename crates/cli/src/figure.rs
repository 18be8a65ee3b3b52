//! Charts drawn with plotters into an image: every PNG chart of the CLI (`plot explore`, `plot
//! run`, figures 6 and 9 of `eval global --plots`) starts as a white page of a given size and
//! ends as an RGB image, usually saved as PNG.

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The page a chart draws on.
pub type Page<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A plotters error as an error of this binary.
pub fn perr(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("plotters: {e}")
}

/// A `w x h` chart: `draw` gets the white page; the drawn page comes back as an image.
pub fn draw(w: u32, h: u32, draw: impl FnOnce(&Page<'_>) -> Result<()>) -> Result<image::RgbImage> {
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        draw(&root)?;
        root.present().map_err(perr)?;
    }
    image::RgbImage::from_raw(w, h, buf).context("plot buffer size")
}

/// A `w x h` chart (see [`draw`]) saved as PNG at `path`; errors name the file.
pub fn save(
    path: &Path,
    w: u32,
    h: u32,
    chart: impl FnOnce(&Page<'_>) -> Result<()>,
) -> Result<()> {
    let img = draw(w, h, chart)?;
    fnav_world::render::save_png(&img, path).with_context(|| format!("writing {}", path.display()))
}
