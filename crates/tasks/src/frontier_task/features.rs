//! The observation encoders: map planes and per-candidate feature rows (documented in the
//! parent module), written from anything that can say what each canvas cell is, so the live
//! task (an [`ObservedMap`]) and the imitation set (u8 codes rebuilt from a shard snapshot)
//! share one implementation and agree bit for bit.

use fnav_mapping::explorer::view_gain;
use fnav_mapping::{Frontiers, MapView, ObservedMap, Pose};
use fnav_world::Pos;

use super::{
    CAND_FEATURES, COST_SCALE, DIST_SCALE, GAIN_VIEW, MAP_CHANNELS, NEAR_RADIUS, SIZE_SCALE,
    WIDE_RADIUS,
};

/// Cell code: never seen.
pub(crate) const UNSEEN: u8 = 0;
/// Cell code: seen and traversable (free, or a closed unlocked door).
pub(crate) const TRAVERSABLE: u8 = 1;
/// Cell code: seen and not traversable (wall, locked door, object, lava).
pub(crate) const BLOCKED: u8 = 2;

/// A square canvas of cell codes ([`UNSEEN`], [`TRAVERSABLE`], [`BLOCKED`]), `[x][y]`; its
/// [`MapView`] side and seen mask agree with the codes (seen = not [`UNSEEN`]).
pub(crate) trait CodeMap: MapView {
    /// Code of flat index `i` (`x * side + y`).
    fn code(&self, i: usize) -> u8;

    /// Code of a cell, `None` off the canvas.
    #[inline]
    fn code_at(&self, p: Pos) -> Option<u8> {
        self.index(p).map(|i| self.code(i))
    }
}

impl CodeMap for ObservedMap {
    #[inline]
    fn code(&self, i: usize) -> u8 {
        if !self.mask()[i] {
            UNSEEN
        } else if self.passages()[i].traversable() {
            TRAVERSABLE
        } else {
            BLOCKED
        }
    }
}

/// Codes held in a flat slice (the imitation set's rebuilt snapshot).
pub(crate) struct Codes<'a> {
    pub side: usize,
    pub codes: &'a [u8],
}

impl MapView for Codes<'_> {
    #[inline]
    fn side(&self) -> usize {
        self.side
    }

    #[inline]
    fn is_seen_at(&self, i: usize) -> bool {
        self.codes[i] != UNSEEN
    }
}

impl CodeMap for Codes<'_> {
    #[inline]
    fn code(&self, i: usize) -> u8 {
        self.codes[i]
    }
}

/// What a feature row needs of one reachable cluster.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct CandInfo {
    pub size: u32,
    pub target: Pos,
    pub reach: Pose,
    pub reach_cost: u32,
}

/// The candidate order: nearest-frontier's own key (reach cost, then target `(x, y)`, then the
/// cluster index, which never decides because targets are distinct cells).
#[inline]
pub(crate) fn order_key(c: &CandInfo, k: usize) -> (u32, i32, i32, usize) {
    (c.reach_cost, c.target.x, c.target.y, k)
}

/// The map planes from codes: `out[c * n + i]`, `n = side * side`.
pub(crate) fn write_planes(map: &impl CodeMap, agent: Pos, out: &mut [f32]) {
    let side = map.side();
    let n = side * side;
    let out = &mut out[..MAP_CHANNELS * n];
    out.fill(0.0);
    for i in 0..n {
        let ch = match map.code(i) {
            TRAVERSABLE => 0,
            BLOCKED => 1,
            _ => 2,
        };
        out[ch * n + i] = 1.0;
    }
    if let Some(i) = map.index(agent) {
        out[3 * n + i] = 1.0;
    }
}

/// Whether an on-canvas cell is a frontier by the definition (seen traversable, 4-adjacent to
/// an on-canvas unseen cell).
#[inline]
fn is_frontier(map: &impl CodeMap, p: Pos) -> bool {
    map.code_at(p) == Some(TRAVERSABLE)
        && [
            Pos::new(1, 0),
            Pos::new(0, 1),
            Pos::new(-1, 0),
            Pos::new(0, -1),
        ]
        .into_iter()
        .any(|d| map.code_at(p + d) == Some(UNSEEN))
}

/// Writes the feature rows of `count` candidates (already in order, `cand(k)` for rank `k`)
/// into `feats[..count * CAND_FEATURES]` and zeroes the rest of `feats`. `total_frontier` is the
/// number of frontier cells over all clusters, `reachable` the number of reachable clusters
/// before truncation (so no row depends on `max_candidates`).
pub(crate) fn write_rows(
    map: &impl CodeMap,
    agent: Pose,
    total_frontier: u32,
    reachable: usize,
    count: usize,
    cand: impl Fn(usize) -> CandInfo,
    feats: &mut [f32],
) {
    feats.fill(0.0);
    if count == 0 {
        return;
    }
    let min_cost = cand(0).reach_cost;
    let fwd = agent.dir.vec();
    let right = agent.dir.right_vec();
    let gain_cells = (GAIN_VIEW * GAIN_VIEW - 1) as f32;
    let near_area = ((2 * NEAR_RADIUS + 1) * (2 * NEAR_RADIUS + 1)) as f32;
    let wide_area = ((2 * WIDE_RADIUS + 1) * (2 * WIDE_RADIUS + 1)) as f32;
    for k in 0..count {
        let c = cand(k);
        let row = &mut feats[k * CAND_FEATURES..(k + 1) * CAND_FEATURES];
        let o = c.target - agent.pos;
        let along = (o.x * fwd.x + o.y * fwd.y) as f32;
        let across = (o.x * right.x + o.y * right.y) as f32;
        let l1 = (o.x.abs() + o.y.abs()) as f32;
        let (mut near_unseen, mut wide_unseen, mut wide_free, mut wide_frontier) = (0, 0, 0, 0);
        let (r, nr) = (WIDE_RADIUS as i32, NEAR_RADIUS as i32);
        for dx in -r..=r {
            for dy in -r..=r {
                let p = c.target + Pos::new(dx, dy);
                match map.code_at(p) {
                    Some(UNSEEN) => {
                        wide_unseen += 1;
                        if dx.abs() <= nr && dy.abs() <= nr {
                            near_unseen += 1;
                        }
                    }
                    Some(TRAVERSABLE) => {
                        wide_free += 1;
                        wide_frontier += is_frontier(map, p) as u32;
                    }
                    _ => {}
                }
            }
        }
        let cost = c.reach_cost as f32;
        row[0] = 1.0;
        row[1] = (k == 0) as u32 as f32;
        row[2] = k as f32 / reachable as f32;
        row[3] = cost / COST_SCALE;
        row[4] = (c.reach_cost - min_cost) as f32 / COST_SCALE;
        row[5] = along / DIST_SCALE;
        row[6] = across / DIST_SCALE;
        row[7] = (along * along + across * across).sqrt() / DIST_SCALE;
        row[8] = (cost - l1) / COST_SCALE;
        row[9] = c.size as f32 / SIZE_SCALE;
        row[10] = c.size as f32 / total_frontier.max(1) as f32;
        row[11] = view_gain(map, c.reach, GAIN_VIEW) as f32 / gain_cells;
        row[12] = near_unseen as f32 / near_area;
        row[13] = wide_unseen as f32 / wide_area;
        row[14] = wide_free as f32 / wide_area;
        row[15] = wide_frontier as f32 / wide_area;
    }
}

/// The candidate info of a cluster of `frontiers`, `None` when it is unreachable.
#[inline]
pub(crate) fn cand_of(frontiers: &Frontiers, k: usize) -> Option<CandInfo> {
    let c = frontiers.clusters()[k];
    Some(CandInfo {
        size: c.size,
        target: c.target?,
        reach: c.reach?,
        reach_cost: c.reach_cost,
    })
}
