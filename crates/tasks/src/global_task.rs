//! The global policy task of DESIGN.md ("Global policy task"): one decision is one *proposal* of
//! a sub-goal cell; the pose-space path to it is executed step by step with observation.
//!
//! Action: `(u, v)` in `[-1, 1]^2` (clipped), mapped to polar coordinates in the agent's frame:
//! `r = (u + 1) / 2 * r_max`, `theta = v * pi`, proposed cell
//! `g = a + r * (cos(theta) * F + sin(theta) * R)` (F heading, `R = (-F.y, F.x)`), each
//! coordinate rounded half away from zero. A proposal off the canvas, onto a cell that is not
//! seen-traversable, onto the agent's own cell, or cut off on the observed map is *wasted* (the
//! agent does not move); otherwise it is *used* and the path is executed (replanning when a newly
//! seen cell blocks it) until the agent stands on `g` or the map is covered.
//!
//! Observation (compact, documented in [`GlobalObs`]): two one-hot channels per cell (free,
//! obstacle; unseen is both 0) in the `world` frame (the paper's `C x C` canvas) or the `agent`
//! frame (a window of side `2 * r_max + 1` centred on the agent and rotated to its heading,
//! which holds every cell a proposal can reach), plus scalars: the agent's canvas position and
//! heading (one-hot) in the world frame, and the last [`HISTORY`] proposals with a used/wasted
//! flag each (the paper's "previous history of actions").

use std::sync::Arc;

use fnav_mapping::network_input::agent_frame_cell;
use fnav_mapping::{Control, Executor, NavEnd, ObservedMap, Passage, Pose, PosePlanner};
use fnav_world::{Action, Layout, Pos};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Proposals remembered in the observation.
pub const HISTORY: usize = 4;

/// Scalars of the wasted-proposal streak `k` (when `waste_streak` is on): the five low bits
/// of `k` and `min(k, 32) / 32`.
pub const STREAK_SCALARS: usize = 6;

/// Which reward the task pays (DESIGN.md, normalised so the terms are comparable).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GlobalReward {
    /// `1 - 0.9 * proposals / max_proposals` on coverage, else 0.
    Sparse,
    /// Per proposal: `-(|g - a| / r_max)^2` onto an unseen cell, `-0.1` for any other wasted
    /// proposal, newly seen reachable / all reachable for a used one; on coverage
    /// `B - proposals / max_proposals` instead.
    Dense,
}

/// The observation frame (DESIGN.md "Network input").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GlobalFrame {
    /// The canvas as is (the paper's).
    World,
    /// A window centred on the agent, rotated to its heading (the polar action's frame).
    Agent,
}

/// Settings of the global task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalConfig {
    /// MiniGrid id of the layouts (default: "MiniGrid-FourRooms-v0").
    pub env_id: String,
    /// Reward (default: sparse).
    pub reward: GlobalReward,
    /// Observation frame (default: world).
    pub frame: GlobalFrame,
    /// Largest proposal radius in cells (default: 19).
    pub r_max: f64,
    /// Proposals per episode at most (default: 1000).
    pub max_proposals: u32,
    /// Coverage fraction that ends an episode (default: 1.0).
    pub coverage_threshold: f64,
    /// Coverage bonus `B` of the dense reward (default: 2.0).
    pub dense_bonus: f64,
    /// Dense penalty of a wasted proposal that is not onto an unseen cell (default: 0.1).
    pub dense_waste_penalty: f64,
    /// How a cell is encoded in the observation (default: two-channel, the layout older
    /// checkpoints were trained on).
    pub cells: CellEncoding,
    /// Append the wasted-proposal streak to the observation ([`GlobalObs`]): without it, a
    /// deterministic policy whose proposal is wasted sees the same observation again once its
    /// history is full of that proposal, and repeats it to the cap (DESIGN.md). With it, the
    /// observation keeps changing while the streak lasts, so a policy can learn to move on
    /// (default: false, as older checkpoints).
    pub waste_streak: bool,
    /// With `waste_streak`: the streak counts every proposal after which no canvas cell was
    /// newly seen (the wasted ones, and used ones that revealed nothing), not only wasted ones.
    /// A deterministic policy can also loop through *used* proposals, shuttling between seen
    /// cells (measured: about half of its stuck episodes); this keeps its observation changing
    /// then too (default: false).
    pub streak_no_gain: bool,
    /// How a sampled action `(u, v)` outside `[-1, 1]` becomes a proposal (default: clamp,
    /// as older checkpoints).
    pub polar: PolarAction,
}

/// How the raw Gaussian action `(u, v)` is brought into `[-1, 1]^2` before [`polar_cell`].
///
/// Clamping piles all the mass beyond `|v| > 1` on "straight behind" and all of `u < -1` on
/// radius 0, the agent's own cell, a proposal that is always wasted: at the initial std 1
/// about 16% of samples (issue 12). Wrapping treats the angle as the circle it is (`v` and
/// `v + 2` propose the same direction) and folds the radius back at its ends, so no value
/// of the action is special and nearby actions propose nearby cells.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolarAction {
    /// `u` and `v` clipped to `[-1, 1]` (the paper's and older checkpoints').
    #[default]
    Clamp,
    /// `v` wrapped onto `[-1, 1)` (the angle is periodic), `u` reflected at -1 and 1.
    Wrap,
}

impl PolarAction {
    /// `(u, v)` in `[-1, 1]^2` (a NaN stays NaN: [`polar_cell`] then proposes the agent's
    /// own cell, a wasted proposal, as before).
    pub fn fold(self, u: f64, v: f64) -> (f64, f64) {
        match self {
            PolarAction::Clamp => (u.clamp(-1.0, 1.0), v.clamp(-1.0, 1.0)),
            PolarAction::Wrap => {
                // Triangle wave of period 4 through (-1, -1), (1, 1), (3, -1).
                let t = (u + 1.0).rem_euclid(4.0);
                let u = if t > 2.0 { 3.0 - t } else { t - 1.0 };
                let v = (v + 1.0).rem_euclid(2.0) - 1.0;
                (u, v)
            }
        }
    }
}

/// Cell encoding of the observation (DESIGN.md "Network input": one value or a few one-hot
/// channels per cell).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CellEncoding {
    /// Two one-hot channels: seen free, seen obstacle (unseen: both 0).
    TwoChannel,
    /// One value per cell: +1 seen free, -1 seen obstacle, 0 unseen. Half the input of
    /// two-channel, so half the cost of the network's first layer, which dominates training.
    Signed,
}

impl Default for GlobalConfig {
    fn default() -> Self {
        GlobalConfig {
            env_id: "MiniGrid-FourRooms-v0".into(),
            reward: GlobalReward::Sparse,
            frame: GlobalFrame::World,
            r_max: 19.0,
            max_proposals: 1000,
            coverage_threshold: 1.0,
            dense_bonus: 2.0,
            dense_waste_penalty: 0.1,
            cells: CellEncoding::TwoChannel,
            waste_streak: false,
            streak_no_gain: false,
            polar: PolarAction::Clamp,
        }
    }
}

impl GlobalConfig {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        if !(self.r_max >= 1.0 && self.r_max <= 200.0) {
            return bad(format!("r_max must be in 1..=200, got {}", self.r_max));
        }
        if self.max_proposals == 0 {
            return bad("max_proposals must be at least 1".into());
        }
        if !(self.coverage_threshold > 0.0 && self.coverage_threshold <= 1.0) {
            return bad(format!(
                "coverage_threshold must be in (0, 1], got {}",
                self.coverage_threshold
            ));
        }
        if !self.dense_bonus.is_finite() || !self.dense_waste_penalty.is_finite() {
            return bad("dense_bonus and dense_waste_penalty must be finite".into());
        }
        if self.streak_no_gain && !self.waste_streak {
            return bad(
                "streak_no_gain needs waste_streak = true (it changes what the streak counts)"
                    .into(),
            );
        }
        fnav_world::make(&self.env_id).map_err(|e| Error::Config(e.to_string()))?;
        Ok(())
    }
}

/// Why a proposal was wasted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Waste {
    /// Outside the canvas.
    OffCanvas,
    /// Onto a cell never seen.
    Unseen,
    /// Onto a seen cell that is not traversable (wall, locked door, object).
    Obstacle,
    /// Onto the agent's own cell.
    OwnCell,
    /// Seen and traversable but not connected to the agent on the observed map.
    CutOff,
}

/// What one proposal did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProposalOutcome {
    /// The proposed canvas cell.
    pub target: Pos,
    /// `None` if used, else why it was wasted.
    pub waste: Option<Waste>,
    /// The reward paid.
    pub reward: f64,
    /// Low-level steps taken executing it.
    pub steps: u32,
    /// Coverage reached the threshold: the episode ended covered.
    pub covered: bool,
    /// The proposal budget ran out uncovered.
    pub truncated: bool,
}

/// The cell the polar action `(u, v)` (clipped to `[-1, 1]`) proposes from `agent`: DESIGN.md's
/// `a + r (cos(theta) F + sin(theta) R)`, `r = (u + 1) / 2 * r_max`, `theta = v * pi`, rounded
/// half away from zero (`f64::round`). The one home of the polar geometry: the task and the
/// polar proposer of the hierarchical explorer both use it.
pub fn polar_cell(agent: Pose, r_max: f64, u: f64, v: f64) -> Pos {
    let (u, v) = (u.clamp(-1.0, 1.0), v.clamp(-1.0, 1.0));
    let r = (u + 1.0) / 2.0 * r_max;
    let theta = v * std::f64::consts::PI;
    let (f, rv) = (agent.dir.vec(), agent.dir.right_vec());
    let dx = r * (theta.cos() * f.x as f64 + theta.sin() * rv.x as f64);
    let dy = r * (theta.cos() * f.y as f64 + theta.sin() * rv.y as f64);
    Pos::new(
        agent.pos.x + dx.round() as i32,
        agent.pos.y + dy.round() as i32,
    )
}

/// One global-task episode: the world, the observed map, and the proposal bookkeeping.
#[derive(Clone, Debug)]
pub struct GlobalTask {
    cfg: GlobalConfig,
    exec: Executor,
    planner: PosePlanner,
    plan: Vec<Action>,
    proposals: u32,
    used: u32,
    history: [(Pos, bool); HISTORY],
    history_len: usize,
    /// Consecutive wasted proposals, ending with the latest one.
    streak: u32,
    /// The cells proposed this episode, in order: with the episode's seed they replay the
    /// whole state (checkpoints that resume exactly, [`GlobalTask::replay`]).
    proposed: Vec<Pos>,
}

/// Layout of the observation vector (all `f32`).
///
/// Cells first, channel-major: with [`CellEncoding::TwoChannel`], channel 0 = seen free
/// (traversable: empty, floor, goal, open or closed unlocked door), channel 1 = seen obstacle;
/// unseen cells are 0 in both, and so are window cells off the canvas. With
/// [`CellEncoding::Signed`], one channel: +1 seen free, -1 seen obstacle, 0 otherwise. World frame: `C * C` per channel indexed `[x][y]`; agent frame:
/// `S * S` per channel (S = `2 * r_max + 1`), `[i][j]` = `a + (i - S/2) F + (j - S/2) R`.
/// Then the scalars: world frame only, agent `x / C`, `y / C` and the heading one-hot (6);
/// both frames, per remembered proposal (most recent first): its offset from the agent divided
/// by `r_max` (world frame: `dx, dy`; agent frame: along F, along R), a used flag, and a
/// present flag (4 each); last, with `waste_streak`, the [`STREAK_SCALARS`] of the number of
/// consecutive wasted proposals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GlobalObs {
    /// Cells per channel side (C or S).
    pub side: usize,
    /// Number of cell channels (2).
    pub channels: usize,
    /// Number of trailing scalars.
    pub scalars: usize,
}

impl GlobalObs {
    /// Total length.
    pub fn len(&self) -> usize {
        self.channels * self.side * self.side + self.scalars
    }

    /// Whether the observation is empty (never).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl GlobalTask {
    /// A task for `cfg` (validated); call [`GlobalTask::reset`] first.
    pub fn new(cfg: GlobalConfig) -> Result<GlobalTask> {
        cfg.validate()?;
        let layout: Arc<dyn Layout> =
            fnav_world::make(&cfg.env_id).map_err(|e| Error::Config(e.to_string()))?;
        GlobalTask::with_layout(cfg, layout)
    }

    /// A task on an explicit layout (e.g. a text map); `cfg.env_id` is not used to build it.
    pub fn with_layout(cfg: GlobalConfig, layout: Arc<dyn Layout>) -> Result<GlobalTask> {
        let exec = Executor::new(layout, 7).map_err(|e| Error::Config(e.to_string()))?;
        Ok(GlobalTask {
            cfg,
            exec,
            planner: PosePlanner::new(),
            plan: Vec::new(),
            proposals: 0,
            used: 0,
            history: [(Pos::new(0, 0), false); HISTORY],
            history_len: 0,
            streak: 0,
            proposed: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GlobalConfig {
        &self.cfg
    }

    /// Starts the episode on layout `seed`.
    pub fn reset(&mut self, seed: u64) {
        self.exec.reset(seed);
        self.proposals = 0;
        self.used = 0;
        self.history_len = 0;
        self.streak = 0;
        self.proposed.clear();
    }

    /// The current episode as its seed and the cells proposed so far.
    pub fn episode_log(&self) -> (u64, &[Pos]) {
        (self.exec.seed(), &self.proposed)
    }

    /// Rebuilds the state of an episode from its [`episode_log`](Self::episode_log): a reset
    /// with `seed`, then every proposal again (the task is deterministic).
    pub fn replay(&mut self, seed: u64, proposed: &[Pos]) {
        self.reset(seed);
        for &g in proposed {
            self.propose(g);
        }
    }

    /// The executor (world, observed map, coverage).
    pub fn executor(&self) -> &Executor {
        &self.exec
    }

    /// Proposals made this episode.
    pub fn proposals(&self) -> u32 {
        self.proposals
    }

    /// Used proposals this episode.
    pub fn used(&self) -> u32 {
        self.used
    }

    /// Low-level steps this episode.
    pub fn steps(&self) -> u32 {
        self.exec.steps()
    }

    /// Whether the map is covered.
    pub fn covered(&self) -> bool {
        self.exec.coverage().fraction() >= self.cfg.coverage_threshold
    }

    /// The observation layout.
    pub fn obs_layout(&self) -> GlobalObs {
        global_obs_layout(&self.cfg, self.exec.map().side())
    }

    /// Writes the observation ([`GlobalObs`] layout) into `out`.
    pub fn write_obs(&self, out: &mut [f32]) {
        let hist = &self.history[..self.history_len];
        write_global_obs(&self.cfg, self.exec.map(), hist, self.streak, out);
    }

    /// Consecutive wasted proposals, ending with the latest one.
    pub fn waste_streak(&self) -> u32 {
        self.streak
    }

    /// The canvas cell a raw polar action `(u, v)` proposes: folded into `[-1, 1]^2` by the
    /// config's [`PolarAction`], then [`polar_cell`] from the agent's pose.
    pub fn polar_target(&self, u: f64, v: f64) -> Pos {
        let (u, v) = self.cfg.polar.fold(u, v);
        polar_cell(self.exec.map().agent(), self.cfg.r_max, u, v)
    }

    /// Proposes the polar action `(u, v)`.
    pub fn step_polar(&mut self, u: f64, v: f64) -> ProposalOutcome {
        let g = self.polar_target(u, v);
        self.propose(g)
    }

    /// Proposes canvas cell `g` directly (used by the nearest-frontier and frontier-selection
    /// proposers under the same protocol): validity, execution, reward, bookkeeping.
    pub fn propose(&mut self, g: Pos) -> ProposalOutcome {
        self.proposals += 1;
        self.proposed.push(g);
        let map = self.exec.map();
        let agent = map.agent().pos;
        let waste = if map.index(g).is_none() {
            Some(Waste::OffCanvas)
        } else if !map.is_seen(g) {
            Some(Waste::Unseen)
        } else if !map.passage_at(g).traversable() {
            Some(Waste::Obstacle)
        } else if g == agent {
            Some(Waste::OwnCell)
        } else {
            None
        };
        let reachable = self.exec.coverage().reachable_cells().max(1) as f64;
        let seen_before = self.exec.coverage().seen_cells();
        let canvas_seen_before = self.exec.map().seen_count();
        let steps_before = self.exec.steps();
        let mut waste = waste;
        if waste.is_none() {
            let threshold = self.cfg.coverage_threshold;
            let end = self
                .exec
                .navigate(&mut self.planner, &[g], &mut self.plan, |ex, _| {
                    if ex.coverage().fraction() >= threshold {
                        Control::Stop
                    } else {
                        Control::Continue
                    }
                });
            if end == NavEnd::Unreachable && self.exec.steps() == steps_before {
                waste = Some(Waste::CutOff);
            }
        }
        let steps = self.exec.steps() - steps_before;
        if waste.is_none() {
            self.used += 1;
        }
        // Remember the proposal (most recent first).
        self.history.copy_within(0..HISTORY - 1, 1);
        self.history[0] = (g, waste.is_none());
        self.history_len = (self.history_len + 1).min(HISTORY);
        let stalled = if self.cfg.streak_no_gain {
            self.exec.map().seen_count() == canvas_seen_before
        } else {
            waste.is_some()
        };
        self.streak = if stalled { self.streak + 1 } else { 0 };
        let covered = self.covered();
        let truncated = !covered && self.proposals >= self.cfg.max_proposals;
        let frac = self.proposals as f64 / self.cfg.max_proposals as f64;
        let reward = match self.cfg.reward {
            GlobalReward::Sparse => {
                if covered {
                    1.0 - 0.9 * frac
                } else {
                    0.0
                }
            }
            GlobalReward::Dense => {
                if covered {
                    self.cfg.dense_bonus - frac
                } else {
                    match waste {
                        Some(Waste::Unseen) => {
                            let d = g - agent;
                            let dist = ((d.x * d.x + d.y * d.y) as f64).sqrt();
                            -(dist / self.cfg.r_max).powi(2)
                        }
                        Some(_) => -self.cfg.dense_waste_penalty,
                        None => {
                            (self.exec.coverage().seen_cells() - seen_before) as f64 / reachable
                        }
                    }
                }
            }
        };
        ProposalOutcome {
            target: g,
            waste,
            reward,
            steps,
            covered,
            truncated,
        }
    }

    /// The target of the nearest frontier cluster (pose-space cost to its reach pose) on the
    /// current map, the proposal of DESIGN.md's `nearest-frontier` proposer; `None` when no
    /// frontier is left. Clusters whose target is the agent's own cell are skipped: a proposal
    /// cannot turn the agent on the spot, so proposing its own cell is always wasted.
    pub fn nearest_frontier_target(
        &mut self,
        frontiers: &mut fnav_mapping::Frontiers,
    ) -> Option<Pos> {
        frontiers.update(self.exec.map(), &mut self.planner);
        let map = self.exec.map();
        let own = map.agent().pos;
        let mut order: Vec<usize> = (0..frontiers.clusters().len())
            .filter(|&k| frontiers.clusters()[k].reach.is_some())
            .collect();
        order.sort_by_key(|&k| {
            let c = &frontiers.clusters()[k];
            (c.reach_cost, c.target.map(|t| (t.x, t.y)))
        });
        for k in order {
            let c = &frontiers.clusters()[k];
            match c.target {
                Some(t) if t != own => return Some(t),
                _ => {
                    // The cluster's nearest cell other than the agent's own.
                    let best = frontiers
                        .cluster_cells(k)
                        .iter()
                        .map(|&i| map.pos(i as usize))
                        .filter(|&p| p != own)
                        .filter_map(|p| self.planner.cell_cost(p).map(|(cost, _)| (cost, p.x, p.y)))
                        .min();
                    if let Some((_, x, y)) = best {
                        return Some(Pos::new(x, y));
                    }
                }
            }
        }
        None
    }

    /// Whether `p` is a seen traversable canvas cell.
    pub fn is_free(&self, p: Pos) -> bool {
        let m = self.exec.map();
        m.index(p).is_some()
            && m.is_seen(p)
            && m.passage_at(p) != Passage::Blocked
            && m.passage_at(p).traversable()
    }
}

/// The observation layout for `cfg` on a canvas of side `side`.
pub fn global_obs_layout(cfg: &GlobalConfig, side: usize) -> GlobalObs {
    let scalars = HISTORY * 4 + if cfg.waste_streak { STREAK_SCALARS } else { 0 };
    let channels = match cfg.cells {
        CellEncoding::TwoChannel => 2,
        CellEncoding::Signed => 1,
    };
    match cfg.frame {
        GlobalFrame::World => GlobalObs {
            side,
            channels,
            scalars: 6 + scalars,
        },
        GlobalFrame::Agent => GlobalObs {
            side: 2 * cfg.r_max.ceil() as usize + 1,
            channels,
            scalars,
        },
    }
}

/// Writes the observation ([`GlobalObs`] layout) of `map` for `cfg` into `out[..len]`, with the
/// proposal `history` (most recent first, at most [`HISTORY`] used) and the wasted-proposal
/// `streak` (read only with `cfg.waste_streak`). [`GlobalTask::write_obs`] calls it; other
/// users of a trained global policy (e.g. a hierarchical explorer) call it on their own map.
pub fn write_global_obs(
    cfg: &GlobalConfig,
    map: &ObservedMap,
    history: &[(Pos, bool)],
    streak: u32,
    out: &mut [f32],
) {
    let c = map.side();
    let lay = global_obs_layout(cfg, c);
    let out = &mut out[..lay.len()];
    out.fill(0.0);
    let agent = map.agent();
    let s = lay.side;
    let plane = s * s;
    let signed = cfg.cells == CellEncoding::Signed;
    let mut put = |k: usize, p: Pos| {
        if map.index(p).is_some() && map.is_seen(p) {
            let free = map.passage_at(p).traversable();
            match (signed, free) {
                (true, true) => out[k] = 1.0,
                (true, false) => out[k] = -1.0,
                (false, true) => out[k] = 1.0,
                (false, false) => out[plane + k] = 1.0,
            }
        }
    };
    match cfg.frame {
        GlobalFrame::World => {
            for x in 0..c {
                for y in 0..c {
                    put(x * c + y, Pos::new(x as i32, y as i32));
                }
            }
        }
        GlobalFrame::Agent => {
            for i in 0..s {
                for j in 0..s {
                    put(i * s + j, agent_frame_cell(agent, s, i, j));
                }
            }
        }
    }
    let mut k = lay.channels * plane;
    if cfg.frame == GlobalFrame::World {
        out[k] = agent.pos.x as f32 / c as f32;
        out[k + 1] = agent.pos.y as f32 / c as f32;
        out[k + 2 + agent.dir as usize] = 1.0;
        k += 6;
    }
    let f = agent.dir.vec();
    let r = agent.dir.right_vec();
    for &(p, used) in history.iter().take(HISTORY) {
        let d = p - agent.pos;
        let (a, b) = match cfg.frame {
            GlobalFrame::World => (d.x, d.y),
            GlobalFrame::Agent => (d.x * f.x + d.y * f.y, d.x * r.x + d.y * r.y),
        };
        out[k] = a as f32 / cfg.r_max as f32;
        out[k + 1] = b as f32 / cfg.r_max as f32;
        out[k + 2] = used as u8 as f32;
        out[k + 3] = 1.0;
        k += 4;
    }
    if cfg.waste_streak {
        let k0 = lay.len() - STREAK_SCALARS;
        for bit in 0..5 {
            out[k0 + bit] = ((streak >> bit) & 1) as f32;
        }
        out[k0 + 5] = streak.min(32) as f32 / 32.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wrapping keeps the angle periodic and folds the radius at its ends; clamping keeps the
    /// old geometry. Checked against the polar formula written out here, not `fold` itself.
    #[test]
    fn polar_actions_wrap_the_angle_and_fold_the_radius() {
        let agent = Pose {
            pos: Pos::new(20, 20),
            dir: fnav_world::Dir::Right,
        };
        let cell = |u: f64, v: f64| polar_cell(agent, 19.0, u, v);
        let wrap = |u, v| {
            let (u, v) = PolarAction::Wrap.fold(u, v);
            cell(u, v)
        };
        let clamp = |u, v| {
            let (u, v) = PolarAction::Clamp.fold(u, v);
            cell(u, v)
        };
        // The angle: v and v + 2 (and v - 2) are the same direction.
        for v in [-0.9, -0.3, 0.0, 0.45, 0.99] {
            for u in [-0.5, 0.2, 1.0] {
                assert_eq!(wrap(u, v + 2.0), cell(u, v), "u {u} v {v}");
                assert_eq!(wrap(u, v - 2.0), cell(u, v), "u {u} v {v}");
                assert_eq!(wrap(u, v), cell(u, v));
            }
        }
        // The radius: reflected at -1 and 1, so -1.3 proposes like -0.7 and 1.3 like 0.7.
        for (raw, folded) in [(-1.3, -0.7), (1.3, 0.7), (2.5, -0.5), (-3.5, 0.5)] {
            assert_eq!(wrap(raw, 0.25), cell(folded, 0.25), "u {raw}");
        }
        // Clamping piles the tails on the ends: behind, and the agent's own cell.
        assert_eq!(clamp(0.4, 1.7), cell(0.4, 1.0));
        assert_eq!(clamp(-1.6, 0.3), agent.pos);
        // At the initial std 1, clamping proposes the agent's own cell for about 16% of
        // samples; wrapping for only those that land near u = -1.
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut own_clamp, mut own_wrap, n) = (0, 0, 20_000);
        for _ in 0..n {
            let (u, v) = (standard_normal(&mut rng), standard_normal(&mut rng));
            own_clamp += (clamp(u, v) == agent.pos) as u32;
            own_wrap += (wrap(u, v) == agent.pos) as u32;
        }
        let (fc, fw) = (own_clamp as f64 / n as f64, own_wrap as f64 / n as f64);
        assert!(fc > 0.15, "clamp: {fc}");
        assert!(fw < 0.03, "wrap: {fw}");
    }

    /// A standard normal sample (Box-Muller), to stay off an extra dependency.
    fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
        let (a, b): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn task(reward: GlobalReward, frame: GlobalFrame) -> GlobalTask {
        let mut t = GlobalTask::new(GlobalConfig {
            reward,
            frame,
            ..GlobalConfig::default()
        })
        .unwrap();
        t.reset(100_000);
        t
    }

    #[test]
    fn polar_mapping_follows_the_heading() {
        let t = task(GlobalReward::Sparse, GlobalFrame::World);
        let a = t.executor().map().agent();
        let f = a.dir.vec();
        let r = a.dir.right_vec();
        // u = 1: r_max straight ahead (theta 0); v = 0.5: theta = pi/2, to the right.
        assert_eq!(
            t.polar_target(1.0, 0.0),
            Pos::new(a.pos.x + 19 * f.x, a.pos.y + 19 * f.y)
        );
        assert_eq!(
            t.polar_target(1.0, 0.5),
            Pos::new(a.pos.x + 19 * r.x, a.pos.y + 19 * r.y)
        );
        // u = -1 is radius 0: the agent's own cell; clipping keeps out-of-range inputs inside.
        assert_eq!(t.polar_target(-1.0, 0.3), a.pos);
        assert_eq!(t.polar_target(-7.0, 9.0), a.pos);
        // Half away from zero: with r_max = 2, u = -0.5 is r = 0.5 exactly, one cell ahead.
        let mut t2 = GlobalTask::new(GlobalConfig {
            r_max: 2.0,
            ..GlobalConfig::default()
        })
        .unwrap();
        t2.reset(100_000);
        assert_eq!(
            t2.polar_target(-0.5, 0.0),
            Pos::new(a.pos.x + f.x, a.pos.y + f.y)
        );
        assert_eq!(
            t2.polar_target(-0.5, 1.0),
            Pos::new(a.pos.x - f.x, a.pos.y - f.y)
        );
    }

    #[test]
    fn wasted_proposals_do_not_move_and_pay_the_dense_penalties() {
        let mut t = task(GlobalReward::Dense, GlobalFrame::Agent);
        let a = t.executor().map().agent().pos;
        let own = t.propose(a);
        assert_eq!(
            (own.waste, own.steps, own.reward),
            (Some(Waste::OwnCell), 0, -0.1)
        );
        let off = t.propose(Pos::new(-5, 3));
        assert_eq!((off.waste, off.reward), (Some(Waste::OffCanvas), -0.1));
        // An unseen cell: the penalty grows with the squared distance.
        let map = t.executor().map();
        let unseen = (0..map.side() as i32)
            .flat_map(|x| (0..map.side() as i32).map(move |y| Pos::new(x, y)))
            .find(|&p| !map.is_seen(p) && (p - a).x.abs() < 19 && (p - a).y.abs() < 19)
            .unwrap();
        let d = unseen - a;
        let out = t.propose(unseen);
        let want = -(((d.x * d.x + d.y * d.y) as f64).sqrt() / 19.0).powi(2);
        assert_eq!(out.waste, Some(Waste::Unseen));
        assert!((out.reward - want).abs() < 1e-12);
        assert_eq!(t.executor().map().agent().pos, a);
        assert_eq!((t.proposals(), t.used()), (3, 0));
    }

    #[test]
    fn nearest_frontier_proposals_cover_and_dense_rewards_sum_as_defined() {
        let mut t = task(GlobalReward::Dense, GlobalFrame::World);
        let mut fr = fnav_mapping::Frontiers::new();
        let mut total_used = 0.0;
        let mut last = None;
        for _ in 0..200 {
            let g = t
                .nearest_frontier_target(&mut fr)
                .expect("frontier left while uncovered");
            let out = t.propose(g);
            assert_eq!(out.waste, None, "a frontier target is always usable");
            if out.covered {
                last = Some(out);
                break;
            }
            total_used += out.reward;
        }
        let last = last.expect("nearest-frontier proposals cover FourRooms");
        assert!((last.reward - (2.0 - t.proposals() as f64 / 1000.0)).abs() < 1e-12);
        // Rewards of used proposals are the coverage fraction gained, so they sum to at most 1.
        assert!(total_used > 0.3 && total_used < 1.0, "{total_used}");
        assert!(t.proposals() < 40, "{} proposals", t.proposals());
    }

    #[test]
    fn observation_layouts_and_contents() {
        for frame in [GlobalFrame::World, GlobalFrame::Agent] {
            let mut t = task(GlobalReward::Sparse, frame);
            let lay = t.obs_layout();
            let mut obs = vec![7.0f32; lay.len()];
            t.write_obs(&mut obs);
            let plane = lay.side * lay.side;
            let free: f32 = obs[..plane].iter().sum();
            let obst: f32 = obs[plane..2 * plane].iter().sum();
            // Everything seen so far is either free or an obstacle; some of both are seen.
            let seen = t.executor().map().seen_count() as f32;
            assert!(
                free >= 1.0 && obst >= 1.0 && free + obst <= seen,
                "{frame:?}"
            );
            assert!(obs.iter().all(|&v| (-2.0..=2.0).contains(&v)));
            let a = t.executor().map().agent().pos;
            t.propose(a);
            t.write_obs(&mut obs);
            let h = 2 * plane + if frame == GlobalFrame::World { 6 } else { 0 };
            assert_eq!(
                &obs[h..h + 4],
                &[0.0, 0.0, 0.0, 1.0],
                "own-cell proposal: offset 0, wasted, present"
            );
        }
        let t = task(GlobalReward::Sparse, GlobalFrame::World);
        assert_eq!(t.obs_layout().side, 40);
    }

    #[test]
    fn signed_cells_are_free_minus_obstacle_and_the_streak_counts_wastes() {
        for frame in [GlobalFrame::World, GlobalFrame::Agent] {
            let two = task(GlobalReward::Sparse, frame);
            let cfg = GlobalConfig {
                frame,
                cells: CellEncoding::Signed,
                waste_streak: true,
                ..GlobalConfig::default()
            };
            let mut t = GlobalTask::new(cfg).unwrap();
            t.reset(100_000);
            let (l2, l1) = (two.obs_layout(), t.obs_layout());
            assert_eq!(l1.channels, 1);
            assert_eq!(l1.len(), l2.len() - l2.side * l2.side + STREAK_SCALARS);
            let (mut a, mut b) = (vec![0.0; l2.len()], vec![0.0; l1.len()]);
            two.write_obs(&mut a);
            t.write_obs(&mut b);
            let plane = l2.side * l2.side;
            for k in 0..plane {
                assert_eq!(b[k], a[k] - a[plane + k], "cell {k}, {frame:?}");
            }
            // The scalars other than the streak are the two-channel ones.
            assert_eq!(&b[plane..l1.len() - STREAK_SCALARS], &a[2 * plane..]);
            // Wasting on the own cell k times: bits of k and min(k, 32) / 32; a used proposal
            // resets it.
            let own = t.executor().map().agent().pos;
            let streak = |t: &GlobalTask| {
                let mut o = vec![0.0; l1.len()];
                t.write_obs(&mut o);
                o[l1.len() - STREAK_SCALARS..].to_vec()
            };
            assert_eq!(streak(&t), vec![0.0; STREAK_SCALARS]);
            for k in 1..=5u32 {
                t.propose(own);
                let want: Vec<f32> = (0..5)
                    .map(|b| ((k >> b) & 1) as f32)
                    .chain([k as f32 / 32.0])
                    .collect();
                assert_eq!(streak(&t), want, "after {k} wastes");
            }
            let mut fr = fnav_mapping::Frontiers::new();
            let g = t.nearest_frontier_target(&mut fr).unwrap();
            assert_eq!(t.propose(g).waste, None);
            assert_eq!(
                (t.waste_streak(), streak(&t)),
                (0, vec![0.0; STREAK_SCALARS])
            );
        }
    }

    #[test]
    fn the_no_gain_streak_counts_proposals_that_revealed_nothing() {
        use rand::{Rng, SeedableRng};
        let cfg = GlobalConfig {
            frame: GlobalFrame::Agent,
            waste_streak: true,
            streak_no_gain: true,
            ..GlobalConfig::default()
        };
        let mut t = GlobalTask::new(cfg.clone()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut used_no_gain, mut wasted, mut gains) = (0, 0, 0);
        for seed in 100_000..100_010u64 {
            t.reset(seed);
            let mut want = 0u32;
            for _ in 0..150 {
                // Count seen cells from the mask itself, not through seen_count().
                let seen =
                    |t: &GlobalTask| t.executor().map().mask().iter().filter(|&&m| m).count();
                let before = seen(&t);
                let out = t.step_polar(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let gained = seen(&t) > before;
                want = if gained { 0 } else { want + 1 };
                assert_eq!(t.waste_streak(), want, "seed {seed}");
                match (out.waste, gained) {
                    (Some(_), g) => {
                        assert!(!g, "a wasted proposal revealed cells");
                        wasted += 1
                    }
                    (None, false) => used_no_gain += 1,
                    (None, true) => gains += 1,
                }
                if out.covered || out.truncated {
                    break;
                }
            }
        }
        assert!(
            used_no_gain > 10 && wasted > 10 && gains > 10,
            "used without gain {used_no_gain}, wasted {wasted}, gains {gains}"
        );
        // The option is meaningless without the streak in the observation.
        let bad = GlobalConfig {
            waste_streak: false,
            ..cfg
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("streak_no_gain")
        );
    }
}
