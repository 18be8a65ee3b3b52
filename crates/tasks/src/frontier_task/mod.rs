//! The frontier-selection global task of DESIGN.md ("Frontier-selection global policy"): one
//! decision picks one of the current frontier clusters, and the pick is executed exactly like a
//! nearest-frontier sub-goal of [`fnav_mapping::EpisodeRunner`].
//!
//! # Candidates
//!
//! At each decision the frontiers are updated with every cluster's target and reach cost
//! ([`Frontiers::update`], one full pose search from the agent). The candidates are the
//! *reachable* clusters, ordered by nearest-frontier's own key: reach cost, then target `(x, y)`
//! (targets are distinct cells, so the order is total). Candidate 0 is therefore always the
//! expert's choice, and a policy that always picks 0 *is* nearest-frontier (a test checks it
//! step for step against the episode runner). With more than `max_candidates` only the first
//! `max_candidates` in that order are kept, so the expert's choice always survives.
//!
//! # Observation
//!
//! `obs = [map planes | candidate rows]` ([`FrontierObsLayout`]), all `f32`, plus a mask:
//!
//! - map planes, channel-major, each `C x C` in the canvas' `[x][y]` order (index
//!   `c * C * C + x * C + y`, world-aligned, start at the centre): 0 seen traversable (free,
//!   goal, open or closed unlocked door), 1 seen blocked (wall, locked door, object), 2 unseen
//!   (exactly one of 0..=2 is 1 per cell), 3 the agent's cell;
//! - `max_candidates` rows of [`CAND_FEATURES`] features, candidate `k` at
//!   `map_len + k * CAND_FEATURES`; rows `k >= count` are all zero and `mask[k]` is false.
//!
//! Features of candidate `k` (of `n` reachable clusters), with `a` the agent's cell, `F`/`R` its
//! heading and right-hand vectors, `t` the cluster's target, `p` its reach pose (on `t` facing an
//! unseen neighbour) and `cost` the pose-space cost of `p` (the sub-goal's plan length in actions).
//! Scales are fixed numbers, not the canvas side, so the same weights read any layout;
//! values are O(1) on MiniGrid-sized layouts and not clipped:
//!
//! | # | feature | why |
//! |---|---------|-----|
//! | 0 | 1 (a real candidate) | tells real rows from padding |
//! | 1 | 1 if `k == 0` (nearest-frontier's pick), else 0 | makes the expert's choice, ties included, one feature |
//! | 2 | `k / n` (cost rank; `n` counts every reachable cluster, before truncation) | |
//! | 3 | `cost / COST_SCALE` | what the sub-goal costs |
//! | 4 | `(cost - min cost) / COST_SCALE` | extra cost over the nearest |
//! | 5 | `(t - a) . F / DIST_SCALE` | target ahead (+) or behind (-) |
//! | 6 | `(t - a) . R / DIST_SCALE` | target to the right (+) or left (-) |
//! | 7 | Euclidean length of `t - a` / `DIST_SCALE` | straight-line distance |
//! | 8 | `(cost - L1(t - a)) / COST_SCALE` (L1: Manhattan length) | detour over the Manhattan distance: turns, walls and doors in between (leaving the room) |
//! | 9 | `size / SIZE_SCALE` | frontier cells in the cluster |
//! | 10 | `size / all frontier cells` | the cluster's share of what is left |
//! | 11 | `view_gain(p, GAIN_VIEW) / (GAIN_VIEW^2 - 1)` | optimistic gain of looking from the reach pose ([`fnav_mapping::explorer::view_gain`]) |
//! | 12 | unseen cells in the `(2 NEAR_RADIUS + 1)^2` window around `t` / window area | unknown right there |
//! | 13 | unseen cells in the `(2 WIDE_RADIUS + 1)^2` window around `t` / window area | unknown in the neighbourhood (a room's worth) |
//! | 14 | seen traversable cells in the wide window / area | known free space around |
//! | 15 | frontier cells (any cluster) in the wide window / area | how much frontier work is left near it |
//!
//! With [`FrontierTaskConfig::tour_features`] every row has four more ([`TOUR_FEATURES`]),
//! computed over the kept candidates with `d(i, j)` the BFS length between two targets over
//! known traversable cells plus one (a turn's worth, as `frontier-tour` counts it), each
//! capped at 64:
//!
//! | # | feature | why |
//! |---|---------|-----|
//! | 16 | `min_j d(k, j) / COST_SCALE` over the other candidates (0 when alone) | isolation: what leaving it costs later |
//! | 17 | (`cost` + the nearest-neighbour path from `t` through all others) minus its minimum over candidates, `/ COST_SCALE` | what nearest-frontier would walk next if nothing new were seen |
//! | 18 | `d(k, 0) / COST_SCALE` (0 for `k = 0`) | how far from nearest-frontier's pick |
//! | 19 | other candidates with `d(k, j) <= 2 WIDE_RADIUS`, over `count - 1` | frontiers in the same region |
//!
//! With [`FrontierTaskConfig::candidate_view`] every row ends with the candidate view
//! ([`VIEW_FEATURES`] values after the features above): the [`VIEW_SIDE`]` x `[`VIEW_SIDE`]
//! cells around the target `t` in the frame of its reach pose `p` (view row `a` lies
//! `a - VIEW_RADIUS` cells ahead of `t` in `p`'s heading, column `b` that many to its right),
//! as two planes: cell `a * VIEW_SIDE + b` of the first is 1 when unseen, of the second 1
//! when seen blocked or off the canvas (0 in both: seen traversable). It is a
//! candidate-centred map: the shape of the walls and the unseen area behind each frontier,
//! which the counts of 12-15 and the map embedding pooled over the canvas do not carry.
//!
//! With [`FrontierTaskConfig::coarse_view`] (and the candidate view) every row ends with the
//! coarse view ([`COARSE_FEATURES`] values): the `33 x 33` cells around `t` in the same frame,
//! as [`COARSE_SIDE`]` x `[`COARSE_SIDE`] blocks of [`COARSE_BLOCK`]` x `[`COARSE_BLOCK`]
//! cells; block `(A, B)` covers the cells `3 (A - 5) - 1 ..= 3 (A - 5) + 1` ahead and
//! `3 (B - 5) - 1 ..= 3 (B - 5) + 1` to the right, and holds the fraction of them unseen (first
//! plane) and seen blocked or off the canvas (second plane). The fine view covers one
//! FourRooms room; the rooms of a 64 x 64 floorplan and the turns of a maze reach past it.
//!
//! [`RowLayout`] names the six row layouts; the width alone tells them apart.
//!
//! Window cells off the canvas count as neither unseen nor seen. Features 1, 2 and 4 make
//! nearest-frontier exactly learnable; 9-15 carry what beating it needs (a small cluster next to
//! much unseen space in the agent's room is worth finishing before a cheap one beyond a door).
//!
//! # Steps and reward
//!
//! [`FrontierTask::step`]`(k)` plans to candidate `k`'s reach pose and executes it with
//! [`Executor::follow`], observing after every action; with [`Replan::Commit`] to the end of
//! the plan (or until the plan is blocked), with [`Replan::OnChange`] until the target stops
//! being a frontier; in both modes until covered or the step budget is spent. The reward is
//! `-(low-level steps of the decision) / step_scale`, so the return is minus the steps to
//! coverage. An episode ends covered, truncated at `max_steps`, or truncated *stuck* when no
//! reachable frontier is left uncovered (rare; counted as truncated so it is never a cheap way
//! out). Everything reuses its buffers: a decision allocates nothing once warmed up.

mod dataset;
mod features;
mod planes;
mod returns;
mod snapshots;

pub use dataset::ImitationSet;
pub use planes::MapPlanes;
pub use returns::{
    OracleTail, ReturnSet, coupled_returns_to_go, mean_returns_to_go, randomised_expert,
    returns_to_go, truncated_returns_to_go,
};

use std::sync::Arc;

use fnav_mapping::{Control, Executor, Frontiers, ObservedMap, PosePlanner, Replan};
use fnav_world::{Action, Layout};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
pub use features::RowWriter;
use features::{CandInfo, cand_of, order_key, write_planes};

/// Map planes: 0 seen traversable, 1 seen blocked, 2 unseen, 3 the agent's cell.
pub const MAP_CHANNELS: usize = 4;
/// The map planes of an unseen cell (plane 2 set): most of any canvas, which the acting
/// kernel of the frontier policy skips (`fnav_learning::nets::FrontierInference`).
pub const UNSEEN_PLANES: [f32; MAP_CHANNELS] = [0.0, 0.0, 1.0, 0.0];
/// Features per candidate (see the module docs); feature 0 is 1.0 for a real candidate.
pub const CAND_FEATURES: usize = 16;
/// Tour features after them with [`FrontierTaskConfig::tour_features`] (16-19).
pub const TOUR_FEATURES: usize = 4;

/// Half side of the candidate view ([`FrontierTaskConfig::candidate_view`]): 11 x 11 cells.
pub const VIEW_RADIUS: usize = 5;
/// Side of the candidate view, `2 VIEW_RADIUS + 1`.
pub const VIEW_SIDE: usize = 2 * VIEW_RADIUS + 1;
/// Cells of the candidate view.
pub const VIEW_CELLS: usize = VIEW_SIDE * VIEW_SIDE;
/// Candidate-view features: an unseen plane and a blocked plane over [`VIEW_CELLS`].
pub const VIEW_FEATURES: usize = 2 * VIEW_CELLS;
/// Side, in cells, of one block of the coarse view ([`FrontierTaskConfig::coarse_view`]).
pub const COARSE_BLOCK: usize = 3;
/// Side of the coarse view in blocks (its window is `COARSE_SIDE * COARSE_BLOCK` = 33 cells).
pub const COARSE_SIDE: usize = VIEW_SIDE;
/// Blocks of the coarse view.
pub const COARSE_CELLS: usize = COARSE_SIDE * COARSE_SIDE;
/// Coarse-view features: the unseen and the blocked fraction of every block.
pub const COARSE_FEATURES: usize = 2 * COARSE_CELLS;

/// What a candidate row holds: the [`CAND_FEATURES`] always, then the [`TOUR_FEATURES`] with
/// `tour`, then the [`VIEW_FEATURES`] with `view`, then the [`COARSE_FEATURES`] with `coarse`
/// (which needs `view`). The width alone tells the six apart ([`RowLayout::of_width`]), which
/// is how a policy file says which rows it reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RowLayout {
    /// The tour features 16-19.
    pub tour: bool,
    /// The candidate-centred view of the map.
    pub view: bool,
    /// The coarse candidate-centred view after it (only with `view`).
    pub coarse: bool,
}

impl RowLayout {
    /// Every layout, narrowest first.
    pub const ALL: [RowLayout; 6] = [
        RowLayout::new(false, false, false),
        RowLayout::new(true, false, false),
        RowLayout::new(false, true, false),
        RowLayout::new(true, true, false),
        RowLayout::new(false, true, true),
        RowLayout::new(true, true, true),
    ];

    const fn new(tour: bool, view: bool, coarse: bool) -> RowLayout {
        RowLayout { tour, view, coarse }
    }

    /// Features per row.
    pub const fn width(self) -> usize {
        self.coarse_offset() + if self.coarse { COARSE_FEATURES } else { 0 }
    }

    /// Column of the first candidate-view feature (the width without the views).
    pub const fn view_offset(self) -> usize {
        CAND_FEATURES + if self.tour { TOUR_FEATURES } else { 0 }
    }

    /// Column of the first coarse-view feature (the width without it).
    pub const fn coarse_offset(self) -> usize {
        self.view_offset() + if self.view { VIEW_FEATURES } else { 0 }
    }

    /// The layout of rows of `width` features; `None` for a width the task never writes.
    pub fn of_width(width: usize) -> Option<RowLayout> {
        Self::ALL.into_iter().find(|l| l.width() == width)
    }

    /// Whether every row of `self` is the first [`Self::width`] values of the same row in
    /// `wider`: its blocks (the 16 features, the tour features, the view, the coarse view)
    /// begin `wider`'s in the same order. A policy trained on `self`'s rows then reads
    /// `wider`'s unchanged when its first layer gets zero weights for the new columns
    /// (`train frontier`'s `init`).
    pub fn is_prefix_of(self, wider: RowLayout) -> bool {
        let blocks = |l: RowLayout| [true, l.tour, l.view, l.coarse];
        let (mine, theirs) = (blocks(self), blocks(wider));
        // Drop `self`'s absent trailing blocks; what is left must be `wider`'s first blocks.
        let used = mine.iter().rposition(|&b| b).map_or(0, |i| i + 1);
        mine[..used] == theirs[..used]
    }

    /// The widths the task writes, for error messages: "16, 20, 258, 262, 500 or 504".
    pub fn widths() -> String {
        let w: Vec<String> = Self::ALL.iter().map(|l| l.width().to_string()).collect();
        format!("{} or {}", w[..w.len() - 1].join(", "), w[w.len() - 1])
    }
}

/// Pose-space cost scale (actions) of features 3, 4 and 8.
pub const COST_SCALE: f32 = 32.0;
/// Distance scale (cells) of features 5-7.
pub const DIST_SCALE: f32 = 16.0;
/// Cluster size scale (cells) of feature 9.
pub const SIZE_SCALE: f32 = 16.0;
/// View side of the gain footprint (feature 11), MiniGrid's default view.
pub const GAIN_VIEW: usize = 7;
/// Half side of the near window (feature 12): 7 x 7.
pub const NEAR_RADIUS: usize = 3;
/// Half side of the wide window (features 13-15): 15 x 15.
pub const WIDE_RADIUS: usize = 7;

/// Where things are in the flat observation (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrontierObsLayout {
    /// Canvas side `C`.
    pub side: usize,
    /// Candidate rows.
    pub max_candidates: usize,
    /// Features per row, a [`RowLayout::width`].
    pub cand_features: usize,
}

impl FrontierObsLayout {
    /// Length of the map planes, `MAP_CHANNELS * C * C`.
    pub fn map_len(&self) -> usize {
        MAP_CHANNELS * self.side * self.side
    }

    /// Length of the candidate rows, `max_candidates * cand_features`.
    pub fn cand_len(&self) -> usize {
        self.max_candidates * self.cand_features
    }

    /// Total observation length.
    pub fn obs_dim(&self) -> usize {
        self.map_len() + self.cand_len()
    }
}

/// Writes the map planes of `map` (side `C = map.side()`) into `out[..MAP_CHANNELS * C * C]`.
///
/// # Panics
/// If `out` is shorter.
pub fn write_map_planes(map: &ObservedMap, out: &mut [f32]) {
    write_planes(map, map.agent().pos, out);
}

/// Writes the candidates of `frontiers` (updated on `map` with every target, i.e.
/// [`Frontiers::update`]): the reachable clusters in nearest-frontier order, at most
/// `max_candidates` (the cheapest). Fills `feats[..max_candidates * F]` (rows past the count
/// zero; `F` is the width of `rows`' [`RowLayout`]), `mask[..max_candidates]` (true for
/// `k < count`) and `cluster_index` (cleared; `cluster_index[k]` is candidate `k`'s index into
/// `frontiers.clusters()`), and returns the count. Allocates nothing once `cluster_index` and
/// `rows` have grown.
///
/// # Panics
/// If `feats` or `mask` is shorter than `max_candidates` rows.
pub fn write_candidates(
    map: &ObservedMap,
    frontiers: &Frontiers,
    max_candidates: usize,
    feats: &mut [f32],
    mask: &mut [bool],
    cluster_index: &mut Vec<usize>,
    rows: &mut RowWriter,
) -> usize {
    cluster_index.clear();
    for k in 0..frontiers.clusters().len() {
        if cand_of(frontiers, k).is_some() {
            cluster_index.push(k);
        }
    }
    let key = |k: &usize| {
        let c = cand_of(frontiers, *k).expect("only reachable clusters are listed");
        order_key(&c, *k)
    };
    cluster_index.sort_unstable_by_key(key);
    let reachable = cluster_index.len();
    cluster_index.truncate(max_candidates);
    let count = cluster_index.len();
    let index = &*cluster_index;
    let cand = |k: usize| -> CandInfo {
        cand_of(frontiers, index[k]).expect("only reachable clusters are listed")
    };
    let stride = rows.layout().width();
    rows.write(
        map,
        map.agent(),
        frontiers.cells().len() as u32,
        reachable,
        count,
        cand,
        &mut feats[..max_candidates * stride],
    );
    for (k, m) in mask[..max_candidates].iter_mut().enumerate() {
        *m = k < count;
    }
    count
}

/// Settings of the frontier-selection task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontierTaskConfig {
    /// MiniGrid env id (default: "MiniGrid-FourRooms-v0").
    pub env: String,
    /// Candidate rows of the observation; more clusters keep the cheapest (default: 32).
    pub max_candidates: usize,
    /// When a sub-goal is abandoned: `commit` runs each plan to its end, `on-change` stops when
    /// the target is no longer a frontier (default: commit).
    pub replan: Replan,
    /// Low-level step budget per episode (default: 2000).
    pub max_steps: u32,
    /// Coverage fraction that ends an episode, in (0, 1] (default: 1.0).
    pub coverage_threshold: f64,
    /// Steps per unit of reward: a decision pays `-steps / step_scale` (default: 100).
    pub step_scale: f32,
    /// Egocentric view side, odd, 3..=31 (default: 7).
    pub view_size: usize,
    /// Append the tour features 16-19 to every candidate row (module docs): BFS lengths
    /// between the candidates, the greedy completion cost, the distance to
    /// nearest-frontier's pick, close neighbours (default: false, the 16 features the shipped
    /// policy reads).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub tour_features: bool,
    /// Append the candidate view to every candidate row ([`VIEW_FEATURES`] values): the
    /// unseen and blocked cells of the `VIEW_SIDE x VIEW_SIDE` window around the target in
    /// the frame of its reach pose (module docs; default: false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub candidate_view: bool,
    /// Append the coarse candidate view after the candidate view ([`COARSE_FEATURES`]
    /// values; needs `candidate_view`): the unseen and the blocked fraction of each
    /// [`COARSE_BLOCK`]` x `[`COARSE_BLOCK`] block of the 33 x 33 cells around the target, in
    /// the same frame, so a row sees the rooms beyond the one the fine view covers (module
    /// docs; default: false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub coarse_view: bool,
}

impl Default for FrontierTaskConfig {
    fn default() -> Self {
        FrontierTaskConfig {
            env: "MiniGrid-FourRooms-v0".into(),
            max_candidates: 32,
            replan: Replan::Commit,
            max_steps: 2000,
            coverage_threshold: 1.0,
            step_scale: 100.0,
            view_size: 7,
            tour_features: false,
            candidate_view: false,
            coarse_view: false,
        }
    }
}

impl FrontierTaskConfig {
    /// What a candidate row holds (`tour_features`, `candidate_view`, `coarse_view`).
    pub fn row_layout(&self) -> RowLayout {
        RowLayout {
            tour: self.tour_features,
            view: self.candidate_view,
            coarse: self.coarse_view,
        }
    }

    /// Features per candidate row, [`RowLayout::width`] of [`Self::row_layout`].
    pub fn cand_features(&self) -> usize {
        self.row_layout().width()
    }

    /// Checks every field's range, naming the field on failure (the env id is checked by
    /// [`FrontierTask::new`] when it builds it).
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        if !(1..=4096).contains(&self.max_candidates) {
            return bad(format!(
                "max_candidates = {} must be in 1..=4096",
                self.max_candidates
            ));
        }
        if self.max_steps == 0 {
            return bad("max_steps must be at least 1".into());
        }
        if !(self.coverage_threshold > 0.0 && self.coverage_threshold <= 1.0) {
            return bad(format!(
                "coverage_threshold = {} must be in (0, 1]",
                self.coverage_threshold
            ));
        }
        if !(self.step_scale.is_finite() && self.step_scale > 0.0) {
            return bad(format!(
                "step_scale = {} must be finite and > 0",
                self.step_scale
            ));
        }
        if self.view_size.is_multiple_of(2) || !(3..=31).contains(&self.view_size) {
            return bad(format!(
                "view_size = {} must be odd and in 3..=31",
                self.view_size
            ));
        }
        if self.coarse_view && !self.candidate_view {
            return bad(
                "coarse_view = true needs candidate_view = true (it follows the \
                        candidate view in each row)"
                    .into(),
            );
        }
        Ok(())
    }
}

/// What one decision did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontierStep {
    /// Low-level steps it took.
    pub steps: u32,
    /// `-steps / step_scale`.
    pub reward: f32,
    /// The episode ended covered.
    pub covered: bool,
    /// The episode ended uncovered: step budget spent, or no reachable frontier left.
    pub truncated: bool,
}

/// The frontier-selection RL problem on one layout (see the module docs).
#[derive(Clone, Debug)]
pub struct FrontierTask {
    cfg: FrontierTaskConfig,
    exec: Executor,
    planner: PosePlanner,
    frontiers: Frontiers,
    plan: Vec<Action>,
    feats: Vec<f32>,
    mask: Vec<bool>,
    cluster_index: Vec<usize>,
    /// Writes the candidate rows (their layout, the tour features' scratch).
    rows: RowWriter,
    count: usize,
    decisions: u32,
    stuck: bool,
    /// The candidates picked this episode, in order: with the seed they replay the state.
    picks: Vec<u32>,
}

impl FrontierTask {
    /// A task on the config's env (validated); call [`FrontierTask::reset`] first.
    pub fn new(cfg: FrontierTaskConfig) -> Result<FrontierTask> {
        cfg.validate()?;
        let layout = fnav_world::make(&cfg.env).map_err(fnav_mapping::Error::from)?;
        FrontierTask::with_layout(cfg, layout)
    }

    /// A task on an explicit layout (a text map, another env); `cfg.env` is not used to build it.
    pub fn with_layout(cfg: FrontierTaskConfig, layout: Arc<dyn Layout>) -> Result<FrontierTask> {
        cfg.validate()?;
        let exec = Executor::new(layout, cfg.view_size)?;
        let m = cfg.max_candidates;
        Ok(FrontierTask {
            exec,
            planner: PosePlanner::new(),
            frontiers: Frontiers::new(),
            plan: Vec::with_capacity(256),
            feats: vec![0.0; m * cfg.cand_features()],
            mask: vec![false; m],
            cluster_index: Vec::with_capacity(m.max(64)),
            rows: RowWriter::new(cfg.row_layout()),
            count: 0,
            decisions: 0,
            stuck: false,
            picks: Vec::new(),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FrontierTaskConfig {
        &self.cfg
    }

    /// The observation layout (the canvas side is fixed by the layout's world size).
    pub fn layout(&self) -> FrontierObsLayout {
        FrontierObsLayout {
            side: self.exec.map().side(),
            max_candidates: self.cfg.max_candidates,
            cand_features: self.cfg.cand_features(),
        }
    }

    /// Starts episode `seed` (layout seed, DESIGN.md) and prepares its first decision.
    pub fn reset(&mut self, seed: u64) {
        self.exec.reset(seed);
        self.decisions = 0;
        self.stuck = false;
        self.picks.clear();
        self.prepare();
    }

    /// The current episode as its seed and the candidates picked so far.
    pub fn episode_log(&self) -> (u64, &[u32]) {
        (self.exec.seed(), &self.picks)
    }

    /// Rebuilds the state of an episode from its [`episode_log`](Self::episode_log): a reset
    /// with `seed`, then every pick again (the task is deterministic).
    pub fn replay(&mut self, seed: u64, picks: &[u32]) -> Result<()> {
        self.reset(seed);
        for &k in picks {
            self.step(k as usize)?;
        }
        Ok(())
    }

    /// Computes the frontiers and candidates of the next decision (none once done).
    fn prepare(&mut self) {
        self.count = 0;
        self.cluster_index.clear();
        if self.covered() || self.exec.steps() >= self.cfg.max_steps {
            self.feats.fill(0.0);
            self.mask.fill(false);
            return;
        }
        self.frontiers.update(self.exec.map(), &mut self.planner);
        self.count = write_candidates(
            self.exec.map(),
            &self.frontiers,
            self.cfg.max_candidates,
            &mut self.feats,
            &mut self.mask,
            &mut self.cluster_index,
            &mut self.rows,
        );
        self.stuck = self.count == 0;
    }

    /// Writes the observation of the current decision into `obs` (length
    /// [`FrontierObsLayout::obs_dim`]) and `mask` (`max_candidates`); returns the number of
    /// candidates (0 once the episode is done).
    ///
    /// # Panics
    /// If `obs` or `mask` is shorter than the layout says.
    pub fn write_obs(&mut self, obs: &mut [f32], mask: &mut [bool]) -> usize {
        let l = self.layout();
        write_map_planes(self.exec.map(), &mut obs[..l.map_len()]);
        obs[l.map_len()..l.obs_dim()].copy_from_slice(&self.feats);
        mask[..l.max_candidates].copy_from_slice(&self.mask);
        self.count
    }

    /// Candidates of the current decision.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Index into [`FrontierTask::frontiers`]' clusters of each candidate of the current
    /// decision.
    pub fn cluster_index(&self) -> &[usize] {
        &self.cluster_index
    }

    /// Executes candidate `k` of the current decision (see the module docs) and prepares the
    /// next one. Errors when `k >= count` or the episode is over (the task is unchanged).
    pub fn step(&mut self, k: usize) -> Result<FrontierStep> {
        if self.done() {
            return Err(Error::Config(format!(
                "frontier task: step({k}) after the episode ended; reset first"
            )));
        }
        if k >= self.count {
            return Err(Error::Config(format!(
                "frontier task: candidate {k} does not exist (this decision has {})",
                self.count
            )));
        }
        self.picks.push(k as u32);
        let c = self.frontiers.clusters()[self.cluster_index[k]];
        let (Some(target), Some(reach)) = (c.target, c.reach) else {
            unreachable!("candidates are reachable clusters");
        };
        let before = self.exec.steps();
        if !self.planner.path(reach, &mut self.plan) || self.plan.is_empty() {
            // The episode runner stops here as stuck; so does the task.
            self.stuck = true;
            self.count = 0;
            self.mask.fill(false);
            self.feats.fill(0.0);
            return Ok(FrontierStep {
                steps: 0,
                reward: 0.0,
                covered: false,
                truncated: true,
            });
        }
        self.decisions += 1;
        let threshold = self.cfg.coverage_threshold;
        let max_steps = self.cfg.max_steps;
        let on_change = self.cfg.replan == Replan::OnChange;
        self.exec.follow(&self.plan, |e, _| {
            if e.coverage().fraction() >= threshold
                || e.steps() >= max_steps
                || (on_change && !e.map().is_frontier(target))
            {
                Control::Stop
            } else {
                Control::Continue
            }
        });
        let steps = self.exec.steps() - before;
        self.prepare();
        let covered = self.covered();
        Ok(FrontierStep {
            steps,
            reward: -(steps as f32) / self.cfg.step_scale,
            covered,
            truncated: !covered && self.done(),
        })
    }

    /// The executor (world, observed map, coverage) of the current episode.
    pub fn executor(&self) -> &Executor {
        &self.exec
    }

    /// The frontiers of the current decision (every target and reach cost).
    pub fn frontiers(&self) -> &Frontiers {
        &self.frontiers
    }

    /// Low-level steps taken this episode.
    pub fn steps(&self) -> u32 {
        self.exec.steps()
    }

    /// Decisions executed this episode.
    pub fn decisions(&self) -> u32 {
        self.decisions
    }

    /// Whether coverage reached the threshold.
    pub fn covered(&self) -> bool {
        self.exec.coverage().fraction() >= self.cfg.coverage_threshold
    }

    /// Whether the episode ended because no reachable frontier was left.
    pub fn stuck(&self) -> bool {
        self.stuck
    }

    /// Whether the episode is over (covered, budget spent, or stuck).
    pub fn done(&self) -> bool {
        self.covered() || self.exec.steps() >= self.cfg.max_steps || self.stuck
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_mapping::Pose;
    use fnav_world::Pos;

    /// Every feature recomputed from the map's own API (no shared helper) for many decisions.
    #[test]
    fn features_match_an_independent_computation() {
        let mut t = FrontierTask::new(FrontierTaskConfig::default()).unwrap();
        let l = t.layout();
        let mut obs = vec![0.0; l.obs_dim()];
        let mut mask = vec![false; l.max_candidates];
        let mut checked = 0;
        for seed in [100000, 100001, 100002] {
            t.reset(seed);
            let mut pick = 0usize;
            while !t.done() {
                let n = t.write_obs(&mut obs, &mut mask);
                let m = t.executor().map();
                let a = m.agent();
                // Map planes.
                let side = m.side();
                let cells = side * side;
                for i in 0..cells {
                    let p = m.pos(i);
                    let want = [
                        m.is_seen(p) && m.passage_at(p).traversable(),
                        m.is_seen(p) && !m.passage_at(p).traversable(),
                        !m.is_seen(p),
                        p == a.pos,
                    ];
                    for (c, w) in want.into_iter().enumerate() {
                        assert_eq!(obs[c * cells + i], w as u32 as f32, "cell {p:?} ch {c}");
                    }
                }
                let total = t.frontiers().cells().len() as f32;
                let cl = t.frontiers().clusters();
                let brute_n = cl.iter().filter(|c| c.reach.is_some()).count();
                let min = t.frontiers().clusters()[t.cluster_index()[0]].reach_cost;
                for k in 0..n {
                    let c = t.frontiers().clusters()[t.cluster_index()[k]];
                    let (tg, r) = (c.target.unwrap(), c.reach.unwrap());
                    let row = &obs[l.map_len() + k * CAND_FEATURES..][..CAND_FEATURES];
                    let d = tg - a.pos;
                    let (f, rv) = (a.dir.vec(), a.dir.right_vec());
                    let along = (d.x * f.x + d.y * f.y) as f32;
                    let across = (d.x * rv.x + d.y * rv.y) as f32;
                    // The 7x7 view's footprint at the reach pose, by hand: 0..=6 cells ahead,
                    // -3..=3 to the right, the pose's own cell excluded; unseen canvas cells.
                    let footprint_gain = |r: Pose| {
                        let (f, rt) = (r.dir.vec(), r.dir.right_vec());
                        let mut n = 0u32;
                        for ahead in 0..=6 {
                            for right in -3..=3 {
                                if (ahead, right) == (0, 0) {
                                    continue;
                                }
                                let p = r.pos
                                    + Pos::new(
                                        ahead * f.x + right * rt.x,
                                        ahead * f.y + right * rt.y,
                                    );
                                n += (m.index(p).is_some() && !m.is_seen(p)) as u32;
                            }
                        }
                        n
                    };
                    let count = |rad: i32, pred: &dyn Fn(Pos) -> bool| {
                        let mut s = 0;
                        for x in -rad..=rad {
                            for y in -rad..=rad {
                                let p = tg + Pos::new(x, y);
                                s += (m.index(p).is_some() && pred(p)) as u32;
                            }
                        }
                        s as f32 / ((2 * rad + 1) * (2 * rad + 1)) as f32
                    };
                    let want = [
                        1.0,
                        (k == 0) as u32 as f32,
                        k as f32 / brute_n as f32,
                        c.reach_cost as f32 / 32.0,
                        (c.reach_cost - min) as f32 / 32.0,
                        along / 16.0,
                        across / 16.0,
                        (along * along + across * across).sqrt() / 16.0,
                        (c.reach_cost as f32 - (d.x.abs() + d.y.abs()) as f32) / 32.0,
                        c.size as f32 / 16.0,
                        c.size as f32 / total,
                        footprint_gain(r) as f32 / 48.0,
                        count(3, &|p| !m.is_seen(p)),
                        count(7, &|p| !m.is_seen(p)),
                        count(7, &|p| m.is_seen(p) && m.passage_at(p).traversable()),
                        count(7, &|p| m.is_frontier(p)),
                    ];
                    assert_eq!(row, &want[..], "seed {seed} candidate {k}");
                    assert!(row.iter().all(|v| v.abs() <= 4.0), "O(1): {row:?}");
                    checked += 1;
                }
                // Alternate picks so later decisions are not only nearest-frontier's.
                pick += 1;
                t.step(pick % n).unwrap();
            }
        }
        assert!(checked > 100, "{checked}");
    }

    /// Runs a task of `cfg` beside the plain task (16 features a row) on `seeds`, both taking
    /// candidate `i % n` at the `i`-th decision of an episode (`i` from 1, so later decisions
    /// are not only nearest-frontier's), and checks at every decision that they have the same
    /// candidates and that each row's first 16 features are the plain task's, bit for bit.
    /// `check(seed, task, extra)` gets the rest of the rows: `extra[k]` is candidate `k`'s
    /// columns after the 16. Returns the number of rows checked.
    fn beside_plain(
        cfg: FrontierTaskConfig,
        seeds: &[u64],
        mut check: impl FnMut(u64, &FrontierTask, &[&[f32]]),
    ) -> usize {
        let mut t = FrontierTask::new(cfg).unwrap();
        let mut plain = FrontierTask::new(FrontierTaskConfig::default()).unwrap();
        let (l, lp) = (t.layout(), plain.layout());
        let mut obs = vec![0.0; l.obs_dim()];
        let mut obs_p = vec![0.0; lp.obs_dim()];
        let mut mask = vec![false; l.max_candidates];
        let mut checked = 0;
        for &seed in seeds {
            t.reset(seed);
            plain.reset(seed);
            let mut pick = 0usize;
            while !t.done() {
                let n = t.write_obs(&mut obs, &mut mask);
                assert_eq!(plain.write_obs(&mut obs_p, &mut mask), n);
                let rows: Vec<&[f32]> = (0..n)
                    .map(|k| &obs[l.map_len() + k * l.cand_features..][..l.cand_features])
                    .collect();
                for (k, row) in rows.iter().enumerate() {
                    let row_p = &obs_p[lp.map_len() + k * 16..][..16];
                    assert_eq!(
                        &row[..16],
                        row_p,
                        "seed {seed} candidate {k}: base features"
                    );
                }
                let extra: Vec<&[f32]> = rows.iter().map(|r| &r[16..]).collect();
                check(seed, &t, &extra);
                checked += n;
                pick += 1;
                let k = pick % n;
                t.step(k).unwrap();
                plain.step(k).unwrap();
            }
        }
        checked
    }

    /// The candidate view recomputed independently: each cell's world offset by turning the
    /// east-facing frame `(ahead, right) = (x, y)` clockwise once per step of the reach
    /// heading's index (MiniGrid's 0 east, 1 south, 2 west, 3 north), read with the observed
    /// map's own accessors. The cell straight ahead of the target is unseen (the reach pose
    /// faces an unseen neighbour) and the target itself seen traversable, which pins the
    /// frame; the first 16 features are the plain task's, bit for bit.
    #[test]
    fn candidate_view_matches_an_independent_computation() {
        for coarse_view in [false, true] {
            check_candidate_view(FrontierTaskConfig {
                candidate_view: true,
                coarse_view,
                ..FrontierTaskConfig::default()
            });
        }
    }

    fn check_candidate_view(cfg: FrontierTaskConfig) {
        assert_eq!(
            cfg.cand_features(),
            16 + 242 + if cfg.coarse_view { 242 } else { 0 }
        );
        assert_eq!(
            RowLayout::of_width(cfg.cand_features()),
            Some(cfg.row_layout())
        );
        let (mut headings, mut blocked, mut unseen) = ([0usize; 4], 0, 0);
        let checked = beside_plain(cfg, &[100000, 100001, 100002], |seed, t, extra| {
            let m = t.executor().map();
            for (k, row) in extra.iter().enumerate() {
                let view = &row[..242];
                let c = t.frontiers().clusters()[t.cluster_index()[k]];
                let (target, reach) = (c.target.unwrap(), c.reach.unwrap());
                let turns = reach.dir as u32;
                headings[turns as usize] += 1;
                for a in 0..11i32 {
                    for b in 0..11i32 {
                        let (mut x, mut y) = (a - 5, b - 5);
                        for _ in 0..turns {
                            (x, y) = (-y, x);
                        }
                        let p = Pos::new(target.x + x, target.y + y);
                        let on = p.x >= 0
                            && p.y >= 0
                            && (p.x as usize) < m.side()
                            && (p.y as usize) < m.side();
                        let want_unseen = on && !m.is_seen(p);
                        let want_blocked = !on || (m.is_seen(p) && !m.passage_at(p).traversable());
                        let cell = (a * 11 + b) as usize;
                        assert_eq!(
                            (view[cell], view[121 + cell]),
                            (want_unseen as u8 as f32, want_blocked as u8 as f32),
                            "seed {seed} candidate {k} cell ({a}, {b})"
                        );
                        unseen += want_unseen as usize;
                        blocked += want_blocked as usize;
                    }
                }
                // The target, then the unseen cell its reach pose faces.
                assert_eq!((view[5 * 11 + 5], view[121 + 5 * 11 + 5]), (0.0, 0.0));
                assert_eq!(view[6 * 11 + 5], 1.0, "seed {seed} candidate {k}");
            }
        });
        assert!(checked > 100, "{checked}");
        assert!(
            headings.iter().all(|&h| h > 5),
            "every heading: {headings:?}"
        );
        assert!(
            unseen > 1000 && blocked > 1000,
            "{unseen} unseen, {blocked} blocked"
        );
    }

    /// The coarse view recomputed independently: the same frame turns as in
    /// [`candidate_view_matches_an_independent_computation`], every cell of the 33 x 33 window
    /// read with the observed map's accessors and counted into its block; its centre block is
    /// the fine view's centre 3 x 3 cells (the fine view before it is checked by
    /// `candidate_view_matches_an_independent_computation`, in this layout too).
    #[test]
    fn coarse_view_matches_an_independent_computation() {
        let cfg = FrontierTaskConfig {
            candidate_view: true,
            coarse_view: true,
            ..FrontierTaskConfig::default()
        };
        assert_eq!(cfg.cand_features(), 16 + 242 + 242);
        assert_eq!(
            RowLayout::of_width(cfg.cand_features()),
            Some(cfg.row_layout())
        );
        let (mut fractional, mut off_canvas) = (0usize, 0usize);
        let checked = beside_plain(cfg, &[100000, 100001, 100002], |seed, t, extra| {
            let m = t.executor().map();
            let side = m.side() as i32;
            for (k, row) in extra.iter().enumerate() {
                assert_eq!(row.len(), 242 + 242);
                let (view, coarse) = row.split_at(242);
                let c = t.frontiers().clusters()[t.cluster_index()[k]];
                let (target, reach) = (c.target.unwrap(), c.reach.unwrap());
                let turns = reach.dir as u32;
                let (mut unseen, mut blocked) = ([0u32; 121], [0u32; 121]);
                for x0 in -16..=16i32 {
                    for y0 in -16..=16i32 {
                        let (mut x, mut y) = (x0, y0);
                        for _ in 0..turns {
                            (x, y) = (-y, x);
                        }
                        let p = Pos::new(target.x + x, target.y + y);
                        let on = p.x >= 0 && p.y >= 0 && p.x < side && p.y < side;
                        let block = ((x0 + 16) / 3 * 11 + (y0 + 16) / 3) as usize;
                        if !on {
                            off_canvas += 1;
                            blocked[block] += 1;
                        } else if !m.is_seen(p) {
                            unseen[block] += 1;
                        } else if !m.passage_at(p).traversable() {
                            blocked[block] += 1;
                        }
                    }
                }
                for b in 0..121 {
                    assert_eq!(
                        (coarse[b], coarse[121 + b]),
                        (unseen[b] as f32 / 9.0, blocked[b] as f32 / 9.0),
                        "seed {seed} candidate {k} block {b}"
                    );
                    fractional += (unseen[b] % 9 != 0) as usize;
                }
                // The centre block is the fine view's centre 3 x 3.
                let centre = |plane: usize| -> f32 {
                    (4..=6)
                        .flat_map(|a| (4..=6).map(move |b| view[plane * 121 + a * 11 + b]))
                        .sum()
                };
                assert_eq!(coarse[60] * 9.0, centre(0), "seed {seed} candidate {k}");
                assert_eq!(
                    coarse[121 + 60] * 9.0,
                    centre(1),
                    "seed {seed} candidate {k}"
                );
            }
        });
        assert!(checked > 100, "{checked}");
        assert!(
            fractional > 500 && off_canvas > 1000,
            "{fractional} fractional blocks, {off_canvas} cells off the canvas"
        );
    }

    /// Features 16-19 (the tour features) recomputed independently: BFS lengths from the
    /// mapping crate's distance field over the plan grid (free cells and doors, as
    /// `frontier-tour` measures), the greedy completion by an explicit nearest-neighbour walk.
    /// The first 16 features are the plain task's, bit for bit.
    #[test]
    fn tour_features_match_an_independent_computation() {
        use fnav_mapping::distance_field::DistanceField;
        use fnav_mapping::traversable::Passage;
        let cfg = FrontierTaskConfig {
            tour_features: true,
            ..FrontierTaskConfig::default()
        };
        assert_eq!(cfg.cand_features(), 20);
        let mut field = DistanceField::new();
        let mut nonzero = [0usize; 4];
        let seeds = [100000, 100001, 100002, 100003];
        let checked = beside_plain(cfg, &seeds, |seed, t, extra| {
            let n = extra.len();
            let m = t.executor().map();
            let targets: Vec<Pos> = (0..n)
                .map(|k| {
                    t.frontiers().clusters()[t.cluster_index()[k]]
                        .target
                        .unwrap()
                })
                .collect();
            let costs: Vec<u64> = (0..n)
                .map(|k| t.frontiers().clusters()[t.cluster_index()[k]].reach_cost as u64)
                .collect();
            let mut between = vec![0u64; n * n];
            for i in 0..n {
                field.compute(m.plan_grid(), &[targets[i]], |p| {
                    p == Passage::Free || p == Passage::Door
                });
                for j in 0..n {
                    if i != j {
                        between[i * n + j] = field.get(targets[j]).unwrap() as u64 + 1;
                    }
                }
            }
            let greedy: Vec<u64> = (0..n)
                .map(|s| {
                    let mut left: Vec<usize> = (0..n).filter(|&j| j != s).collect();
                    let (mut cur, mut total) = (s, costs[s]);
                    while !left.is_empty() {
                        let (at, &j) = left
                            .iter()
                            .enumerate()
                            .min_by_key(|&(_, &j)| (between[cur * n + j], j))
                            .unwrap();
                        total += between[cur * n + j];
                        cur = j;
                        left.remove(at);
                    }
                    total
                })
                .collect();
            let best = *greedy.iter().min().unwrap();
            for (k, tour) in extra.iter().enumerate() {
                let others: Vec<u64> = (0..n)
                    .filter(|&j| j != k)
                    .map(|j| between[k * n + j])
                    .collect();
                let want = [
                    others.iter().min().map_or(0.0, |&d| d as f32 / 32.0),
                    (greedy[k] - best) as f32 / 32.0,
                    if k == 0 {
                        0.0
                    } else {
                        between[k * n] as f32 / 32.0
                    },
                    if n > 1 {
                        others.iter().filter(|&&d| d <= 14).count() as f32 / (n - 1) as f32
                    } else {
                        0.0
                    },
                ];
                assert_eq!(*tour, &want[..], "seed {seed} candidate {k}");
                for (c, v) in nonzero.iter_mut().zip(&want) {
                    *c += (*v != 0.0) as usize;
                }
            }
        });
        assert!(checked > 100, "{checked}");
        assert!(
            nonzero.iter().all(|&c| c > 20),
            "every tour feature varies: {nonzero:?}"
        );
    }

    #[test]
    fn buffers_stop_growing_once_warmed_up() {
        let mut t = FrontierTask::new(FrontierTaskConfig::default()).unwrap();
        let l = t.layout();
        let mut obs = vec![0.0; l.obs_dim()];
        let mut mask = vec![false; l.max_candidates];
        let caps = |t: &FrontierTask| {
            (
                t.plan.capacity(),
                t.feats.capacity(),
                t.mask.capacity(),
                t.cluster_index.capacity(),
            )
        };
        let run = |t: &mut FrontierTask, obs: &mut [f32], mask: &mut [bool], seed| {
            t.reset(seed);
            while !t.done() {
                t.write_obs(obs, mask);
                t.step(0).unwrap();
            }
        };
        for seed in 0..20 {
            run(&mut t, &mut obs, &mut mask, seed);
        }
        let warm = caps(&t);
        for seed in 0..20 {
            run(&mut t, &mut obs, &mut mask, seed);
        }
        assert_eq!(caps(&t), warm);
    }

    #[test]
    fn config_defaults_parse_and_validate() {
        let c = FrontierTaskConfig::default();
        c.validate().unwrap();
        assert_eq!(c.replan, Replan::Commit);
        let s = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<FrontierTaskConfig>(&s).unwrap(), c);
        let p: FrontierTaskConfig = serde_json::from_str(r#"{"replan": "on-change"}"#).unwrap();
        assert_eq!((p.replan, p.max_candidates), (Replan::OnChange, 32));
        assert!(serde_json::from_str::<FrontierTaskConfig>(r#"{"max_cand": 3}"#).is_err());
        for bad in [
            FrontierTaskConfig {
                max_candidates: 0,
                ..c.clone()
            },
            FrontierTaskConfig {
                max_steps: 0,
                ..c.clone()
            },
            FrontierTaskConfig {
                step_scale: 0.0,
                ..c.clone()
            },
            FrontierTaskConfig {
                coverage_threshold: 1.5,
                ..c.clone()
            },
            FrontierTaskConfig {
                view_size: 4,
                ..c.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        let e = FrontierTask::new(FrontierTaskConfig {
            env: "MiniGrid-Nope-v0".into(),
            ..c
        });
        assert!(e.is_err());
    }

    #[test]
    fn layout_lengths() {
        let l = FrontierObsLayout {
            side: 40,
            max_candidates: 32,
            cand_features: 16,
        };
        assert_eq!(l.map_len(), 4 * 1600);
        assert_eq!(l.cand_len(), 32 * 16);
        assert_eq!(l.obs_dim(), 6400 + 512);
        let l = FrontierObsLayout {
            cand_features: 20,
            ..l
        };
        assert_eq!(l.obs_dim(), 6400 + 640);
    }
}
