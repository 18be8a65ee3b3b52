//! MiniGrid-like RGB rendering: the full grid (with the agent's view highlighted) and the agent's
//! egocentric view, tile by tile with MiniGrid's shapes and colours, supersampled 3x like
//! MiniGrid's `render_tile`.
//!
//! Sizes are bounded before anything is allocated: a tile is [`MIN_TILE`] to [`MAX_TILE`]
//! pixels ([`TileRenderer::try_new`]) and an image at most [`MAX_IMAGE_PIXELS`] pixels
//! (8192 x 8192, 192 MiB of RGB; [`image_size`]), so the `try_render_*` functions return an
//! error naming the size instead of aborting or exhausting memory. [`save_png`] writes PNG only
//! and refuses another extension.

use std::collections::HashMap;
use std::path::Path;

use image::{Rgb, RgbImage};

use crate::cell::{Cell, Color, DoorState, Object};
use crate::env::Env;
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};
use crate::view;

/// MiniGrid's default tile size in pixels.
pub const TILE: u32 = 32;
/// The smallest tile [`TileRenderer::try_new`] accepts, in pixels (smaller shows no shapes).
pub const MIN_TILE: u32 = 4;
/// The largest tile [`TileRenderer::try_new`] accepts, in pixels (one tile is `tile^2 * 3`
/// bytes and `9 * tile^2` samples to draw).
pub const MAX_TILE: u32 = 1024;
/// The most pixels an image may have (8192 x 8192: 192 MiB of RGB), checked by [`image_size`]
/// before the image is allocated. A 1024 x 1024 map fits at tile 8, not at MiniGrid's 32.
pub const MAX_IMAGE_PIXELS: u64 = 8192 * 8192;

/// The pixel size of an image of `cols x rows` tiles of `tile` pixels, or an error naming the
/// size when it is empty or over [`MAX_IMAGE_PIXELS`] (computed without overflow).
pub fn image_size(cols: usize, rows: usize, tile: u32) -> Result<(u32, u32)> {
    let (w, h) = (cols as u64 * tile as u64, rows as u64 * tile as u64);
    let pixels = w.saturating_mul(h);
    if pixels == 0 {
        return Err(Error::Render(format!(
            "an image of {w}x{h} pixels ({cols}x{rows} tiles of {tile} px) is empty"
        )));
    }
    if pixels > MAX_IMAGE_PIXELS {
        return Err(Error::Render(format!(
            "an image of {w}x{h} pixels ({cols}x{rows} tiles of {tile} px, {} MiB of RGB) is over \
             the maximum of {MAX_IMAGE_PIXELS} pixels (8192x8192); use a smaller tile",
            pixels.saturating_mul(3) >> 20
        )));
    }
    Ok((w as u32, h as u32))
}
const SUBDIVS: u32 = 3;

type Shape = Box<dyn Fn(f32, f32) -> bool>;

fn rect(x0: f32, x1: f32, y0: f32, y1: f32) -> Shape {
    Box::new(move |x, y| x >= x0 && x <= x1 && y >= y0 && y <= y1)
}

fn circle(cx: f32, cy: f32, r: f32) -> Shape {
    Box::new(move |x, y| (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r)
}

fn line(x0: f32, y0: f32, x1: f32, y1: f32, r: f32) -> Shape {
    Box::new(move |x, y| {
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len = (dx * dx + dy * dy).sqrt();
        let (ux, uy) = (dx / len, dy / len);
        let t = ((x - x0) * ux + (y - y0) * uy).clamp(0.0, len);
        let (px, py) = (x0 + t * ux, y0 + t * uy);
        (x - px) * (x - px) + (y - py) * (y - py) <= r * r
    })
}

fn triangle(a: (f32, f32), b: (f32, f32), c: (f32, f32)) -> Shape {
    Box::new(move |x, y| {
        let s = |p: (f32, f32), q: (f32, f32)| (x - q.0) * (p.1 - q.1) - (p.0 - q.0) * (y - q.1);
        let (d1, d2, d3) = (s(a, b), s(b, c), s(c, a));
        let neg = d1 < 0.0 || d2 < 0.0 || d3 < 0.0;
        let pos = d1 > 0.0 || d2 > 0.0 || d3 > 0.0;
        !(neg && pos)
    })
}

fn rotate(shape: Shape, theta: f32) -> Shape {
    Box::new(move |x, y| {
        let (dx, dy) = (x - 0.5, y - 0.5);
        let (c, s) = (theta.cos(), theta.sin());
        // Rotating the point by -theta rotates the shape by +theta.
        shape(0.5 + dx * c + dy * s, 0.5 - dx * s + dy * c)
    })
}

fn scale(c: [u8; 3], f: f32) -> [u8; 3] {
    [
        (c[0] as f32 * f) as u8,
        (c[1] as f32 * f) as u8,
        (c[2] as f32 * f) as u8,
    ]
}

/// The shapes MiniGrid draws for a cell, in order (later ones paint over earlier ones).
fn cell_shapes(cell: Cell) -> Vec<(Shape, [u8; 3])> {
    let c = cell.color.rgb();
    let black = [0, 0, 0];
    match cell.object {
        Object::Unseen | Object::Empty | Object::Agent => vec![],
        Object::Wall => vec![(rect(0.0, 1.0, 0.0, 1.0), c)],
        Object::Floor => vec![(rect(0.031, 1.0, 0.031, 1.0), scale(c, 0.5))],
        Object::Goal => vec![(rect(0.0, 1.0, 0.0, 1.0), c)],
        Object::Lava => {
            let orange = [255, 128, 0];
            let mut v = vec![(rect(0.0, 1.0, 0.0, 1.0), orange)];
            for i in 0..3 {
                let (lo, hi) = (0.3 + 0.2 * i as f32, 0.4 + 0.2 * i as f32);
                v.push((line(0.1, lo, 0.3, hi, 0.03), black));
                v.push((line(0.3, hi, 0.5, lo, 0.03), black));
                v.push((line(0.5, lo, 0.7, hi, 0.03), black));
                v.push((line(0.7, hi, 0.9, lo, 0.03), black));
            }
            v
        }
        Object::Door => match cell.state {
            DoorState::Open => vec![
                (rect(0.88, 1.0, 0.0, 1.0), c),
                (rect(0.92, 0.96, 0.04, 0.96), black),
            ],
            DoorState::Locked => vec![
                (rect(0.0, 1.0, 0.0, 1.0), c),
                (rect(0.06, 0.94, 0.06, 0.94), scale(c, 0.45)),
                (rect(0.52, 0.75, 0.50, 0.56), c),
            ],
            DoorState::Closed => vec![
                (rect(0.0, 1.0, 0.0, 1.0), c),
                (rect(0.04, 0.96, 0.04, 0.96), black),
                (rect(0.08, 0.92, 0.08, 0.92), c),
                (rect(0.12, 0.88, 0.12, 0.88), black),
                (circle(0.75, 0.5, 0.08), c),
            ],
        },
        Object::Key => vec![
            (rect(0.50, 0.63, 0.31, 0.88), c),
            (rect(0.38, 0.50, 0.59, 0.66), c),
            (rect(0.38, 0.50, 0.81, 0.88), c),
            (circle(0.56, 0.28, 0.190), c),
            (circle(0.56, 0.28, 0.064), black),
        ],
        Object::Ball => vec![(circle(0.5, 0.5, 0.31), c)],
        Object::Box => vec![
            (rect(0.12, 0.88, 0.12, 0.88), c),
            (rect(0.18, 0.82, 0.18, 0.82), black),
            (rect(0.16, 0.84, 0.47, 0.53), c),
        ],
    }
}

/// Key of a cached tile: cell encoding, agent heading on it, tint.
type TileKey = ([u8; 3], Option<u8>, Option<([u8; 3], u8)>);

/// Renders tiles, caching each distinct one (MiniGrid does the same), so whole-episode GIFs stay
/// cheap.
pub struct TileRenderer {
    tile: u32,
    cache: HashMap<TileKey, Vec<u8>>,
}

impl TileRenderer {
    /// A renderer for `tile`-pixel tiles, clamped to [`MIN_TILE`]..=[`MAX_TILE`] (for a size the
    /// caller chose; a size from a user goes through [`TileRenderer::try_new`]).
    pub fn new(tile: u32) -> TileRenderer {
        TileRenderer {
            tile: tile.clamp(MIN_TILE, MAX_TILE),
            cache: HashMap::new(),
        }
    }

    /// A renderer for `tile`-pixel tiles, or an error naming the size when it is outside
    /// [`MIN_TILE`]..=[`MAX_TILE`] (`0` included).
    pub fn try_new(tile: u32) -> Result<TileRenderer> {
        if !(MIN_TILE..=MAX_TILE).contains(&tile) {
            return Err(Error::Render(format!(
                "tile size {tile} px is out of range ({MIN_TILE} to {MAX_TILE} px)"
            )));
        }
        Ok(TileRenderer::new(tile))
    }

    /// Tile size in pixels.
    pub fn tile_size(&self) -> u32 {
        self.tile
    }

    /// The RGB pixels (`tile * tile * 3`, row-major) of one cell, with the agent drawn on it if
    /// `agent` is given and blended towards `tint` (colour, alpha in 0..=255) if given.
    /// `Unseen` cells are black; MiniGrid's view highlight is `tint = white, 76`.
    pub fn tile(&mut self, cell: Cell, agent: Option<Dir>, tint: Option<([u8; 3], u8)>) -> &[u8] {
        let key = (cell.encode(), agent.map(|d| d as u8), tint);
        let t = self.tile;
        self.cache.entry(key).or_insert_with(|| {
            let mut shapes = vec![
                (rect(0.0, 0.031, 0.0, 1.0), [100, 100, 100]),
                (rect(0.0, 1.0, 0.0, 0.031), [100, 100, 100]),
            ];
            shapes.extend(cell_shapes(cell));
            if let Some(d) = agent {
                let tri = triangle((0.12, 0.19), (0.87, 0.50), (0.12, 0.81));
                shapes.push((
                    rotate(tri, 0.5 * std::f32::consts::PI * d as u8 as f32),
                    Color::Red.rgb(),
                ));
            }
            let n = t * SUBDIVS;
            let mut out = vec![0u8; (t * t * 3) as usize];
            let mut acc = vec![0u32; (t * t * 3) as usize];
            for y in 0..n {
                for x in 0..n {
                    let (xf, yf) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                    let mut px = [0u8; 3];
                    for (s, c) in &shapes {
                        if s(xf, yf) {
                            px = *c;
                        }
                    }
                    let k = (((y / SUBDIVS) * t + x / SUBDIVS) * 3) as usize;
                    for ch in 0..3 {
                        acc[k + ch] += px[ch] as u32;
                    }
                }
            }
            let div = SUBDIVS * SUBDIVS;
            for (o, a) in out.iter_mut().zip(&acc) {
                *o = (*a / div) as u8;
            }
            if let Some((c, alpha)) = tint {
                let a = alpha as f32 / 255.0;
                for (k, o) in out.iter_mut().enumerate() {
                    let v = *o as f32 + a * (c[k % 3] as f32 - *o as f32);
                    *o = v.clamp(0.0, 255.0) as u8;
                }
            }
            out
        })
    }

    /// Copies one tile into `img` at tile coordinates `(tx, ty)`.
    pub fn draw(
        &mut self,
        img: &mut RgbImage,
        tx: u32,
        ty: u32,
        cell: Cell,
        agent: Option<Dir>,
        tint: Option<([u8; 3], u8)>,
    ) {
        let t = self.tile;
        let px = self.tile(cell, agent, tint).to_vec();
        for y in 0..t {
            for x in 0..t {
                let k = ((y * t + x) * 3) as usize;
                img.put_pixel(tx * t + x, ty * t + y, Rgb([px[k], px[k + 1], px[k + 2]]));
            }
        }
    }
}

/// MiniGrid's view highlight: blend 30% towards white.
pub const HIGHLIGHT: ([u8; 3], u8) = ([255, 255, 255], 76);

/// Renders a grid with an optional agent and a per-cell highlight (`[y * W + x]`).
///
/// The size is not checked: [`try_render_grid`] is the same with [`image_size`]'s bound.
pub fn render_grid(
    r: &mut TileRenderer,
    grid: &Grid,
    agent: Option<(Pos, Dir)>,
    highlight: Option<&[bool]>,
) -> RgbImage {
    let t = r.tile_size();
    let (w, h) = (grid.width() as u32, grid.height() as u32);
    draw_grid(r, RgbImage::new(w * t, h * t), grid, agent, highlight)
}

/// [`render_grid`] after checking the image size with [`image_size`]: an error naming the size
/// instead of a huge allocation.
pub fn try_render_grid(
    r: &mut TileRenderer,
    grid: &Grid,
    agent: Option<(Pos, Dir)>,
    highlight: Option<&[bool]>,
) -> Result<RgbImage> {
    let (pw, ph) = image_size(grid.width(), grid.height(), r.tile_size())?;
    Ok(draw_grid(r, RgbImage::new(pw, ph), grid, agent, highlight))
}

fn draw_grid(
    r: &mut TileRenderer,
    mut img: RgbImage,
    grid: &Grid,
    agent: Option<(Pos, Dir)>,
    highlight: Option<&[bool]>,
) -> RgbImage {
    let (w, h) = (grid.width() as u32, grid.height() as u32);
    for y in 0..h {
        for x in 0..w {
            let p = Pos::new(x as i32, y as i32);
            let a = agent.and_then(|(ap, d)| (ap == p).then_some(d));
            let hl = highlight.is_some_and(|m| m[(y * w + x) as usize]);
            r.draw(&mut img, x, y, grid.get(p), a, hl.then_some(HIGHLIGHT));
        }
    }
    img
}

/// The full environment as MiniGrid's `render()` shows it: the grid, the agent, and the cells
/// of its current view highlighted. The size is not checked: see [`try_render_env`].
pub fn render_env(r: &mut TileRenderer, env: &mut Env) -> RgbImage {
    let v = env.view_size();
    let mut obs = vec![0u8; v * v * 3];
    env.observe(&mut obs);
    let hl = view_highlight(env);
    render_grid(
        r,
        env.grid(),
        Some((env.agent_pos(), env.agent_dir())),
        Some(&hl),
    )
}

/// [`render_env`] after checking the image size with [`image_size`].
pub fn try_render_env(r: &mut TileRenderer, env: &mut Env) -> Result<RgbImage> {
    image_size(env.grid().width(), env.grid().height(), r.tile_size())?;
    Ok(render_env(r, env))
}

/// The grid cells (`[y * W + x]`) visible in the env's last observation, for highlighting.
pub fn view_highlight(env: &Env) -> Vec<bool> {
    let v = env.view_size();
    let g = env.grid();
    let mut hl = vec![false; g.width() * g.height()];
    for i in 0..v {
        for j in 0..v {
            if env.visibility()[i * v + j] {
                let p = view::view_to_world(env.agent_pos(), env.agent_dir(), v, i, j);
                if g.contains(p) {
                    hl[p.y as usize * g.width() + p.x as usize] = true;
                }
            }
        }
    }
    hl
}

/// The agent's egocentric view as MiniGrid's `get_pov_render` shows it: the decoded observation
/// with the agent at the bottom centre facing up, visible cells highlighted, unseen cells black.
/// The size is not checked: see [`try_render_view`].
pub fn render_view(r: &mut TileRenderer, env: &mut Env) -> RgbImage {
    let v = env.view_size();
    let mut obs = vec![0u8; v * v * 3];
    env.observe(&mut obs);
    let t = r.tile_size();
    let mut img = RgbImage::new(v as u32 * t, v as u32 * t);
    for i in 0..v {
        for j in 0..v {
            let k = (i * v + j) * 3;
            let cell = Cell::decode([obs[k], obs[k + 1], obs[k + 2]]).unwrap_or(Cell::UNSEEN);
            let visible = env.visibility()[i * v + j];
            let agent = (i == v / 2 && j == v - 1).then_some(Dir::Up);
            r.draw(
                &mut img,
                i as u32,
                j as u32,
                cell,
                agent,
                visible.then_some(HIGHLIGHT),
            );
        }
    }
    img
}

/// [`render_view`] after checking the image size with [`image_size`].
pub fn try_render_view(r: &mut TileRenderer, env: &mut Env) -> Result<RgbImage> {
    image_size(env.view_size(), env.view_size(), r.tile_size())?;
    Ok(render_view(r, env))
}

/// Writes an image as PNG atomically (temp file beside the target, then rename).
///
/// The file name must end in `.png` (any case): another extension (`.jpg`) is an error naming
/// the file, not a PNG under a misleading name.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str());
    if !ext.is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        return Err(Error::Render(format!(
            "{}: writes PNG only, so the file name must end in .png (it ends in {})",
            path.display(),
            ext.map_or("no extension".to_string(), |e| format!(".{e}"))
        )));
    }
    let mut encoded: Option<image::ImageError> = None;
    fnav_base::write_atomic_with(path, |w| {
        img.write_to(w, image::ImageFormat::Png).map_err(|e| {
            let io = std::io::Error::other(e.to_string());
            encoded = Some(e);
            io
        })
    })
    .map_err(|source| match encoded.take() {
        Some(e) => Error::Render(format!("{}: {e}", path.display())),
        None => Error::Io {
            path: path.to_path_buf(),
            source,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn image_sizes_follow_grid_and_view_and_tiles_are_minigrid_colours() {
        for id in [
            "MiniGrid-FourRooms-v0",
            "MiniGrid-DoorKey-8x8-v0",
            "MiniGrid-MultiRoom-N4-S5-v0",
        ] {
            let layout: Arc<dyn crate::layout::Layout> = crate::layout::make(id).unwrap();
            let (w, h) = layout.size();
            let mut env = Env::new(layout, 7).unwrap();
            env.reset(3);
            for tile in [8, 32] {
                let mut r = TileRenderer::new(tile);
                let img = render_env(&mut r, &mut env);
                assert_eq!(img.dimensions(), (w as u32 * tile, h as u32 * tile));
                let v = render_view(&mut r, &mut env);
                assert_eq!(v.dimensions(), (7 * tile, 7 * tile));
            }
        }
        let mut r = TileRenderer::new(32);
        // Centre of a wall tile is MiniGrid grey, of a goal tile green, of an unseen one black.
        let centre = ((16 * 32 + 16) * 3) as usize;
        assert_eq!(
            &r.tile(Cell::WALL, None, None)[centre..centre + 3],
            &[100, 100, 100]
        );
        assert_eq!(
            &r.tile(Cell::GOAL, None, None)[centre..centre + 3],
            &[0, 255, 0]
        );
        assert_eq!(
            &r.tile(Cell::UNSEEN, None, None)[centre..centre + 3],
            &[0, 0, 0]
        );
        // The agent (red) covers the tile centre.
        assert_eq!(
            &r.tile(Cell::EMPTY, Some(Dir::Up), None)[centre..centre + 3],
            &[255, 0, 0]
        );
    }

    /// Issue 16 #1/#8: a huge tile or a 1024x1024 map at the default tile allocated gigabytes
    /// (abort / OOM kill), and tile 0 was silently drawn at 4 px.
    #[test]
    fn sizes_are_bounded_before_allocating_and_errors_name_them() {
        for tile in [0, 1, 3, 1025, 100_000] {
            let e = TileRenderer::try_new(tile).err().unwrap().to_string();
            assert!(e.contains(&format!("tile size {tile} px")), "{e}");
        }
        assert_eq!(TileRenderer::try_new(32).unwrap().tile_size(), 32);
        assert_eq!(TileRenderer::new(100_000).tile_size(), MAX_TILE);
        // A legal 1024x1024 map at MiniGrid's tile: 32768^2 pixels, refused before allocating.
        let big = Grid::new(1024, 1024).unwrap();
        let mut r = TileRenderer::try_new(TILE).unwrap();
        let e = try_render_grid(&mut r, &big, None, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("32768x32768 pixels") && e.contains("3072 MiB"),
            "{e}"
        );
        assert_eq!(image_size(1024, 1024, 8).unwrap(), (8192, 8192));
        assert!(image_size(1024, 1025, 8).is_err());
        assert!(image_size(usize::MAX, usize::MAX, MAX_TILE).is_err());
        assert!(image_size(0, 5, 8).is_err());
        let small = Grid::new(3, 2).unwrap();
        let img = try_render_grid(&mut TileRenderer::new(8), &small, None, None).unwrap();
        assert_eq!(img.dimensions(), (24, 16));
        assert_eq!(
            img,
            render_grid(&mut TileRenderer::new(8), &small, None, None)
        );
        let mut env = Env::new(crate::layout::make("MiniGrid-Empty-8x8-v0").unwrap(), 7).unwrap();
        env.reset(1);
        let mut r = TileRenderer::new(8);
        assert_eq!(
            try_render_env(&mut r, &mut env).unwrap().dimensions(),
            (64, 64)
        );
        assert_eq!(
            try_render_view(&mut r, &mut env).unwrap().dimensions(),
            (56, 56)
        );
    }

    /// Issue 16 #8: `--out f.jpg` wrote PNG bytes under a JPEG name.
    #[test]
    fn save_png_refuses_other_extensions() {
        let dir = tempfile::tempdir().unwrap();
        let img = RgbImage::new(4, 4);
        for name in ["f.jpg", "f.jpeg", "f", "f.png.gif"] {
            let p = dir.path().join(name);
            let e = save_png(&img, &p).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("must end in .png"), "{e}");
            assert!(!p.exists(), "{name}");
        }
        for name in ["f.png", "g.PNG"] {
            save_png(&img, &dir.path().join(name)).unwrap();
            assert_eq!(image::open(dir.path().join(name)).unwrap().width(), 4);
        }
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no temp files left"
        );
    }
}
