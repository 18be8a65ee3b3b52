//! The local policy task (DESIGN.md, "Local policy task"): drive left/right/forward from a
//! start pose to a goal cell on a fully visible submap, where unseen cells are not traversable.
//!
//! - Actions: `0` left, `1` right, `2` forward (MiniGrid's indices); `forward` into a cell that
//!   is not known-free leaves the agent where it is.
//! - Reward: `goal_reward` (+100) on the step that reaches the goal cell (any heading), which
//!   ends the episode; otherwise `-gamma * d` (gamma 0.1) with `d` the distance from the agent's
//!   cell after the step to the goal: Euclidean (`euclidean`), or the BFS shortest-path length
//!   on the submap's known free cells (`shortest-path`, a [`DistanceField`] from the goal);
//!   `sparse` (the baseline's) gives 0 instead.
//! - Budget: `2 * optimal + 10` actions (optimal = pose-space shortest action count); the
//!   episode is cut off (truncated) when the budget is spent. Success: the goal reached within
//!   the budget. SPL (Anderson et al. 2018): `success * optimal / max(actual, optimal)`.
//! - Curriculum ([`Curriculum`]): submaps in known-area order (see [`SubmapSource`]); env `k` of
//!   `N` plays submap `k`, then `k + N`, `k + 2N`, ..., each for `repeats` (20) episodes; after the
//!   last submap, envs draw submaps uniformly (seeded).
//!
//! Observations ([`LocalObservation`]), flat `f32`, channel-major:
//!
//! - `global` (the paper's global view): [`GLOBAL_CHANNELS`] planes of the `side x side` canvas:
//!   [`CH_FREE`] known free, [`CH_BLOCKED`] known and not free (wall, closed door, ...),
//!   [`CH_AGENT`] the agent's cell, [`CH_GOAL`] the goal cell (unseen = all zero). In the `world`
//!   frame the planes are the canvas `[x][y]`; in the `agent` frame a `side x side` window
//!   centred on the agent (at `[side/2][side/2]`) and rotated to its heading: window `[i][j]`
//!   shows canvas `a + (i - side/2) * F + (j - side/2) * R` (off-canvas cells all zero). Then
//!   the goal embedding, [`GOAL_DIM`] values: the goal's offset in the agent's frame
//!   (ahead, right) and its Euclidean distance, each divided by `side / 2`, and the heading
//!   one-hot (4 values; it tells a `world`-frame network where "forward" points).
//!   With [`LocalTaskConfig::distance_plane`] a fifth plane, [`CH_DIST`], holds each cell's
//!   shortest-path distance to the goal relative to the agent's: `(d(agent) - d(p)) / s`
//!   clamped to `[-1, 1]`, `s = side / 2` (positive: closer to the goal than the agent; 0 on
//!   cells that are not traversable; -1 on known free cells the goal cannot be reached from),
//!   and the goal embedding's offsets are clamped to `[-1, 1]`. A fixed window cannot show the
//!   route to a goal beyond it (in a maze it can leave the window and come back); the plane
//!   carries that route into the window, so one network drives to goals at any distance on
//!   any canvas (issue 13).
//! - `view` (the baseline): the 7x7 egocentric view of the submap ([`fnav_world::view`] on a
//!   grid built from the submap, MiniGrid's occlusion; unseen cells are walls or stay unseen,
//!   see [`LocalTaskConfig::view_unseen_as_wall`]), [`VIEW_CHANNELS`] planes `[i][j]` with the
//!   agent at `[3][6]` facing up: [`CH_FREE`] visible free, [`CH_BLOCKED`] visible blocked,
//!   `2` not visible or unseen, `3` the goal (if visible). The goal embedding is appended only
//!   when [`LocalTaskConfig::goal_vector`] is set (off for the baseline).

use fnav_mapping::{DistanceField, Frame, Pose, PosePlanner};
use fnav_world::view::view_cells;
use fnav_world::{Cell, Dir, Grid, Pos};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::local_map::LocalMap;
use crate::submap::{NavTask, Submap, distance_to};
use crate::submap_source::SubmapSource;

/// Number of actions: left, right, forward.
pub const NUM_ACTIONS: usize = 3;
/// Action index: turn left.
pub const LEFT: u32 = 0;
/// Action index: turn right.
pub const RIGHT: u32 = 1;
/// Action index: move forward.
pub const FORWARD: u32 = 2;

/// Channel of known (or visible) free cells.
pub const CH_FREE: usize = 0;
/// Channel of known (or visible) cells that are not free.
pub const CH_BLOCKED: usize = 1;
/// Global view: the agent's cell. (View: cells not visible or unseen.)
pub const CH_AGENT: usize = 2;
/// Channel of the goal cell.
pub const CH_GOAL: usize = 3;
/// Planes of the global view (without the distance plane).
pub const GLOBAL_CHANNELS: usize = 4;
/// Global view with [`LocalTaskConfig::distance_plane`]: the relative goal distance.
pub const CH_DIST: usize = 4;
/// Planes of the egocentric view.
pub const VIEW_CHANNELS: usize = 4;
/// Length of the goal embedding: ahead, right, distance, heading one-hot.
pub const GOAL_DIM: usize = 7;

/// The `d` of the dense reward `-gamma * d`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardKind {
    /// Euclidean distance from the agent's cell to the goal.
    Euclidean,
    /// BFS shortest-path length on the submap's known free cells.
    ShortestPath,
    /// No step reward: only the goal reward (the baseline's).
    Sparse,
}

/// What the policy sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LocalObservation {
    /// The whole submap with agent and goal marked, plus the goal embedding (the paper's).
    Global,
    /// The 7x7 egocentric view of the submap (the paper's baseline).
    View,
}

/// Settings of the local task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalTaskConfig {
    /// Step reward: `euclidean`, `shortest-path` or `sparse` (default: shortest-path).
    pub reward: RewardKind,
    /// The step reward's factor gamma in `-gamma * d` (default: 0.1).
    pub gamma: f32,
    /// Reward on reaching the goal (default: 100).
    pub goal_reward: f32,
    /// `global` or `view` (default: global).
    pub observation: LocalObservation,
    /// Frame of the global view: `world` (the canvas as is, the paper's) or `agent` (centred
    /// on the agent, rotated to its heading) (default: world).
    pub frame: Frame,
    /// Side of the egocentric view, odd (default: 7).
    pub view_size: usize,
    /// In the egocentric view, draw unseen cells as walls (opaque) rather than as unseen
    /// (default: true).
    pub view_unseen_as_wall: bool,
    /// Append the goal embedding to the observation; always on for `global` (default: true).
    pub goal_vector: bool,
    /// Side of the `global` view's window in the `agent` frame, independent of the canvas
    /// (issue 13: one network for every map size); 0 (the default, as older checkpoints) uses
    /// the canvas side, so a policy trained on one canvas reads only that canvas. A policy
    /// trained on canvas side `S` reads exactly the same values with `window = S` there, and
    /// any canvas through the `S x S` window around the agent; the goal embedding is scaled
    /// by `window / 2` then.
    pub window: usize,
    /// Add the goal-distance plane [`CH_DIST`] to the `global` view and clamp the goal
    /// embedding (see the module docs); needs the `agent` frame (default: false, as older
    /// checkpoints).
    pub distance_plane: bool,
}

impl Default for LocalTaskConfig {
    fn default() -> Self {
        LocalTaskConfig {
            reward: RewardKind::ShortestPath,
            gamma: 0.1,
            goal_reward: 100.0,
            observation: LocalObservation::Global,
            frame: Frame::World,
            view_size: 7,
            view_unseen_as_wall: true,
            goal_vector: true,
            window: 0,
            distance_plane: false,
        }
    }
}

impl LocalTaskConfig {
    /// Checks every field, naming it on failure.
    pub fn validate(&self) -> Result<()> {
        if !(self.gamma >= 0.0 && self.gamma.is_finite()) {
            return Err(Error::Config(format!(
                "task.gamma = {} must be a finite number >= 0",
                self.gamma
            )));
        }
        if !self.goal_reward.is_finite() {
            return Err(Error::Config("task.goal_reward must be finite".into()));
        }
        if self.window > 0
            && (self.frame != Frame::Agent || self.observation != LocalObservation::Global)
        {
            return Err(Error::Config(format!(
                "task.window = {} needs observation = \"global\" and frame = \"agent\" (a \
                 world-frame view is the whole canvas)",
                self.window
            )));
        }
        if self.distance_plane
            && (self.frame != Frame::Agent || self.observation != LocalObservation::Global)
        {
            return Err(Error::Config(
                "task.distance_plane needs observation = \"global\" and frame = \"agent\"".into(),
            ));
        }
        if self.window > 1024 {
            return Err(Error::Config(format!(
                "task.window = {} is over 1024 cells",
                self.window
            )));
        }
        if self.view_size < 3 || self.view_size.is_multiple_of(2) || self.view_size > 31 {
            return Err(Error::Config(format!(
                "task.view_size = {} must be odd and in 3..=31",
                self.view_size
            )));
        }
        Ok(())
    }

    /// An agent-frame global view without a window, read by a square `side x side` network,
    /// gets `window = side`: the same values on the canvas it was trained on, and a window onto
    /// any other canvas (how the driver and `eval local` load older checkpoints).
    pub fn window_for_net(&mut self, height: usize, width: usize) {
        if self.window == 0
            && self.frame == Frame::Agent
            && self.observation == LocalObservation::Global
            && height == width
        {
            self.window = height;
        }
    }

    /// Whether the goal embedding is part of the observation.
    pub fn has_goal_vector(&self) -> bool {
        self.observation == LocalObservation::Global || self.goal_vector
    }

    /// Side of the `global` view on a canvas of side `side`: the window, or the canvas.
    pub fn view_side(&self, side: usize) -> usize {
        if self.window > 0 { self.window } else { side }
    }

    /// `(channels, height, width)` of the observation's planes on a canvas of side `side`.
    pub fn planes(&self, side: usize) -> (usize, usize, usize) {
        match self.observation {
            LocalObservation::Global => {
                let w = self.view_side(side);
                (GLOBAL_CHANNELS + self.distance_plane as usize, w, w)
            }
            LocalObservation::View => (VIEW_CHANNELS, self.view_size, self.view_size),
        }
    }

    /// Length of the goal embedding (0 without it).
    pub fn goal_dim(&self) -> usize {
        if self.has_goal_vector() { GOAL_DIM } else { 0 }
    }

    /// Length of one flat observation on a canvas of side `side`.
    pub fn obs_dim(&self, side: usize) -> usize {
        let (c, h, w) = self.planes(side);
        c * h * w + self.goal_dim()
    }
}

/// How submaps are handed to the envs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CurriculumConfig {
    /// Parallel envs, at least 1 (default: 16).
    pub num_envs: usize,
    /// Episodes each env plays on one submap before moving to the next (default: 20).
    pub repeats: u32,
    /// Seed of the submap draws after the curriculum's end (default: 0).
    pub seed: u64,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        CurriculumConfig {
            num_envs: 16,
            repeats: 20,
            seed: 0,
        }
    }
}

impl CurriculumConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.num_envs == 0 {
            return Err(Error::Config(
                "curriculum.num_envs must be at least 1".into(),
            ));
        }
        if self.repeats == 0 {
            return Err(Error::Config(
                "curriculum.repeats must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// The curriculum's choice of submap for an env's episode (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Curriculum {
    /// Envs stepped together.
    pub num_envs: usize,
    /// Episodes per submap per env.
    pub repeats: u32,
    /// Submaps available.
    pub len: usize,
    /// Seed of the uniform draws after the end.
    pub seed: u64,
}

impl Curriculum {
    /// `(submap index, task repeat)` of episode `episode` (0-based, per env) of env `env`.
    pub fn pick(&self, env: usize, episode: u64) -> (usize, u64) {
        let slot = episode / self.repeats as u64;
        let idx = slot as u128 * self.num_envs as u128 + env as u128;
        let repeat = episode * self.num_envs as u64 + env as u64;
        if idx < self.len as u128 {
            (idx as usize, repeat)
        } else {
            let r = fnav_mapping::explorer::mix_seed(
                fnav_mapping::explorer::mix_seed(self.seed, env as u64),
                episode,
            );
            ((r % self.len as u64) as usize, repeat)
        }
    }

    /// Fraction of the curriculum an env at episode `episode` has passed (1 after the end).
    pub fn progress(&self, env: usize, episode: u64) -> f64 {
        let slot = episode / self.repeats as u64;
        let idx = slot as f64 * self.num_envs as f64 + env as f64;
        (idx / self.len.max(1) as f64).min(1.0)
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalStep {
    /// The task's reward.
    pub reward: f32,
    /// The goal was reached (terminal).
    pub reached: bool,
    /// The budget is spent without reaching the goal (truncated).
    pub timed_out: bool,
}

/// A finished episode's measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalOutcome {
    /// Known-area size of its submap.
    pub known_cells: u32,
    /// Canvas side of its submap (`2 * max(W, H) + 2` for a `W x H` layout).
    pub side: u32,
    /// Optimal action count.
    pub optimal: u32,
    /// Actions taken.
    pub actions: u32,
    /// Goal reached within the budget.
    pub success: bool,
    /// `success * optimal / max(actions, optimal)`.
    pub spl: f64,
    /// Undiscounted return.
    pub episode_return: f64,
}

/// SPL of one episode (Anderson et al. 2018).
pub fn spl(success: bool, optimal: u32, actual: u32) -> f64 {
    if !success {
        return 0.0;
    }
    let denom = actual.max(optimal).max(1) as f64;
    if optimal == 0 {
        1.0
    } else {
        optimal as f64 / denom
    }
}

/// One episode of the local task on a submap (the submap is passed in, not owned, so many
/// episodes share one [`SubmapSource`]).
#[derive(Clone, Debug)]
pub struct LocalEpisode {
    config: LocalTaskConfig,
    /// The task being played.
    pub task: NavTask,
    /// The agent's pose.
    pub pose: Pose,
    /// Actions taken.
    pub actions: u32,
    /// Return so far.
    pub episode_return: f64,
    /// Whether the episode has ended.
    pub done: bool,
    /// Whether it ended at the goal.
    pub reached: bool,
    known_cells: u32,
    side: u32,
    field: DistanceField,
    /// Egocentric-view scratch: the submap as a grid (rebuilt per submap) and the view.
    grid: Option<Grid>,
    view_cells: Vec<Cell>,
    view_mask: Vec<bool>,
    /// Pose-space cost-to-goal of the current task (see [`PoseCostToGo`]), built on the first
    /// oracle query of an episode.
    oracle: Option<PoseCostToGo>,
}

impl LocalEpisode {
    /// A new episode of `task` on `submap`.
    pub fn new(config: &LocalTaskConfig, submap: &impl LocalMap, task: NavTask) -> LocalEpisode {
        let mut e = LocalEpisode {
            config: config.clone(),
            task,
            pose: task.start,
            actions: 0,
            episode_return: 0.0,
            done: false,
            reached: false,
            known_cells: submap.known_cells(),
            side: submap.side() as u32,
            field: DistanceField::new(),
            grid: None,
            view_cells: Vec::new(),
            view_mask: Vec::new(),
            oracle: None,
        };
        e.restart(submap, task);
        e
    }

    /// Starts `task` on `submap`, reusing the buffers. `same_submap` lets the view grid be kept.
    pub fn restart(&mut self, submap: &impl LocalMap, task: NavTask) {
        let same_submap = self.grid.is_some() && self.known_cells == submap.known_cells();
        self.task = task;
        self.pose = task.start;
        self.actions = 0;
        self.episode_return = 0.0;
        self.done = false;
        self.reached = false;
        self.known_cells = submap.known_cells();
        self.side = submap.side() as u32;
        if let Some(o) = &mut self.oracle {
            o.valid = false;
        }
        if self.config.reward == RewardKind::ShortestPath || self.config.distance_plane {
            distance_to(submap, task.goal, &mut self.field);
        }
        if self.config.observation == LocalObservation::View {
            // Cheap enough to rebuild every episode; the check above only avoids doing it
            // twice when nothing changed.
            let _ = same_submap;
            self.grid = Some(submap_grid(submap, self.config.view_unseen_as_wall));
            let v = self.config.view_size;
            self.view_cells.resize(v * v, Cell::WALL);
            self.view_mask.resize(v * v, false);
        }
    }

    /// The distance `d` of the dense reward from `p` (shortest-path: BFS length; unreachable
    /// cells cannot be entered, so `p` is always reached).
    pub fn distance(&self, p: Pos) -> f64 {
        match self.config.reward {
            RewardKind::ShortestPath => self.field.get(p).map_or(f64::INFINITY, |d| d as f64),
            _ => {
                let dx = (p.x - self.task.goal.x) as f64;
                let dy = (p.y - self.task.goal.y) as f64;
                (dx * dx + dy * dy).sqrt()
            }
        }
    }

    /// Applies one action (0 left, 1 right, 2 forward; anything else does nothing but counts).
    pub fn step(&mut self, submap: &Submap, action: u32) -> LocalStep {
        debug_assert!(!self.done, "step after the episode ended");
        match action {
            LEFT => self.pose.dir = self.pose.dir.left(),
            RIGHT => self.pose.dir = self.pose.dir.right(),
            FORWARD => {
                let f = self.pose.front();
                if submap.is_traversable(f) {
                    self.pose.pos = f;
                }
            }
            _ => {}
        }
        self.actions += 1;
        let reached = self.pose.pos == self.task.goal;
        let reward = if reached {
            self.config.goal_reward
        } else {
            match self.config.reward {
                RewardKind::Sparse => 0.0,
                _ => -(self.config.gamma as f64 * self.distance(self.pose.pos)) as f32,
            }
        };
        let timed_out = !reached && self.actions >= self.task.budget();
        self.episode_return += reward as f64;
        self.done = reached || timed_out;
        self.reached = reached;
        LocalStep {
            reward,
            reached,
            timed_out,
        }
    }

    /// The oracle's labels at the current pose: `mask[a]` is true when action `a` starts a
    /// shortest action sequence to the goal (one action more than the cost-to-go of the pose
    /// it leads to). Several actions can be optimal (e.g. left-left or right-right to turn
    /// about); all of them are labelled, so an imitating network is never taught an arbitrary
    /// tie-break. All false at the goal. The pose-space cost-to-goal table is built once per
    /// episode (one reverse BFS over `side * side * 4` poses), so labelling every frame of a
    /// rollout is cheap. `submap` must be the episode's.
    pub fn oracle_actions(&mut self, submap: &Submap) -> [bool; NUM_ACTIONS] {
        let goal = self.task.goal;
        let o = self.oracle.get_or_insert_with(PoseCostToGo::default);
        if !o.valid || o.goal != goal {
            o.build(submap, goal);
        }
        o.optimal_actions(submap, self.pose)
    }

    /// The oracle's action count from the current pose to the goal (`None`: unreachable).
    pub fn oracle_cost(&mut self, submap: &Submap) -> Option<u32> {
        let goal = self.task.goal;
        let o = self.oracle.get_or_insert_with(PoseCostToGo::default);
        if !o.valid || o.goal != goal {
            o.build(submap, goal);
        }
        o.cost(submap, self.pose)
    }

    /// The measures of the episode so far (final once [`done`](Self::done)).
    pub fn outcome(&self) -> LocalOutcome {
        LocalOutcome {
            known_cells: self.known_cells,
            side: self.side,
            optimal: self.task.optimal,
            actions: self.actions,
            success: self.reached,
            spl: spl(self.reached, self.task.optimal, self.actions),
            episode_return: self.episode_return,
        }
    }

    /// Writes the observation (see the module docs) into `out`, `obs_dim(side)` values.
    pub fn write_obs(&mut self, submap: &impl LocalMap, out: &mut [f32]) {
        let side = submap.side();
        let (c, h, w) = self.config.planes(side);
        let planes = c * h * w;
        assert_eq!(
            out.len(),
            self.config.obs_dim(side),
            "local observation size"
        );
        out.fill(0.0);
        let plane = h * w;
        match self.config.observation {
            LocalObservation::Global => {
                let a = self.pose;
                let cell_at = |i: usize, j: usize| -> Pos {
                    match self.config.frame {
                        Frame::World => Pos::new(i as i32, j as i32),
                        Frame::Agent => {
                            let (f, r) = (a.dir.vec(), a.dir.right_vec());
                            let (di, dj) = (i as i32 - (h / 2) as i32, j as i32 - (w / 2) as i32);
                            Pos::new(a.pos.x + di * f.x + dj * r.x, a.pos.y + di * f.y + dj * r.y)
                        }
                    }
                };
                for i in 0..h {
                    for j in 0..w {
                        let p = cell_at(i, j);
                        let k = i * w + j;
                        if submap.is_traversable(p) {
                            out[CH_FREE * plane + k] = 1.0;
                        } else if submap.is_known(p) {
                            out[CH_BLOCKED * plane + k] = 1.0;
                        }
                        if p == a.pos {
                            out[CH_AGENT * plane + k] = 1.0;
                        }
                        if p == self.task.goal {
                            out[CH_GOAL * plane + k] = 1.0;
                        }
                    }
                }
                if self.config.distance_plane {
                    let s = (h / 2).max(1) as f32;
                    let da = self.field.get(a.pos).map_or(0.0, |d| d as f32);
                    for i in 0..h {
                        for j in 0..w {
                            let p = cell_at(i, j);
                            if !submap.is_traversable(p) {
                                continue;
                            }
                            out[CH_DIST * plane + i * w + j] = match self.field.get(p) {
                                Some(d) => ((da - d as f32) / s).clamp(-1.0, 1.0),
                                None => -1.0,
                            };
                        }
                    }
                }
            }
            LocalObservation::View => {
                let v = self.config.view_size;
                let grid = self.grid.as_ref().expect("view grid built at restart");
                view_cells(
                    grid,
                    self.pose.pos,
                    self.pose.dir,
                    v,
                    false,
                    &mut self.view_cells,
                    &mut self.view_mask,
                );
                for i in 0..v {
                    for j in 0..v {
                        let k = i * v + j;
                        let p =
                            fnav_world::view::view_to_world(self.pose.pos, self.pose.dir, v, i, j);
                        if !self.view_mask[k] || !submap.is_known(p) {
                            out[CH_AGENT * plane + k] = 1.0;
                        } else if submap.is_traversable(p) {
                            out[CH_FREE * plane + k] = 1.0;
                        } else {
                            out[CH_BLOCKED * plane + k] = 1.0;
                        }
                        if self.view_mask[k] && p == self.task.goal {
                            out[CH_GOAL * plane + k] = 1.0;
                        }
                    }
                }
            }
        }
        if self.config.has_goal_vector() {
            let scale_side = self.config.view_side(side);
            let g = &mut out[planes..];
            goal_embedding(self.pose, self.task.goal, scale_side, g);
            if self.config.distance_plane {
                for v in &mut g[..3] {
                    *v = v.clamp(-1.0, 1.0);
                }
            }
        }
    }
}

/// The goal embedding (see the module docs) into `out[..GOAL_DIM]`.
pub fn goal_embedding(agent: Pose, goal: Pos, side: usize, out: &mut [f32]) {
    let (f, r) = (agent.dir.vec(), agent.dir.right_vec());
    let (dx, dy) = (goal.x - agent.pos.x, goal.y - agent.pos.y);
    let scale = (side / 2).max(1) as f32;
    let ahead = (dx * f.x + dy * f.y) as f32;
    let right = (dx * r.x + dy * r.y) as f32;
    out[0] = ahead / scale;
    out[1] = right / scale;
    out[2] = ((dx * dx + dy * dy) as f32).sqrt() / scale;
    for d in 0..4 {
        out[3 + d] = if agent.dir as usize == d { 1.0 } else { 0.0 };
    }
}

/// The submap as a world grid for the egocentric view: known cells as they are (closed doors
/// as walls, since the local task cannot open them), unseen cells as walls or unseen.
pub fn submap_grid(submap: &impl LocalMap, unseen_as_wall: bool) -> Grid {
    let side = submap.side();
    let mut g = Grid::new(side, side).expect("a submap has a positive side");
    for (i, &enc) in submap.cells().iter().enumerate() {
        let p = submap.pos(i);
        let cell = if enc[0] == 0 {
            if unseen_as_wall {
                Cell::WALL
            } else {
                Cell::UNSEEN
            }
        } else if submap.is_traversable(p) {
            Cell::decode(enc).unwrap_or(Cell::EMPTY)
        } else {
            Cell::decode(enc)
                .ok()
                .filter(|c| !c.see_behind())
                .unwrap_or(Cell::WALL)
        };
        g.set(p, cell);
    }
    g
}

/// Known-area buckets of [`EvalSummary::by_size`]: bucket `k` holds submaps with
/// `known_cells` in `(k * BUCKET_CELLS, (k + 1) * BUCKET_CELLS]`, reported by its upper edge.
pub const BUCKET_CELLS: u32 = 50;

/// One known-area bucket of an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeBucket {
    /// Upper edge of the bucket's known-area size (cells).
    pub known_cells_max: u32,
    /// Episodes in it.
    pub episodes: usize,
    /// Their success rate.
    pub success_rate: f64,
    /// Their mean SPL.
    pub spl: f64,
}

/// The episodes on canvases of one side (one map size).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SideBucket {
    /// Canvas side of the submaps (`2 * max(W, H) + 2` for a `W x H` layout).
    pub side: u32,
    /// Episodes in it.
    pub episodes: usize,
    /// Their success rate.
    pub success_rate: f64,
    /// Their mean SPL.
    pub spl: f64,
}

/// Upper edges of the goal-distance buckets of [`EvalSummary::by_distance`] (optimal action
/// counts; the last bucket holds everything longer).
pub const DISTANCE_EDGES: [u32; 7] = [10, 20, 40, 80, 160, 320, 640];

/// The episodes whose optimal action count lies in one range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DistanceBucket {
    /// The range's upper edge (inclusive; `None`: unbounded), after the previous edge.
    pub optimal_max: Option<u32>,
    /// Episodes in it.
    pub episodes: usize,
    /// Their success rate.
    pub success_rate: f64,
    /// Their mean SPL.
    pub spl: f64,
}

/// Success, SPL and return over evaluation episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    /// Episodes.
    pub episodes: usize,
    /// Fraction that reached the goal within the budget.
    pub success_rate: f64,
    /// Mean SPL.
    pub spl: f64,
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// The same per known-area bucket (empty buckets left out), smallest first.
    pub by_size: Vec<SizeBucket>,
    /// The same per canvas side, smallest first.
    pub by_side: Vec<SideBucket>,
    /// The same per goal distance (optimal actions, [`DISTANCE_EDGES`]; empty buckets left
    /// out), nearest first.
    pub by_distance: Vec<DistanceBucket>,
}

/// `(episodes, successes, SPL sum)` per key, in key order.
fn tally<K: Ord>(
    outcomes: &[LocalOutcome],
    key: impl Fn(&LocalOutcome) -> K,
) -> Vec<(K, usize, f64, f64)> {
    let mut m: std::collections::BTreeMap<K, (usize, f64, f64)> = Default::default();
    for o in outcomes {
        let b = m.entry(key(o)).or_default();
        b.0 += 1;
        b.1 += o.success as u8 as f64;
        b.2 += o.spl;
    }
    m.into_iter()
        .map(|(k, (e, s, p))| (k, e, s / e as f64, p / e as f64))
        .collect()
}

impl EvalSummary {
    /// Summarises `outcomes`.
    pub fn of(outcomes: &[LocalOutcome]) -> EvalSummary {
        let n = outcomes.len().max(1) as f64;
        let by_size = tally(outcomes, |o| {
            (o.known_cells.saturating_sub(1) / BUCKET_CELLS + 1) * BUCKET_CELLS
        });
        let by_side = tally(outcomes, |o| o.side);
        let by_distance = tally(outcomes, |o| {
            DISTANCE_EDGES
                .iter()
                .position(|&e| o.optimal <= e)
                .unwrap_or(DISTANCE_EDGES.len())
        });
        EvalSummary {
            episodes: outcomes.len(),
            success_rate: outcomes.iter().filter(|o| o.success).count() as f64 / n,
            spl: outcomes.iter().map(|o| o.spl).sum::<f64>() / n,
            mean_return: outcomes.iter().map(|o| o.episode_return).sum::<f64>() / n,
            by_size: by_size
                .into_iter()
                .map(|(max, e, s, p)| SizeBucket {
                    known_cells_max: max,
                    episodes: e,
                    success_rate: s,
                    spl: p,
                })
                .collect(),
            by_side: by_side
                .into_iter()
                .map(|(side, e, s, p)| SideBucket {
                    side,
                    episodes: e,
                    success_rate: s,
                    spl: p,
                })
                .collect(),
            by_distance: by_distance
                .into_iter()
                .map(|(k, e, s, p)| DistanceBucket {
                    optimal_max: DISTANCE_EDGES.get(k).copied(),
                    episodes: e,
                    success_rate: s,
                    spl: p,
                })
                .collect(),
        }
    }
}

/// The evaluation's choice of task for episode `i` of `episodes`: submaps spread evenly over
/// the known-area order (`i * len / episodes` when there are at least as many submaps as
/// episodes, `i % len` otherwise) and a task repeat that makes every episode distinct.
pub fn eval_task(
    source: &SubmapSource,
    i: u64,
    episodes: u64,
    planner: &mut PosePlanner,
) -> (usize, NavTask) {
    let len = source.len() as u64;
    let idx = if len >= episodes {
        (i as u128 * len as u128 / episodes.max(1) as u128) as u64
    } else {
        i % len
    };
    let repeat = i / len.max(1);
    (idx as usize, source.task(idx as usize, repeat, planner))
}

/// Plays one episode to its end with `policy` choosing actions from the pose (for oracles and
/// tests; learned policies are driven in batches by the learning crate's adapter).
pub fn play(
    config: &LocalTaskConfig,
    submap: &Submap,
    task: NavTask,
    mut policy: impl FnMut(&LocalEpisode) -> u32,
) -> LocalOutcome {
    let mut e = LocalEpisode::new(config, submap, task);
    while !e.done {
        let a = policy(&e);
        e.step(submap, a);
    }
    e.outcome()
}

/// The optimal next action from `pose` towards `goal` (a pose-space BFS), for the oracle
/// policy; `None` if the goal is unreachable or reached.
pub fn optimal_action(
    submap: &Submap,
    planner: &mut PosePlanner,
    pose: Pose,
    goal: Pos,
) -> Option<u32> {
    if pose.pos == goal {
        return None;
    }
    let (end, _) = planner.search_until(submap.plan_grid(), pose, |p| p.pos == goal)?;
    let mut plan = Vec::new();
    planner.path(end, &mut plan);
    plan.first().map(|a| match a {
        fnav_world::Action::Left => LEFT,
        fnav_world::Action::Right => RIGHT,
        _ => FORWARD,
    })
}

/// The pose-space cost-to-goal of one goal on one submap: for every pose `(cell, heading)` on a
/// known free cell, the fewest left/right/forward actions that bring the agent onto the goal
/// cell (any heading), by a reverse breadth-first search from the four goal poses. The
/// imitation oracle of the local policy: [`LocalEpisode::oracle_actions`] reads it.
#[derive(Clone, Debug, Default)]
pub struct PoseCostToGo {
    side: usize,
    goal: Pos,
    valid: bool,
    /// `cost[cell_index * 4 + heading]`, `u32::MAX` where the goal cannot be reached.
    cost: Vec<u32>,
    queue: std::collections::VecDeque<(Pos, Dir)>,
}

impl PoseCostToGo {
    /// The table for `goal` on `submap`.
    pub fn new(submap: &Submap, goal: Pos) -> PoseCostToGo {
        let mut t = PoseCostToGo::default();
        t.build(submap, goal);
        t
    }

    /// Rebuilds the table for `goal` on `submap`, reusing the buffers.
    pub fn build(&mut self, submap: &Submap, goal: Pos) {
        let side = submap.side();
        self.side = side;
        self.goal = goal;
        self.valid = true;
        self.cost.clear();
        self.cost.resize(side * side * 4, u32::MAX);
        self.queue.clear();
        let Some(g) = submap.index(goal).filter(|_| submap.is_traversable(goal)) else {
            return;
        };
        for d in Dir::ALL {
            self.cost[g * 4 + d as usize] = 0;
            self.queue.push_back((goal, d));
        }
        while let Some((p, d)) = self.queue.pop_front() {
            let c = self.cost[submap.index(p).unwrap_or(0) * 4 + d as usize];
            // Predecessors of (p, d): a left turn from (p, right of d), a right turn from
            // (p, left of d), and a forward step from the cell behind with the same heading.
            let behind = Pos::new(p.x - d.vec().x, p.y - d.vec().y);
            let preds = [
                Some((p, d.right())),
                Some((p, d.left())),
                submap.is_traversable(behind).then_some((behind, d)),
            ];
            for (q, e) in preds.into_iter().flatten() {
                let Some(i) = submap.index(q) else { continue };
                let slot = &mut self.cost[i * 4 + e as usize];
                if *slot == u32::MAX {
                    *slot = c + 1;
                    self.queue.push_back((q, e));
                }
            }
        }
    }

    /// Actions from `pose` to the goal (`None`: unreachable or off the submap).
    pub fn cost(&self, submap: &Submap, pose: Pose) -> Option<u32> {
        let i = submap.index(pose.pos)?;
        let c = *self.cost.get(i * 4 + pose.dir as usize)?;
        (c != u32::MAX).then_some(c)
    }

    /// Which actions from `pose` are on a shortest way to the goal (see
    /// [`LocalEpisode::oracle_actions`]).
    pub fn optimal_actions(&self, submap: &Submap, pose: Pose) -> [bool; NUM_ACTIONS] {
        let mut out = [false; NUM_ACTIONS];
        let Some(here) = self.cost(submap, pose).filter(|&c| c > 0) else {
            return out;
        };
        let f = pose.front();
        let next = [
            Pose::new(pose.pos, pose.dir.left()),
            Pose::new(pose.pos, pose.dir.right()),
            Pose::new(
                if submap.is_traversable(f) {
                    f
                } else {
                    pose.pos
                },
                pose.dir,
            ),
        ];
        for (a, n) in next.into_iter().enumerate() {
            out[a] = self.cost(submap, n).is_some_and(|c| c + 1 == here);
        }
        out
    }
}

/// A pose as plain numbers `(x, y, heading)`, for saved env states.
pub fn pose_parts(p: Pose) -> (i32, i32, u8) {
    (p.pos.x, p.pos.y, p.dir as u8)
}

/// The pose of [`pose_parts`]; `None` for a heading outside `0..4`.
pub fn pose_from_parts(x: i32, y: i32, dir: u8) -> Option<Pose> {
    Dir::from_index(dir)
        .ok()
        .map(|d| Pose::new(Pos::new(x, y), d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::submap::SubmapOrigin;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::{HashSet, VecDeque};

    const W: [u8; 3] = [2, 5, 0];
    const E: [u8; 3] = [1, 0, 0];
    const U: [u8; 3] = [0, 0, 0];

    /// A 6x6 canvas: an L-shaped corridor x in 1..=4 at y = 1, then x = 4, y in 1..=4; walls
    /// around it, the rest unseen.
    fn corridor() -> Submap {
        let mut cells = vec![U; 36];
        let idx = |x: usize, y: usize| x * 6 + y;
        for x in 0..6 {
            for y in 0..6 {
                if x <= 5 && y <= 2 || x >= 3 {
                    cells[idx(x, y)] = W;
                }
            }
        }
        for x in 1..=4 {
            cells[idx(x, 1)] = E;
        }
        for y in 1..=4 {
            cells[idx(4, y)] = E;
        }
        Submap::from_cells(6, &cells, SubmapOrigin::default()).unwrap()
    }

    /// The window: as wide as the canvas it is the old observation, value for value; on a
    /// canvas 3 times wider, the same window around the same agent sees the same cells, with
    /// the goal embedding scaled by the window, not the canvas.
    #[test]
    fn a_window_reads_any_canvas_and_equals_the_canvas_view_at_its_side() {
        let small = corridor();
        // The corridor copied into the middle of an 18x18 canvas (offset 6, 6).
        let mut cells = vec![U; 18 * 18];
        for (i, &c) in small.cells().iter().enumerate() {
            let p = small.pos(i);
            cells[(p.x as usize + 6) * 18 + p.y as usize + 6] = c;
        }
        let big = Submap::from_cells(18, &cells, SubmapOrigin::default()).unwrap();
        let agent = Pose::new(Pos::new(1, 1), Dir::Right);
        let shift = |p: Pos| Pos::new(p.x + 6, p.y + 6);
        let canvas = LocalTaskConfig {
            frame: Frame::Agent,
            ..LocalTaskConfig::default()
        };
        let window = LocalTaskConfig {
            window: 6,
            ..canvas.clone()
        };
        let obs = |cfg: &LocalTaskConfig, s: &Submap, pose: Pose, goal: Pos| {
            let mut e = LocalEpisode::new(cfg, s, task(pose, goal, s));
            let mut out = vec![0.0; cfg.obs_dim(s.side())];
            e.write_obs(s, &mut out);
            out
        };
        let goal = Pos::new(4, 4);
        let a = obs(&canvas, &small, agent, goal);
        assert_eq!(a, obs(&window, &small, agent, goal));
        let b = obs(
            &window,
            &big,
            Pose::new(shift(agent.pos), agent.dir),
            shift(goal),
        );
        assert_eq!(b.len(), a.len());
        assert_eq!(a, b);
        // Without the window the big canvas is a bigger input.
        assert_eq!(canvas.obs_dim(18), 4 * 18 * 18 + GOAL_DIM);
        // A window needs the agent frame.
        let bad = LocalTaskConfig {
            window: 6,
            ..LocalTaskConfig::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("frame"));
    }

    /// The distance plane against a BFS written here: every window cell holds
    /// `clamp((d(agent) - d(cell)) / (window / 2))` on traversable cells and 0 elsewhere, with
    /// any reward (the field is built for the plane, not only for the shortest-path reward);
    /// the goal offsets are clamped; without the flag the observation is the old one.
    #[test]
    fn the_distance_plane_matches_a_bfs_in_the_agent_frame() {
        let s = corridor();
        let bfs = |goal: Pos| {
            let mut d = std::collections::HashMap::new();
            let mut q = VecDeque::from([goal]);
            d.insert(goal, 0i32);
            while let Some(p) = q.pop_front() {
                for v in [
                    Pos::new(1, 0),
                    Pos::new(-1, 0),
                    Pos::new(0, 1),
                    Pos::new(0, -1),
                ] {
                    let n = Pos::new(p.x + v.x, p.y + v.y);
                    if s.is_traversable(n) && !d.contains_key(&n) {
                        d.insert(n, d[&p] + 1);
                        q.push_back(n);
                    }
                }
            }
            d
        };
        for (pose, goal, window) in [
            (Pose::new(Pos::new(1, 1), Dir::Right), Pos::new(4, 4), 6),
            (Pose::new(Pos::new(4, 3), Dir::Up), Pos::new(1, 1), 4),
            (Pose::new(Pos::new(3, 1), Dir::Left), Pos::new(4, 2), 8),
        ] {
            let cfg = LocalTaskConfig {
                reward: RewardKind::Sparse,
                frame: Frame::Agent,
                window,
                distance_plane: true,
                ..LocalTaskConfig::default()
            };
            cfg.validate().unwrap();
            assert_eq!(cfg.planes(6), (5, window, window));
            let mut e = LocalEpisode::new(&cfg, &s, task(pose, goal, &s));
            let mut out = vec![0.0; cfg.obs_dim(6)];
            e.write_obs(&s, &mut out);
            let d = bfs(goal);
            let half = (window / 2) as i32;
            let (f, r) = (pose.dir.vec(), pose.dir.right_vec());
            let plane = window * window;
            for i in 0..window {
                for j in 0..window {
                    let (di, dj) = (i as i32 - half, j as i32 - half);
                    let p = Pos::new(
                        pose.pos.x + di * f.x + dj * r.x,
                        pose.pos.y + di * f.y + dj * r.y,
                    );
                    let want = match d.get(&p) {
                        Some(&dp) => ((d[&pose.pos] - dp) as f32 / half as f32).clamp(-1.0, 1.0),
                        None => 0.0,
                    };
                    assert_eq!(out[CH_DIST * plane + i * window + j], want, "{p:?}");
                }
            }
            let g = &out[5 * plane..];
            assert!(g[..3].iter().all(|v| (-1.0..=1.0).contains(v)), "{g:?}");
            // Without the plane: four planes, the same first four.
            let old = LocalTaskConfig {
                distance_plane: false,
                ..cfg.clone()
            };
            let mut e = LocalEpisode::new(&old, &s, task(pose, goal, &s));
            let mut o4 = vec![0.0; old.obs_dim(6)];
            e.write_obs(&s, &mut o4);
            assert_eq!(o4[..4 * plane], out[..4 * plane]);
        }
        let bad = LocalTaskConfig {
            distance_plane: true,
            ..LocalTaskConfig::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("frame"));
    }

    fn task(start: Pose, goal: Pos, s: &Submap) -> NavTask {
        let mut pl = PosePlanner::new();
        NavTask {
            start,
            goal,
            optimal: s.optimal_actions(&mut pl, start, goal).unwrap(),
        }
    }

    #[test]
    fn hand_derived_rewards_budget_success_and_spl() {
        let s = corridor();
        // From (1,1) facing right to (4,3): 3 forward, 1 right turn, 2 forward = 6 actions.
        let t = task(Pose::new(Pos::new(1, 1), Dir::Right), Pos::new(4, 3), &s);
        assert_eq!(t.optimal, 6);
        assert_eq!(t.budget(), 22);
        for (kind, first) in [
            // After the first forward the agent is at (2,1): BFS 2 + 2 = 4 from (4,3).
            (RewardKind::ShortestPath, -0.4f32),
            // Euclidean from (2,1) to (4,3): sqrt(8).
            (RewardKind::Euclidean, -(0.1 * 8f64.sqrt()) as f32),
            (RewardKind::Sparse, 0.0),
        ] {
            let cfg = LocalTaskConfig {
                reward: kind,
                ..Default::default()
            };
            let mut e = LocalEpisode::new(&cfg, &s, t);
            let r = e.step(&s, FORWARD);
            assert!((r.reward - first).abs() < 1e-6, "{kind:?}: {}", r.reward);
            for a in [FORWARD, FORWARD, RIGHT, FORWARD] {
                assert!(!e.step(&s, a).reached);
            }
            let last = e.step(&s, FORWARD);
            assert!(last.reached && last.reward == 100.0 && e.done);
            let o = e.outcome();
            assert!(o.success && o.actions == 6 && (o.spl - 1.0).abs() < 1e-12);
        }
        // Shortest-path return of the optimal path by hand: d after each step 4,3,3(turn),..
        let cfg = LocalTaskConfig::default();
        let o = play(&cfg, &s, t, {
            let mut plan = vec![FORWARD, FORWARD, FORWARD, RIGHT, FORWARD, FORWARD].into_iter();
            move |_| plan.next().unwrap()
        });
        // d after steps: (2,1)=4, (3,1)=3, (4,1)=2, turn (4,1)=2, (4,2)=1, goal +100.
        assert!((o.episode_return - (100.0 - 0.1 * 12.0)).abs() < 1e-5);

        // Bumping into walls and turning wastes actions: SPL = optimal / actual.
        let mut e = LocalEpisode::new(&cfg, &s, t);
        for a in [
            LEFT, RIGHT, FORWARD, FORWARD, FORWARD, RIGHT, FORWARD, FORWARD,
        ] {
            e.step(&s, a);
        }
        let o = e.outcome();
        assert!(o.success && o.actions == 8 && (o.spl - 6.0 / 8.0).abs() < 1e-12);

        // The budget: turning in place forever times out after exactly 22 actions.
        let mut e = LocalEpisode::new(&cfg, &s, t);
        let mut n = 0;
        while !e.done {
            let r = e.step(&s, LEFT);
            n += 1;
            assert_eq!(r.timed_out, n == 22);
        }
        let o = e.outcome();
        assert!(!o.success && o.spl == 0.0 && o.actions == 22);

        // Forward into a wall or unseen does not move.
        let mut e = LocalEpisode::new(
            &cfg,
            &s,
            task(Pose::new(Pos::new(1, 1), Dir::Up), Pos::new(2, 1), &s),
        );
        e.step(&s, FORWARD);
        assert_eq!(e.pose.pos, Pos::new(1, 1));
        assert_eq!(spl(true, 5, 3), 1.0);
    }

    /// Breadth-first search over poses with the task's own step rule: the brute-force optimal.
    fn brute_force(s: &Submap, start: Pose, goal: Pos) -> Option<u32> {
        let cfg = LocalTaskConfig {
            reward: RewardKind::Sparse,
            ..Default::default()
        };
        let dummy = NavTask {
            start,
            goal,
            optimal: 1000,
        };
        let mut seen = HashSet::new();
        let mut q = VecDeque::new();
        seen.insert(start);
        q.push_back((start, 0u32));
        while let Some((p, d)) = q.pop_front() {
            if p.pos == goal {
                return Some(d);
            }
            for a in [LEFT, RIGHT, FORWARD] {
                let mut e = LocalEpisode::new(&cfg, s, dummy);
                e.pose = p;
                e.step(s, a);
                if seen.insert(e.pose) {
                    q.push_back((e.pose, d + 1));
                }
            }
        }
        None
    }

    fn random_submap(rng: &mut ChaCha8Rng, side: usize) -> Submap {
        let cells: Vec<[u8; 3]> = (0..side * side)
            .map(|_| match rng.random_range(0..10) {
                0..=5 => E,
                6..=8 => W,
                _ => U,
            })
            .collect();
        Submap::from_cells(side, &cells, SubmapOrigin::default()).unwrap()
    }

    #[test]
    fn optimal_counts_equal_brute_force_and_the_oracle_achieves_spl_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut pl = PosePlanner::new();
        let cfg = LocalTaskConfig::default();
        let mut checked = 0;
        for _ in 0..60 {
            let s = random_submap(&mut rng, 8);
            let Some(t) = s.sample_task(&mut rng, &mut pl) else {
                continue;
            };
            assert_eq!(Some(t.optimal), brute_force(&s, t.start, t.goal));
            let mut pl2 = PosePlanner::new();
            let o = play(&cfg, &s, t, |e| {
                optimal_action(&s, &mut pl2, e.pose, e.task.goal).unwrap()
            });
            assert!(o.success && o.actions == t.optimal && o.spl == 1.0);
            checked += 1;
        }
        assert!(checked > 30);
    }

    /// The reverse-BFS cost-to-goal equals the forward brute force from every pose, and the
    /// oracle labels exactly the actions after which the brute-force cost drops by one; an
    /// episode that follows any labelled action reaches the goal in the optimal count.
    #[test]
    fn oracle_labels_every_optimal_action_and_only_those() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut pl = PosePlanner::new();
        let cfg = LocalTaskConfig::default();
        let mut ties = 0;
        let mut checked = 0;
        for _ in 0..40 {
            let s = random_submap(&mut rng, 7);
            let Some(t) = s.sample_task(&mut rng, &mut pl) else {
                continue;
            };
            let table = PoseCostToGo::new(&s, t.goal);
            for i in 0..49 {
                let p = s.pos(i);
                if !s.is_traversable(p) {
                    continue;
                }
                for d in Dir::ALL {
                    let pose = Pose::new(p, d);
                    let bf = brute_force(&s, pose, t.goal);
                    assert_eq!(table.cost(&s, pose), bf, "{pose:?}");
                    let labels = table.optimal_actions(&s, pose);
                    for a in [LEFT, RIGHT, FORWARD] {
                        let mut e = LocalEpisode::new(&cfg, &s, t);
                        e.pose = pose;
                        e.step(&s, a);
                        let after = brute_force(&s, e.pose, t.goal);
                        let want = bf.is_some_and(|c| c > 0 && after == Some(c - 1));
                        assert_eq!(labels[a as usize], want, "{pose:?} action {a}");
                    }
                    ties += (labels.iter().filter(|&&l| l).count() > 1) as u32;
                }
            }
            // Any labelled action, always the last one of several, still gives SPL 1.
            let o = play(&cfg, &s, t, |e| {
                let m = table.optimal_actions(&s, e.pose);
                (0..3).rev().find(|&a| m[a]).unwrap() as u32
            });
            assert!(o.success && o.actions == t.optimal);
            let mut e = LocalEpisode::new(&cfg, &s, t);
            assert_eq!(e.oracle_cost(&s), Some(t.optimal));
            checked += 1;
        }
        assert!(checked > 20 && ties > 0, "checked {checked}, ties {ties}");
    }

    #[test]
    fn observations_mark_map_agent_goal_and_embedding() {
        let s = corridor();
        let t = task(Pose::new(Pos::new(1, 1), Dir::Right), Pos::new(4, 3), &s);
        let cfg = LocalTaskConfig::default();
        let mut e = LocalEpisode::new(&cfg, &s, t);
        let mut obs = vec![0.0; cfg.obs_dim(6)];
        e.write_obs(&s, &mut obs);
        let plane = 36;
        let at = |c: usize, x: usize, y: usize| obs[c * plane + x * 6 + y];
        assert_eq!(at(CH_FREE, 2, 1), 1.0);
        assert_eq!(at(CH_BLOCKED, 0, 0), 1.0);
        assert_eq!(at(CH_FREE, 0, 5) + at(CH_BLOCKED, 0, 5), 0.0, "unseen");
        assert_eq!(at(CH_AGENT, 1, 1), 1.0);
        assert_eq!(at(CH_GOAL, 4, 3), 1.0);
        let g = &obs[4 * plane..];
        // Goal 3 ahead (+x) and 2 to the right (+y) of an agent facing right; side/2 = 3.
        assert_eq!(&g[..2], &[1.0, 2.0 / 3.0]);
        assert_eq!(&g[3..], &[1.0, 0.0, 0.0, 0.0]);

        // The agent frame: the agent at the window centre, the cell ahead at [4][3].
        let cfg_a = LocalTaskConfig {
            frame: Frame::Agent,
            ..Default::default()
        };
        let mut e = LocalEpisode::new(&cfg_a, &s, t);
        e.write_obs(&s, &mut obs);
        let at = |c: usize, i: usize, j: usize| obs[c * plane + i * 6 + j];
        assert_eq!(at(CH_AGENT, 3, 3), 1.0);
        assert_eq!(at(CH_FREE, 4, 3), 1.0, "(2,1) is ahead");
        assert_eq!(at(CH_BLOCKED, 3, 2), 1.0, "(1,0) is on the left");

        // The view: 7x7, agent at [3][6] facing up, the cell ahead at [3][5].
        let cfg_v = LocalTaskConfig {
            observation: LocalObservation::View,
            goal_vector: false,
            ..Default::default()
        };
        assert_eq!(cfg_v.obs_dim(6), 4 * 49);
        let mut e = LocalEpisode::new(&cfg_v, &s, t);
        let mut obs = vec![0.0; cfg_v.obs_dim(6)];
        e.write_obs(&s, &mut obs);
        let at = |obs: &[f32], c: usize, i: usize, j: usize| obs[c * 49 + i * 7 + j];
        assert_eq!(at(&obs, CH_FREE, 3, 6), 1.0);
        assert_eq!(at(&obs, CH_FREE, 3, 5), 1.0);
        assert_eq!(at(&obs, CH_BLOCKED, 2, 6), 1.0, "wall (1,0) on the left");
        for a in [FORWARD, FORWARD] {
            e.step(&s, a);
        }
        e.write_obs(&s, &mut obs);
        // At (3,1) facing right: the goal (4,3) is 1 ahead, 2 right: view [5][5].
        assert_eq!(at(&obs, CH_GOAL, 5, 5), 1.0);
    }

    #[test]
    fn curriculum_walks_the_order_then_draws_uniformly() {
        let c = Curriculum {
            num_envs: 4,
            repeats: 20,
            len: 10,
            seed: 0,
        };
        assert_eq!(c.pick(1, 0).0, 1);
        assert_eq!(c.pick(1, 19).0, 1);
        assert_eq!(c.pick(1, 20).0, 5);
        assert_eq!(c.pick(1, 40).0, 9);
        assert!(c.pick(3, 40).0 < 10, "past the end: uniform");
        assert_ne!(c.pick(0, 0).1, c.pick(1, 0).1, "tasks differ between envs");
        assert_eq!(c.progress(3, 100), 1.0);
    }

    #[test]
    fn summary_buckets_by_known_area() {
        let o = |k: u32, s: bool| LocalOutcome {
            known_cells: k,
            side: 40,
            optimal: 4,
            actions: 8,
            success: s,
            spl: spl(s, 4, 8),
            episode_return: 1.0,
        };
        let sum = EvalSummary::of(&[o(10, true), o(50, false), o(51, true)]);
        assert_eq!(sum.episodes, 3);
        assert!((sum.success_rate - 2.0 / 3.0).abs() < 1e-12);
        assert!((sum.spl - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(sum.by_size.len(), 2);
        assert_eq!(sum.by_size[0].known_cells_max, 50);
        assert_eq!(sum.by_size[0].episodes, 2);
        assert_eq!(sum.by_size[1].known_cells_max, 100);
        // Every episode has optimal 4 on a 40 canvas: one side bucket, one distance bucket.
        assert_eq!(sum.by_side.len(), 1);
        assert_eq!((sum.by_side[0].side, sum.by_side[0].episodes), (40, 3));
        assert_eq!(sum.by_distance.len(), 1);
        assert_eq!(sum.by_distance[0].optimal_max, Some(10));
        let far = |opt: u32| LocalOutcome {
            optimal: opt,
            side: 130,
            ..o(10, true)
        };
        let sum = EvalSummary::of(&[far(10), far(11), far(640), far(641), o(1, false)]);
        let edges: Vec<_> = sum
            .by_distance
            .iter()
            .map(|b| (b.optimal_max, b.episodes))
            .collect();
        assert_eq!(
            edges,
            [(Some(10), 2), (Some(20), 1), (Some(640), 1), (None, 1)]
        );
        assert_eq!(
            sum.by_side.iter().map(|b| b.side).collect::<Vec<_>>(),
            [40, 130]
        );
    }
}
