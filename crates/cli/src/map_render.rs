//! Pictures of exploration: the true map with the agent's view, the observed map with its
//! frontier clusters, target and plan, and the frame that puts them side by side (GIF frames,
//! `render --figure 2/3`).
//!
//! The observed map is drawn on its canvas (DESIGN.md): unseen cells black, seen cells as
//! MiniGrid tiles tinted blue-grey so known floor stands out from unseen, frontier cells tinted
//! by cluster (a colour per cluster, keyed on its first cell so it stays put while the cluster
//! shrinks), the current target framed in white, the plan's remaining cells dotted in yellow (for
//! the local policy, which has no plan, the cells it drove through towards the target).

use fnav_mapping::{Frontiers, ObservedMap, Pose};
use fnav_world::render::{TileRenderer, render_grid};
use fnav_world::{Action, Cell, Env, Pos};
use image::{Rgb, RgbImage};

/// Tint of seen (known) cells on the observed map.
const KNOWN_TINT: ([u8; 3], u8) = ([90, 120, 170], 70);
/// Colour of the dots on the plan's remaining path.
const PATH: [u8; 3] = [255, 220, 0];
/// Frame around the current target.
const TARGET: [u8; 3] = [255, 255, 255];
/// Background between panels and behind the status bar.
const BACKGROUND: [u8; 3] = [40, 40, 40];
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
    if !overlay.plan.is_empty() {
        let mut cells = Vec::new();
        plan_cells(map, agent, overlay.plan, &mut cells);
        let d = (t / 4).max(2);
        for &c in &cells {
            if let Some((x, y)) = to_px(c) {
                fill(&mut img, x + (t - d) / 2, y + (t - d) / 2, d, d, PATH);
            }
        }
    }
    let d = (t / 4).max(2);
    for &c in overlay.trail {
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

/// A submap as the local policy's GIFs and figure 4 draw it: known cells as tiles, unseen
/// black, the goal (green) and the agent (red triangle, its heading) on top.
pub fn submap_image(
    r: &mut TileRenderer,
    submap: &fnav_tasks::Submap,
    goal: Pos,
    agent: Pose,
) -> RgbImage {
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

/// A heat colour for `f` in `[0, 1]`: pale yellow (0, near) through orange and red to dark
/// purple (1, far), a perceptually ordered ramp readable in grey too.
pub fn heat(f: f64) -> [u8; 3] {
    const RAMP: [[f64; 3]; 5] = [
        [252.0, 253.0, 191.0],
        [253.0, 174.0, 97.0],
        [215.0, 48.0, 39.0],
        [140.0, 20.0, 90.0],
        [45.0, 0.0, 75.0],
    ];
    let x = f.clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let u = x - i as f64;
    let mix = |k: usize| (RAMP[i][k] * (1.0 - u) + RAMP[i + 1][k] * u).round() as u8;
    [mix(0), mix(1), mix(2)]
}

/// The cost-to-goal heatmap of a submap: each known free cell coloured by `cost(cell)` (the
/// fewest actions to the goal over the four headings) from [`heat`], scaled by the largest
/// finite cost; known blocked cells grey, unseen and unreachable cells black, the goal green.
pub fn cost_heatmap(
    submap: &fnav_tasks::Submap,
    goal: Pos,
    tile: u32,
    cost: impl Fn(Pos) -> Option<u32>,
) -> RgbImage {
    let s = submap.side();
    let max = (0..s * s)
        .filter_map(|i| cost(submap.pos(i)))
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut img = RgbImage::new(s as u32 * tile, s as u32 * tile);
    for i in 0..s * s {
        let p = submap.pos(i);
        let c = if p == goal {
            [0, 200, 0]
        } else if submap.is_traversable(p) {
            cost(p).map_or([0, 0, 0], |c| heat(c as f64 / max))
        } else if submap.is_known(p) {
            [100, 100, 100]
        } else {
            [0, 0, 0]
        };
        fill(
            &mut img,
            p.x as u32 * tile,
            p.y as u32 * tile,
            tile,
            tile,
            c,
        );
    }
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
            fill(&mut img, x as u32 * tile, y as u32 * tile, tile, tile, c);
            // Thin grid lines keep the cells countable.
            fill(
                &mut img,
                x as u32 * tile,
                y as u32 * tile,
                tile,
                1,
                [30, 30, 30],
            );
            fill(
                &mut img,
                x as u32 * tile,
                y as u32 * tile,
                1,
                tile,
                [30, 30, 30],
            );
        }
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
