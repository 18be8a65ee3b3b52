//! The observation encoders: map planes and per-candidate feature rows (documented in the
//! parent module), written from anything that can say what each canvas cell is, so the live
//! task (an [`ObservedMap`]) and the imitation set (u8 codes rebuilt from a shard snapshot)
//! share one implementation and agree bit for bit.

use fnav_mapping::explorer::view_gain;
use fnav_mapping::{Frontiers, MapView, ObservedMap, Pose};
use fnav_world::Pos;

use super::{
    CAND_FEATURES, COARSE_BLOCK, COST_SCALE, DIST_SCALE, GAIN_VIEW, MAP_CHANNELS, NEAR_RADIUS,
    RowLayout, SIZE_SCALE, TOUR_FEATURES, VIEW_CELLS, VIEW_RADIUS, VIEW_SIDE, WIDE_RADIUS,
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
/// into the first [`CAND_FEATURES`] columns of rows of `stride` values in `feats` and zeroes
/// the rest of `feats` (the tour columns too: [`write_tour_rows`] fills them). `total_frontier` is the
/// number of frontier cells over all clusters, `reachable` the number of reachable clusters
/// before truncation (so no row depends on `max_candidates`).
pub(crate) fn write_rows(
    map: &impl CodeMap,
    agent: Pose,
    total_frontier: u32,
    reachable: usize,
    count: usize,
    cand: impl Fn(usize) -> CandInfo,
    stride: usize,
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
        let row = &mut feats[k * stride..k * stride + CAND_FEATURES];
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

/// Scratch of the tour features (features 16-19, the module docs): BFS lengths between
/// the candidates' targets over the known traversable cells. Reused between decisions.
#[derive(Clone, Debug, Default)]
pub struct TourScratch {
    dist: Vec<u32>,
    queue: Vec<u32>,
    /// `count x count` BFS lengths (+1, a turn's worth, as `frontier-tour` counts them).
    between: Vec<u32>,
    used: Vec<bool>,
    /// Per candidate, the greedy completion's length.
    greedy: Vec<u64>,
}

/// A BFS length that stands for "not connected" (not expected: every candidate is reachable
/// from the agent, so from each other), as `frontier-tour` counts a miss.
const FAR: u32 = u32::MAX / 4;

/// The largest value of features 16-18 (in units of [`COST_SCALE`]).
const TOUR_CAP: f32 = 64.0;

impl TourScratch {
    /// BFS lengths from `from` over `map`'s traversable cells into `self.dist` (`u32::MAX`
    /// where not reached).
    fn bfs(&mut self, map: &impl CodeMap, from: Pos) {
        let side = map.side();
        self.dist.clear();
        self.dist.resize(side * side, u32::MAX);
        self.queue.clear();
        let Some(s) = map.index(from) else { return };
        self.dist[s] = 0;
        self.queue.push(s as u32);
        let mut head = 0;
        while head < self.queue.len() {
            let i = self.queue[head] as usize;
            head += 1;
            let (x, y) = (i / side, i % side);
            let d = self.dist[i] + 1;
            let mut visit = |j: usize| {
                if self.dist[j] == u32::MAX && map.code(j) == TRAVERSABLE {
                    self.dist[j] = d;
                    self.queue.push(j as u32);
                }
            };
            if x > 0 {
                visit(i - side);
            }
            if x + 1 < side {
                visit(i + side);
            }
            if y > 0 {
                visit(i - 1);
            }
            if y + 1 < side {
                visit(i + 1);
            }
        }
    }
}

/// Writes features 16-19 (the tour features, module docs) of the `count` candidates (`cand(k)`
/// in order) into columns `CAND_FEATURES..CAND_FEATURES + TOUR_FEATURES` of the rows of
/// `feats` (rows of `stride` values already written by [`write_rows`]).
/// They are computed over the candidates kept, so with more clusters than rows they read
/// only the cheapest `count`.
pub(crate) fn write_tour_rows(
    map: &impl CodeMap,
    count: usize,
    cand: impl Fn(usize) -> CandInfo,
    scratch: &mut TourScratch,
    stride: usize,
    feats: &mut [f32],
) {
    let n = count;
    if n == 0 {
        return;
    }
    scratch.between.clear();
    scratch.between.resize(n * n, 0);
    for i in 0..n {
        scratch.bfs(map, cand(i).target);
        for j in 0..n {
            if i != j {
                let d = map
                    .index(cand(j).target)
                    .map_or(u32::MAX, |t| scratch.dist[t]);
                scratch.between[i * n + j] = if d == u32::MAX { FAR } else { d + 1 };
            }
        }
    }
    // The greedy (nearest-neighbour) path from each candidate through all the others: what
    // nearest-frontier would walk next if nothing new were seen.
    scratch.greedy.clear();
    scratch.greedy.resize(n, 0);
    for (start, g) in scratch.greedy.iter_mut().enumerate() {
        scratch.used.clear();
        scratch.used.resize(n, false);
        scratch.used[start] = true;
        let (mut cur, mut total) = (start, cand(start).reach_cost as u64);
        for _ in 1..n {
            let (d, j) = (0..n)
                .filter(|&j| !scratch.used[j])
                .map(|j| (scratch.between[cur * n + j], j))
                .min()
                .expect("an unused candidate is left");
            scratch.used[j] = true;
            total += d as u64;
            cur = j;
        }
        *g = total;
    }
    let greedy = &scratch.greedy;
    let best = *greedy.iter().min().expect("n >= 1");
    let near = 2 * WIDE_RADIUS as u32;
    for k in 0..n {
        let row = &mut feats[k * stride + CAND_FEATURES..][..TOUR_FEATURES];
        let others = || (0..n).filter(move |&j| j != k);
        let isolation = others().map(|j| scratch.between[k * n + j]).min();
        let close = others()
            .filter(|&j| scratch.between[k * n + j] <= near)
            .count();
        // Capped, so that a (not expected) disconnected pair gives a large value, not 1e6.
        let scaled = |d: u64| (d as f32 / COST_SCALE).min(TOUR_CAP);
        row[0] = isolation.map_or(0.0, |d| scaled(d as u64));
        row[1] = scaled(greedy[k] - best);
        row[2] = if k == 0 {
            0.0
        } else {
            scaled(scratch.between[k * n] as u64)
        };
        row[3] = if n > 1 {
            close as f32 / (n - 1) as f32
        } else {
            0.0
        };
    }
}

/// Writes a candidate-centred window of `count` candidates into columns `offset..offset +
/// 2 * VIEW_CELLS` of rows of `stride` values (zeroed by [`write_rows`]): [`VIEW_SIDE`]` x
/// `[`VIEW_SIDE`] blocks of `block x block` cells around each target, in the frame of its
/// reach pose, so that "ahead" is where the agent will look from there. Block `(a, b)` is
/// centred `block * (a - VIEW_RADIUS)` cells ahead of the target and `block * (b -
/// VIEW_RADIUS)` to its right; `a * VIEW_SIDE + b` of the first plane holds the fraction of its
/// cells unseen, of the second the fraction seen blocked or off the canvas (seen traversable
/// cells count in neither).
///
/// With `block = 1` this is the candidate view ([`super::VIEW_FEATURES`]: each value 0 or 1). Why:
/// the 16 features summarise a target's surroundings as counts; how the seen walls and the
/// unseen area lie around it (a doorway into an unseen room, a dead-end corridor, a room
/// nearly seen) is what tells a frontier worth finishing now from one that can wait, and the
/// frame makes the same shape read the same whichever way it faces.
///
/// With `block = `[`COARSE_BLOCK`] it is the coarse view ([`super::COARSE_FEATURES`]): an 11 x 11
/// window holds a FourRooms room, but not the rooms of a large floorplan or the next turns of
/// a maze; at a third of the resolution the same shape reaches three times as far (whether a
/// frontier opens into a big unseen region or onto the map's edge), for as many values.
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_window_rows(
    map: &impl CodeMap,
    count: usize,
    cand: impl Fn(usize) -> CandInfo,
    block: usize,
    stride: usize,
    offset: usize,
    feats: &mut [f32],
) {
    let (r, blk) = (VIEW_RADIUS as i32, block as i32);
    let per_cell = 1.0 / (block * block) as f32;
    for k in 0..count {
        let c = cand(k);
        let (f, rt) = (c.reach.dir.vec(), c.reach.dir.right_vec());
        let row = &mut feats[k * stride + offset..][..2 * VIEW_CELLS];
        for a in 0..VIEW_SIDE {
            for b in 0..VIEW_SIDE {
                let (mut unseen, mut blocked) = (0u32, 0u32);
                for i in -blk / 2..=blk / 2 {
                    let ahead = (a as i32 - r) * blk + i;
                    for j in -blk / 2..=blk / 2 {
                        let right = (b as i32 - r) * blk + j;
                        let p = c.target
                            + Pos::new(ahead * f.x + right * rt.x, ahead * f.y + right * rt.y);
                        match map.code_at(p) {
                            Some(UNSEEN) => unseen += 1,
                            Some(TRAVERSABLE) => {}
                            _ => blocked += 1,
                        }
                    }
                }
                let cell = a * VIEW_SIDE + b;
                row[cell] = unseen as f32 * per_cell;
                row[VIEW_CELLS + cell] = blocked as f32 * per_cell;
            }
        }
    }
}

/// Writes candidate rows of a [`RowLayout`], holding what the optional parts need between
/// decisions (the tour features' BFS buffers), so a decision allocates nothing once warm.
#[derive(Clone, Debug, Default)]
pub struct RowWriter {
    layout: RowLayout,
    tour: TourScratch,
}

impl RowWriter {
    /// A writer of rows of `layout`.
    pub fn new(layout: RowLayout) -> RowWriter {
        RowWriter {
            layout,
            tour: TourScratch::default(),
        }
    }

    /// The rows it writes.
    pub fn layout(&self) -> RowLayout {
        self.layout
    }

    /// Writes the rows of `count` ordered candidates into `feats` (rows of
    /// [`RowLayout::width`] values; the rest of `feats` is zeroed): [`write_rows`], then the
    /// tour features, the candidate view and the coarse view where the layout has them.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn write(
        &mut self,
        map: &impl CodeMap,
        agent: Pose,
        total_frontier: u32,
        reachable: usize,
        count: usize,
        cand: impl Fn(usize) -> CandInfo + Copy,
        feats: &mut [f32],
    ) {
        let stride = self.layout.width();
        write_rows(
            map,
            agent,
            total_frontier,
            reachable,
            count,
            cand,
            stride,
            feats,
        );
        if self.layout.tour {
            write_tour_rows(map, count, cand, &mut self.tour, stride, feats);
        }
        if self.layout.view {
            let at = self.layout.view_offset();
            write_window_rows(map, count, cand, 1, stride, at, feats);
        }
        if self.layout.coarse {
            let at = self.layout.coarse_offset();
            write_window_rows(map, count, cand, COARSE_BLOCK, stride, at, feats);
        }
    }
}
