//! What the local policy sees: a submap as tiles (its GIFs, figure 4) and the observation
//! planes exactly as the network reads them.

use fnav_mapping::Pose;
use fnav_tasks::Submap;
use fnav_world::render::TileRenderer;
use fnav_world::{Cell, Pos};
use image::RgbImage;

use super::{fill, fill_cell};

/// Colour of the grid lines between observation cells.
const GRID_LINE: [u8; 3] = [30, 30, 30];

/// A submap as the local policy's GIFs and figure 4 draw it: known cells as tiles, unseen
/// black, the goal (green) and the agent (red triangle, its heading) on top.
pub fn submap_image(r: &mut TileRenderer, submap: &Submap, goal: Pos, agent: Pose) -> RgbImage {
    let s = submap.side() as u32;
    let t = r.tile_size();
    let mut img = RgbImage::new(s * t, s * t);
    for (idx, &enc) in submap.cells().iter().enumerate() {
        let p = submap.pos(idx);
        let cell = Cell::decode(enc).unwrap_or(Cell::UNSEEN);
        r.draw(&mut img, p.x as u32, p.y as u32, cell, None, None);
    }
    r.draw(
        &mut img,
        goal.x as u32,
        goal.y as u32,
        Cell::GOAL,
        None,
        None,
    );
    let under = if agent.pos == goal {
        Cell::GOAL
    } else {
        Cell::EMPTY
    };
    r.draw(
        &mut img,
        agent.pos.x as u32,
        agent.pos.y as u32,
        under,
        Some(agent.dir),
        None,
    );
    img
}

/// The planes of a local observation as a picture, exactly what the network reads: each cell
/// coloured by its set channels (goal green over agent red over blocked grey over free white;
/// all-zero black). `xy(i, j)` places plane entry `[i][j]` at pixel cell `(x, y)`.
pub fn planes_image(
    planes: &[f32],
    side: usize,
    tile: u32,
    colours: [[u8; 3]; 4],
    xy: impl Fn(usize, usize) -> (usize, usize),
) -> RgbImage {
    let plane = side * side;
    let mut img = RgbImage::new(side as u32 * tile, side as u32 * tile);
    for i in 0..side {
        for j in 0..side {
            let k = i * side + j;
            let on = |c: usize| planes.get(c * plane + k).is_some_and(|&v| v > 0.5);
            let c = [3usize, 2, 1, 0]
                .into_iter()
                .find(|&c| on(c))
                .map_or([0, 0, 0], |c| colours[c]);
            let (x, y) = xy(i, j);
            let (x, y) = (x as u32, y as u32);
            fill_cell(&mut img, x, y, tile, c);
            // Thin grid lines (top, then left edge) keep the cells countable.
            for (w, h) in [(tile, 1), (1, tile)] {
                fill(&mut img, x * tile, y * tile, w, h, GRID_LINE);
            }
        }
    }
    img
}
