//! Putting pictures together: filled rectangles, copies, panels side by side.

use image::{Rgb, RgbImage};

/// Background between panels and behind the status bar.
pub(super) const BACKGROUND: [u8; 3] = [40, 40, 40];

/// Fills a rectangle (clipped to the image).
pub fn fill(img: &mut RgbImage, x: u32, y: u32, w: u32, h: u32, c: [u8; 3]) {
    for yy in y..(y + h).min(img.height()) {
        for xx in x..(x + w).min(img.width()) {
            img.put_pixel(xx, yy, Rgb(c));
        }
    }
}

/// Copies `src` into `dst` at `(x, y)` (clipped).
pub fn blit(dst: &mut RgbImage, src: &RgbImage, x: u32, y: u32) {
    for sy in 0..src.height().min(dst.height().saturating_sub(y)) {
        for sx in 0..src.width().min(dst.width().saturating_sub(x)) {
            dst.put_pixel(x + sx, y + sy, *src.get_pixel(sx, sy));
        }
    }
}

/// Fills the `tile`-pixel square of cell `(x, y)` (clipped to the image).
pub fn fill_cell(img: &mut RgbImage, x: u32, y: u32, tile: u32, c: [u8; 3]) {
    fill(img, x * tile, y * tile, tile, tile, c);
}

/// Panels side by side with a `gap`-pixel background margin around and between them.
pub fn side_by_side(panels: &[&RgbImage], gap: u32) -> RgbImage {
    let w = panels.iter().map(|p| p.width()).sum::<u32>() + gap * (panels.len() as u32 + 1);
    let h = panels.iter().map(|p| p.height()).max().unwrap_or(0) + 2 * gap;
    let mut img = RgbImage::from_pixel(w, h, Rgb(BACKGROUND));
    let mut x = gap;
    for p in panels {
        blit(&mut img, p, x, gap);
        x += p.width() + gap;
    }
    img
}
