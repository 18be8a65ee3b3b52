//! Pictures of exploration: the true map with the agent's view, the observed map with its
//! frontier clusters, target and plan, and the frame that puts them side by side (GIF frames,
//! `render --figure 2/3`).
//!
//! The observed map is drawn on its canvas (DESIGN.md): unseen cells black, seen cells as
//! MiniGrid tiles tinted blue-grey so known floor stands out from unseen, frontier cells tinted
//! by cluster (a colour per cluster, keyed on its first cell so it stays put while the cluster
//! shrinks), the current target framed in white, the plan's remaining cells dotted in yellow (for
//! the local policy, which has no plan, the cells it drove through towards the target).
//!
//! Beside them: compositing ([`fill`], [`blit`], [`side_by_side`]), the status bar under a frame
//! ([`with_status`]) and its digit font ([`draw_text`]), the local policy's views
//! ([`submap_image`], [`planes_image`]) and heatmaps ([`cost_heatmap`]).

use fnav_mapping::{Frontiers, ObservedMap, Pose};
use fnav_world::render::{TileRenderer, render_grid};
use fnav_world::{Action, Cell, Env, Pos};
use image::RgbImage;

mod compose;
mod glyphs;
mod heatmap;
mod local_views;
mod status_bar;

pub use compose::{blit, fill, fill_cell, side_by_side};
pub use glyphs::draw_text;
pub use heatmap::cost_heatmap;
pub use local_views::{planes_image, submap_image};
pub use status_bar::{status_height, with_status};

/// Tint of seen (known) cells on the observed map.
const KNOWN_TINT: ([u8; 3], u8) = ([90, 120, 170], 70);
/// Colour of the dots on the plan's remaining path.
const PATH: [u8; 3] = [255, 220, 0];
/// Frame around the current target.
const TARGET: [u8; 3] = [255, 255, 255];
/// Distinct colours for frontier clusters.
/// (No green, red or yellow: those are the goal, the agent and the plan.)
const CLUSTER_COLOURS: [[u8; 3]; 8] = [
    [0, 200, 255],
    [255, 90, 200],
    [255, 150, 40],
    [170, 120, 255],
    [0, 230, 200],
    [255, 180, 220],
    [90, 120, 255],
    [200, 160, 110],
];

/// A rectangle of canvas cells: top-left corner and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// Top-left canvas cell (may lie off the canvas; such cells draw as unseen).
    pub origin: Pos,
    /// Width in cells.
    pub width: u32,
    /// Height in cells.
    pub height: u32,
}

impl Window {
    /// The whole canvas.
    pub fn canvas(map: &ObservedMap) -> Window {
        let s = map.side() as u32;
        Window {
            origin: Pos::new(0, 0),
            width: s,
            height: s,
        }
    }

    /// The canvas cells the true world maps to (for pictures beside the true map: every seen
    /// cell of a world without see-through views lies inside).
    pub fn world(map: &ObservedMap) -> Window {
        let (w, h) = map.world_size();
        Window {
            origin: map.to_canvas(Pos::new(0, 0)),
            width: w as u32,
            height: h as u32,
        }
    }

    /// The inclusive canvas bounding box `(min, max)`, padded by `pad` cells.
    pub fn bbox(min: Pos, max: Pos, pad: i32) -> Window {
        Window {
            origin: Pos::new(min.x - pad, min.y - pad),
            width: (max.x - min.x + 1 + 2 * pad).max(1) as u32,
            height: (max.y - min.y + 1 + 2 * pad).max(1) as u32,
        }
    }
}

/// What to draw over the observed map besides its cells.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overlay<'a> {
    /// Frontier clusters to colour (cells and clusters only are used).
    pub frontiers: Option<&'a Frontiers>,
    /// Current target cell (canvas).
    pub target: Option<Pos>,
    /// The plan still to execute, from the agent's current pose.
    pub plan: &'a [Action],
    /// Cells driven through since the current sub-goal was set, when no plan exists (the local
    /// policy of the hierarchical explorer), dotted like the plan.
    pub trail: &'a [Pos],
    /// Whether to draw the agent.
    pub agent: bool,
}

/// The true map as MiniGrid renders it: grid, agent, the cells of its current view highlighted.
/// Uses the view of the env's last observation (the executor observes after every step).
pub fn true_map(r: &mut TileRenderer, env: &Env) -> RgbImage {
    let hl = fnav_world::render::view_highlight(env);
    render_grid(
        r,
        env.grid(),
        Some((env.agent_pos(), env.agent_dir())),
        Some(&hl),
    )
}

/// Colour of the cluster whose first (smallest) canvas cell is `first`.
fn cluster_colour(first: u32) -> [u8; 3] {
    let h = (first as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 61;
    CLUSTER_COLOURS[h as usize]
}

/// The canvas cells the plan visits from `start` (forward moves only; turns stay in place).
pub fn plan_cells(map: &ObservedMap, start: Pose, plan: &[Action], out: &mut Vec<Pos>) {
    out.clear();
    let mut pose = start;
    for &a in plan {
        match a {
            Action::Left => pose.dir = pose.dir.left(),
            Action::Right => pose.dir = pose.dir.right(),
            Action::Forward => {
                pose.pos = pose.front();
                if map.index(pose.pos).is_some() {
                    out.push(pose.pos);
                }
            }
            _ => {}
        }
    }
}

/// The observed map inside `win`, with the overlay.
pub fn observed_map(
    r: &mut TileRenderer,
    map: &ObservedMap,
    win: Window,
    overlay: &Overlay<'_>,
) -> RgbImage {
    let t = r.tile_size();
    let mut img = RgbImage::new(win.width * t, win.height * t);
    // Cluster colour of each frontier cell (canvas index -> colour).
    let mut tint: Vec<Option<[u8; 3]>> = vec![None; map.side() * map.side()];
    if let Some(f) = overlay.frontiers {
        for k in 0..f.clusters().len() {
            let cells = f.cluster_cells(k);
            let colour = cluster_colour(cells[0]);
            for &c in cells {
                tint[c as usize] = Some(colour);
            }
        }
    }
    let agent = map.agent();
    for ty in 0..win.height {
        for tx in 0..win.width {
            let p = Pos::new(win.origin.x + tx as i32, win.origin.y + ty as i32);
            let Some(i) = map.index(p).filter(|&i| map.mask()[i]) else {
                continue; // unseen or off the canvas: black
            };
            let cell = Cell::decode(map.cells()[i]).unwrap_or(Cell::EMPTY);
            let dir = (overlay.agent && agent.pos == p).then_some(agent.dir);
            // The agent's cell shows known area only, so its red triangle stays readable.
            let tinted = match (dir, tint[i]) {
                (None, Some(c)) => (c, 150),
                _ => KNOWN_TINT,
            };
            r.draw(&mut img, tx, ty, cell, dir, Some(tinted));
        }
    }
    let to_px = |p: Pos| -> Option<(u32, u32)> {
        let (dx, dy) = (p.x - win.origin.x, p.y - win.origin.y);
        (dx >= 0 && dy >= 0 && (dx as u32) < win.width && (dy as u32) < win.height)
            .then(|| (dx as u32 * t, dy as u32 * t))
    };
    // The plan's cells, then the trail's, each dotted in the middle.
    let mut cells = Vec::new();
    plan_cells(map, agent, overlay.plan, &mut cells);
    let d = (t / 4).max(2);
    for &c in cells.iter().chain(overlay.trail) {
        if let Some((x, y)) = to_px(c) {
            fill(&mut img, x + (t - d) / 2, y + (t - d) / 2, d, d, PATH);
        }
    }
    if let Some((x, y)) = overlay.target.and_then(to_px) {
        let b = (t / 8).max(1);
        fill(&mut img, x, y, t, b, TARGET);
        fill(&mut img, x, y + t - b, t, b, TARGET);
        fill(&mut img, x, y, b, t, TARGET);
        fill(&mut img, x + t - b, y, b, t, TARGET);
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_mapping::Executor;

    #[test]
    fn panels_have_the_sizes_of_their_windows_and_unseen_is_black() {
        let mut ex = Executor::new(fnav_world::make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        ex.reset(100000);
        let mut r = TileRenderer::new(8);
        let t = true_map(&mut r, ex.env());
        assert_eq!(t.dimensions(), (19 * 8, 19 * 8));
        let win = Window::world(ex.map());
        let o = observed_map(&mut r, ex.map(), win, &Overlay::default());
        assert_eq!(o.dimensions(), (19 * 8, 19 * 8));
        let with_agent = Overlay {
            trail: &[],
            agent: true,
            ..Overlay::default()
        };
        let c = observed_map(&mut r, ex.map(), Window::canvas(ex.map()), &with_agent);
        assert_eq!(c.dimensions(), (40 * 8, 40 * 8));
        // The canvas corner is never seen in FourRooms: black.
        assert_eq!(c.get_pixel(4, 4).0, [0, 0, 0]);
        // The agent's cell is seen and drawn red in the middle.
        let a = ex.map().agent().pos;
        let px = c.get_pixel(a.x as u32 * 8 + 4, a.y as u32 * 8 + 4).0;
        assert!(px[0] > 150 && px[1] < 80, "{px:?}");
        let f = side_by_side(&[&t, &o], 4);
        let s = with_status(&f, 8, 123, 0.5);
        assert_eq!(s.width(), 19 * 16 + 12);
        assert_eq!(s.height(), 19 * 8 + 8 + status_height(8));
    }

    #[test]
    fn plan_cells_follow_forward_moves() {
        let mut ex = Executor::new(fnav_world::make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        ex.reset(100000);
        let a = ex.map().agent();
        let mut cells = Vec::new();
        plan_cells(
            ex.map(),
            a,
            &[Action::Forward, Action::Left, Action::Forward],
            &mut cells,
        );
        let f = a.pos + a.dir.vec();
        assert_eq!(cells, vec![f, f + a.dir.left().vec()]);
    }
}
