//! Heatmaps: a perceptual colour ramp and the cost-to-goal picture of a submap (figure 4).

use fnav_tasks::Submap;
use fnav_world::Pos;
use image::RgbImage;

use super::fill_cell;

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
    submap: &Submap,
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
        fill_cell(&mut img, p.x as u32, p.y as u32, tile, c);
    }
    img
}
