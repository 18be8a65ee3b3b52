//! A 3x5 pixel font for the digits (and `%`) of status bars and GIF captions.

use image::RgbImage;

use super::fill;

/// 3x5 pixel digits (and `%`), one row of 3 bits per line, most significant bit left.
const GLYPHS: [[u8; 5]; 11] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
    [0b101, 0b001, 0b010, 0b100, 0b101],
];

/// Draws `text` (digits and `%` only; other characters leave a space) with `scale`-pixel dots;
/// returns the x after the text.
pub fn draw_text(img: &mut RgbImage, text: &str, x: u32, y: u32, scale: u32, c: [u8; 3]) -> u32 {
    let mut cx = x;
    for ch in text.chars() {
        let g = match ch {
            '0'..='9' => Some(GLYPHS[ch as usize - '0' as usize]),
            '%' => Some(GLYPHS[10]),
            _ => None,
        };
        if let Some(g) = g {
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        fill(
                            img,
                            cx + col * scale,
                            y + row as u32 * scale,
                            scale,
                            scale,
                            c,
                        );
                    }
                }
            }
        }
        cx += 4 * scale;
    }
    cx
}
