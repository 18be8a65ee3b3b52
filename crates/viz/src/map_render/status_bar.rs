//! The status bar under an exploration frame: step count and coverage.

use image::{Rgb, RgbImage};

use super::compose::BACKGROUND;
use super::{blit, draw_text, fill};

/// Height in pixels of the status bar [`with_status`] adds for tile size `tile`.
pub fn status_height(tile: u32) -> u32 {
    tile.max(12)
}

/// `img` with a status bar below: the step count (white digits) and the coverage as a bar
/// (green on grey) with its percentage.
pub fn with_status(img: &RgbImage, tile: u32, step: u32, coverage: f64) -> RgbImage {
    let bar_h = status_height(tile);
    let mut out = RgbImage::from_pixel(img.width(), img.height() + bar_h, Rgb(BACKGROUND));
    blit(&mut out, img, 0, 0);
    let scale = (bar_h / 7).max(1);
    let y0 = img.height();
    let ty = y0 + (bar_h - 5 * scale) / 2;
    let margin = tile / 2;
    let after = draw_text(
        &mut out,
        &format!("{step}"),
        margin,
        ty,
        scale,
        [255, 255, 255],
    );
    // The bar runs from a fixed column (room for 4 digits) to before the percentage.
    let bar_x = (margin + 4 * 4 * scale + margin).max(after + margin);
    let pct_w = 4 * 4 * scale + margin;
    let bar_w = out.width().saturating_sub(bar_x + pct_w);
    let (by, bh) = (y0 + bar_h / 4, bar_h / 2);
    fill(&mut out, bar_x, by, bar_w, bh, [90, 90, 90]);
    let filled = (bar_w as f64 * coverage.clamp(0.0, 1.0)).round() as u32;
    fill(&mut out, bar_x, by, filled, bh, [60, 200, 80]);
    let pct = (coverage * 100.0).floor() as u32;
    draw_text(
        &mut out,
        &format!("{pct}%"),
        bar_x + bar_w + margin / 2,
        ty,
        scale,
        [200, 255, 200],
    );
    out
}
