//! Renders a figure of example layouts: one row per procedural family (floorplan, perfect maze,
//! braided maze, MultiRoom chain), one column per size, each panel the layout of one seed with
//! the agent's start pose, MiniGrid tiles (walls grey, doors in their colours, closed doors
//! framed, open ones a thin bar, the goal of MultiRoom green).
//!
//! `cargo run --release -p fnav-world --example families_figure -- docs/world/families.png [seed]`
//!
//! The PNG is written atomically (temp file + rename).

use std::path::PathBuf;
use std::process::ExitCode;

use fnav_world::np_rng::NpRandom;
use fnav_world::render::{TileRenderer, render_grid, save_png};
use fnav_world::{Grid, make};
use image::{Rgb, RgbImage, imageops};

/// The panels, row by row: the ids of one family at growing sizes.
const ROWS: [[&str; 3]; 4] = [
    [
        "FrontierNav-Floorplan-32x32-v0",
        "FrontierNav-Floorplan-64x64-v0",
        "FrontierNav-Floorplan-128x128-v0",
    ],
    [
        "FrontierNav-Maze-31x31-v0",
        "FrontierNav-Maze-63x63-v0",
        "FrontierNav-Maze-63x63-v0:corridor_width=3",
    ],
    [
        "FrontierNav-BraidMaze-31x31-v0",
        "FrontierNav-BraidMaze-63x63-v0",
        "FrontierNav-BraidMaze-127x127-v0",
    ],
    [
        "FrontierNav-MultiRoom-N4-S8-v0",
        "FrontierNav-MultiRoom-N8-S10-v0",
        "FrontierNav-MultiRoom-N16-S10-v0",
    ],
];

/// Side of a panel in pixels (a layout is drawn with the largest whole tile that fits).
const PANEL: u32 = 512;
const GAP: u32 = 16;

fn run() -> Result<PathBuf, String> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().ok_or("usage: families_figure OUT.png [seed]")?);
    let seed: u64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| format!("seed {s:?} is not an integer"))?,
        None => 100_000,
    };
    let cols = ROWS[0].len() as u32;
    let mut fig = RgbImage::from_pixel(
        cols * (PANEL + GAP) + GAP,
        ROWS.len() as u32 * (PANEL + GAP) + GAP,
        Rgb([255, 255, 255]),
    );
    for (r, row) in ROWS.iter().enumerate() {
        for (c, id) in row.iter().enumerate() {
            let layout = make(id).map_err(|e| e.to_string())?;
            let (w, h) = layout.size();
            let mut grid = Grid::new(w, h).map_err(|e| e.to_string())?;
            let pose = layout.generate(&mut NpRandom::from_seed(seed), &mut grid);
            let tile = (PANEL / w.max(h) as u32).max(4);
            let img = render_grid(&mut TileRenderer::new(tile), &grid, Some(pose), None);
            let (iw, ih) = img.dimensions();
            let x = GAP + c as u32 * (PANEL + GAP) + PANEL.saturating_sub(iw) / 2;
            let y = GAP + r as u32 * (PANEL + GAP) + PANEL.saturating_sub(ih) / 2;
            imageops::replace(&mut fig, &img, x as i64, y as i64);
            eprintln!("{id}: {w}x{h}, tile {tile} px, seed {seed}");
        }
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    save_png(&fig, &out).map_err(|e| e.to_string())?;
    Ok(out)
}

fn main() -> ExitCode {
    match run() {
        Ok(out) => {
            eprintln!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("families_figure: {e}");
            ExitCode::FAILURE
        }
    }
}
