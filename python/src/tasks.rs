//! The exploration tasks of `fnav-tasks` for `frontier_nav.tasks`: the global proposal task,
//! the frontier-selection task and the local navigation task on submaps, one env
//! ([`CoreTask`]) or N stepped together ([`CoreTaskVec`]).
//!
//! **Configs** come from Python as JSON of the keyword arguments and are read by the Rust
//! serde structs themselves (`GlobalConfig`, `FrontierTaskConfig`, `LocalTaskConfig`, ...), so
//! the field names, defaults, enum spellings (`"dense"`, `"agent"`, `"on-change"`) and the
//! "unknown field" errors are the CLI's.
//!
//! **Seeds** are the Rust trainers' and the protocol's ([`Seeder`]): a reset with seed `S`
//! below 90000 starts episode `k` of env `i` (of `N`) with `Task::start(EpisodeIndex { seed:
//! S, env: i, episode: k, num_envs: N })`, the rule of the trainers' vector env (layout seed
//! `(S + i + k N) mod 90000`, held-out layouts skipped); from 90000 on the episode is the
//! `(i + k N)`-th seed of the protocol's seed stream from `S` (validation `90000..100000`:
//! consecutive seeds whose layout is not held out; evaluation from 100000: `S + i + k N`, or
//! with `held_out_layouts` only the held-out layouts). The local task's episodes are picked by
//! its curriculum (`CurriculumSlot`), its seed mixed with `S`.
//!
//! Nothing here panics on input from Python: configs, actions and targets are checked and
//! errors become `ValueError`s.

use std::path::Path;
use std::sync::Arc;

use fnav_mapping::Frontiers;
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, MAP_CHANNELS};
use fnav_tasks::global_task::{CellEncoding, GlobalConfig, GlobalTask, Waste};
use fnav_tasks::local_task::{CurriculumConfig, LocalTaskConfig};
use fnav_tasks::local_train::CurriculumSlot;
use fnav_tasks::seeds::{EpisodeSeeds, Seeds, VALIDATION_SEED};
use fnav_tasks::task::{EpisodeIndex, Task, TaskAction};
use fnav_tasks::{ExpertConfig, SubmapConfig, SubmapSource};
use fnav_world::Pos;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use serde::Deserialize;

use crate::errors;

/// `propose` takes cells at most this many canvas sides off the canvas (any such proposal
/// is wasted as off the canvas), so that the observation's history offsets stay bounded.
const PROPOSE_MARGIN: i64 = 1;

/// One task of any kind (enum dispatch: `Task` has an associated type).
#[derive(Clone)]
enum AnyTask {
    Global {
        task: GlobalTask,
        frontiers: Frontiers,
        /// What the last proposal did (for `info`).
        last: Option<(Pos, Option<Waste>)>,
    },
    Frontier(FrontierTask),
    Local(CurriculumSlot),
}

/// Which task a core runs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Global,
    Frontier,
    Local,
}

/// Where the submaps of the local task come from (the `data` keyword argument).
#[derive(Clone, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct LocalData {
    /// Layout id of the expert episodes.
    env: String,
    /// First expert seed (below 100000: layouts that are not held out).
    seed: u64,
    /// Expert episodes.
    episodes: u64,
    /// From seed 100000: keep only held-out layouts.
    held_out_layouts: bool,
    /// Read the submaps of an expert dataset directory (`frontier-nav data expert`) instead.
    dir: Option<String>,
    /// Which snapshots become submaps.
    submaps: SubmapConfig,
}

impl Default for LocalData {
    fn default() -> Self {
        // The defaults of `train local`'s training data (`DataConfig`).
        LocalData {
            env: "MiniGrid-FourRooms-v0".into(),
            seed: 0,
            episodes: 200,
            held_out_layouts: false,
            dir: None,
            submaps: SubmapConfig::default(),
        }
    }
}

/// The local task's keyword arguments: `task` (`LocalTaskConfig`), `data`, `curriculum`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct LocalSpec {
    task: LocalTaskConfig,
    data: LocalData,
    curriculum: CurriculumRepeats,
}

/// `CurriculumConfig` less `num_envs` (the env count).
#[derive(Clone, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct CurriculumRepeats {
    repeats: u32,
    seed: u64,
}

impl Default for CurriculumRepeats {
    fn default() -> Self {
        let d = CurriculumConfig::default();
        CurriculumRepeats {
            repeats: d.repeats,
            seed: d.seed,
        }
    }
}

fn config_err(e: impl std::fmt::Display) -> PyErr {
    errors::value(e.to_string())
}

fn parse<T: for<'de> Deserialize<'de>>(what: &str, json: &str) -> PyResult<T> {
    serde_json::from_str(json).map_err(|e| errors::value(format!("{what}: {e}")))
}

/// `n` tasks of `kind` from the JSON config (also the layout for the seed streams).
fn build(kind: &str, json: &str, n: usize) -> PyResult<(Kind, Vec<AnyTask>)> {
    match kind {
        "global" => {
            let cfg: GlobalConfig = parse("global task config", json)?;
            let task = GlobalTask::new(cfg).map_err(config_err)?;
            let t = AnyTask::Global {
                task,
                frontiers: Frontiers::new(),
                last: None,
            };
            Ok((Kind::Global, vec![t; n]))
        }
        "frontier" => {
            let cfg: FrontierTaskConfig = parse("frontier task config", json)?;
            let task = FrontierTask::new(cfg).map_err(config_err)?;
            Ok((Kind::Frontier, vec![AnyTask::Frontier(task); n]))
        }
        "local" => {
            let spec: LocalSpec = parse("local task config", json)?;
            let d = &spec.data;
            let source = match &d.dir {
                Some(dir) => SubmapSource::from_shards(Path::new(dir), d.submaps.clone()),
                None => {
                    if d.episodes == 0 || d.episodes > 1_000_000 {
                        return Err(errors::value(format!(
                            "data.episodes must be in 1..=1000000, got {}",
                            d.episodes
                        )));
                    }
                    let expert = ExpertConfig {
                        env: d.env.clone(),
                        episodes: d.episodes,
                        seed: d.seed,
                        held_out_layouts: d.held_out_layouts,
                        ..ExpertConfig::default()
                    };
                    SubmapSource::generate(&expert, d.submaps.clone())
                }
            }
            .map_err(|e| errors::value(format!("local task submaps: {e}")))?;
            if source.is_empty() {
                return Err(errors::value(
                    "local task: the expert data gave no submaps".into(),
                ));
            }
            let cur = CurriculumConfig {
                num_envs: n,
                repeats: spec.curriculum.repeats,
                seed: spec.curriculum.seed,
            };
            let slots =
                CurriculumSlot::slots(Arc::new(source), spec.task, &cur).map_err(config_err)?;
            Ok((Kind::Local, slots.into_iter().map(AnyTask::Local).collect()))
        }
        _ => Err(errors::value(format!(
            "unknown task {kind:?} (global, frontier or local)"
        ))),
    }
}

impl AnyTask {
    fn obs_dim(&self) -> usize {
        match self {
            AnyTask::Global { task, .. } => Task::obs_dim(task),
            AnyTask::Frontier(t) => Task::obs_dim(t),
            AnyTask::Local(t) => Task::obs_dim(t),
        }
    }

    /// Actions: `Some(n)` discrete, `None` the global task's `(u, v)`.
    fn discrete(&self) -> Option<usize> {
        match self {
            AnyTask::Global { .. } => None,
            AnyTask::Frontier(t) => Some(t.layout().max_candidates),
            AnyTask::Local(_) => Some(fnav_tasks::local_task::NUM_ACTIONS),
        }
    }

    fn mask_len(&self) -> usize {
        match self {
            AnyTask::Frontier(t) => t.layout().max_candidates,
            _ => 0,
        }
    }

    /// `(cells, cell_low, bound)`: the leading `cells` observation entries are cells (0/1,
    /// or -1/0/1 for signed cells); every entry after them lies in `[-bound, bound]`.
    fn obs_bounds(&self) -> (usize, f32, f32) {
        match self {
            AnyTask::Global { task, .. } => {
                let l = task.obs_layout();
                let signed = task.config().cells == CellEncoding::Signed;
                // History offsets / r_max: a proposal lies within PROPOSE_MARGIN canvas sides
                // of the canvas (`propose` checks it) or within r_max + 1 of the agent.
                let c = task.executor().map().side() as f64;
                let r = task.config().r_max;
                let bound = ((2.0 * PROPOSE_MARGIN as f64 + 1.0) * c + r + 1.0) / r;
                (
                    l.channels * l.side * l.side,
                    if signed { -1.0 } else { 0.0 },
                    bound as f32,
                )
            }
            AnyTask::Frontier(t) => {
                // Features are costs, distances and sizes over fixed scales: a pose-space cost
                // is at most the 4 C^2 poses, every other feature less.
                let c = t.layout().side as f32;
                (
                    MAP_CHANNELS * t.layout().side * t.layout().side,
                    0.0,
                    4.0 * c * c,
                )
            }
            AnyTask::Local(t) => {
                let side = t.source().get(0).side();
                let (c, h, w) = t.config().planes(side);
                // The goal embedding: offsets over side / 2, at most 2 sqrt(2).
                (c * h * w, 0.0, 3.0)
            }
        }
    }

    fn on_reset(&mut self, seed: u64) {
        if let AnyTask::Local(t) = self {
            t.on_reset(seed);
        }
    }

    fn start_train(&mut self, at: EpisodeIndex) {
        match self {
            AnyTask::Global { task, last, .. } => {
                task.start(at);
                *last = None;
            }
            AnyTask::Frontier(t) => t.start(at),
            AnyTask::Local(t) => t.start(at),
        }
    }

    fn reset_to(&mut self, seed: u64) {
        match self {
            AnyTask::Global { task, last, .. } => {
                task.reset(seed);
                *last = None;
            }
            AnyTask::Frontier(t) => t.reset(seed),
            AnyTask::Local(_) => {}
        }
    }

    /// A layout to draw protocol seed streams from (global and frontier tasks).
    fn layout(&self) -> Option<Arc<dyn fnav_world::Layout>> {
        match self {
            AnyTask::Global { task, .. } => Some(task.executor().env().layout().clone()),
            AnyTask::Frontier(t) => Some(t.executor().env().layout().clone()),
            AnyTask::Local(_) => None,
        }
    }

    fn write_obs(&mut self, obs: &mut [f32], mask: &mut [bool]) {
        match self {
            AnyTask::Global { task, .. } => GlobalTask::write_obs(task, obs),
            AnyTask::Frontier(t) => {
                FrontierTask::write_obs(t, obs, mask);
            }
            AnyTask::Local(t) => t.write_obs(obs, mask),
        }
    }

    /// One step; `Err` is a bad action (the task is unchanged).
    fn step(&mut self, discrete: u32, uv: [f32; 2]) -> Result<(f64, bool, bool), String> {
        match self {
            AnyTask::Global { task, last, .. } => {
                if !(uv[0].is_finite() && uv[1].is_finite()) {
                    return Err(format!("the action must be finite, got {uv:?}"));
                }
                let out = task.step_polar(uv[0] as f64, uv[1] as f64);
                *last = Some((out.target, out.waste));
                Ok((out.reward, out.covered, out.truncated))
            }
            AnyTask::Frontier(t) => {
                if t.done() {
                    return Err("step() after the episode ended; reset first".into());
                }
                let s = Task::step(t, TaskAction::Discrete(discrete))?;
                Ok((s.reward, s.terminated, s.truncated))
            }
            AnyTask::Local(t) => {
                if discrete as usize >= fnav_tasks::local_task::NUM_ACTIONS {
                    return Err(format!(
                        "action must be 0 (left), 1 (right) or 2 (forward), got {discrete}"
                    ));
                }
                let s = Task::step(t, TaskAction::Discrete(discrete))?;
                Ok((s.reward, s.terminated, s.truncated))
            }
        }
    }
}

/// The episode seeds of one reset (see the module docs).
#[derive(Clone)]
struct Seeder {
    seed: u64,
    stream: Option<EpisodeSeeds>,
}

impl Seeder {
    fn new(
        seed: u64,
        held_out: bool,
        layout: Option<Arc<dyn fnav_world::Layout>>,
    ) -> PyResult<Self> {
        if held_out && seed < fnav_tasks::seeds::EVAL_SEED {
            return Err(errors::value(format!(
                "held_out_layouts needs evaluation seeds (100000 and above), got seed {seed}"
            )));
        }
        let stream = match layout {
            Some(l) if seed >= VALIDATION_SEED => Some(Seeds::new(seed, held_out).stream(&l)),
            _ => None,
        };
        Ok(Seeder { seed, stream })
    }

    fn start(&mut self, task: &mut AnyTask, at: EpisodeIndex) -> Result<(), String> {
        match &mut self.stream {
            None => task.start_train(at),
            Some(s) => {
                let k = (at.env as u64)
                    .checked_add(
                        at.episode
                            .checked_mul(at.num_envs as u64)
                            .ok_or("too many episodes")?,
                    )
                    .ok_or("too many episodes")?;
                task.reset_to(s.nth(k)?);
            }
        }
        Ok(())
    }
}

/// The current episode's layout seed and counters, for `info`.
fn info<'py>(py: Python<'py>, task: &AnyTask, seeder_seed: u64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match task {
        AnyTask::Global { task, last, .. } => {
            d.set_item("layout_seed", task.executor().seed())?;
            d.set_item("proposals", task.proposals())?;
            d.set_item("used", task.used())?;
            d.set_item("steps", task.steps())?;
            d.set_item("coverage", task.executor().coverage().fraction())?;
            d.set_item("waste_streak", task.waste_streak())?;
            if let Some((t, w)) = last {
                d.set_item("target", (t.x, t.y))?;
                let waste = w.map(|w| match w {
                    Waste::OffCanvas => "off-canvas",
                    Waste::Unseen => "unseen",
                    Waste::Obstacle => "obstacle",
                    Waste::OwnCell => "own-cell",
                    Waste::CutOff => "cut-off",
                });
                d.set_item("waste", waste)?;
            }
        }
        AnyTask::Frontier(t) => {
            d.set_item("layout_seed", t.executor().seed())?;
            d.set_item("candidates", t.count())?;
            d.set_item("decisions", t.decisions())?;
            d.set_item("steps", t.steps())?;
            d.set_item("coverage", t.executor().coverage().fraction())?;
            d.set_item("stuck", t.stuck())?;
        }
        AnyTask::Local(t) => {
            let o = t.outcome();
            d.set_item("curriculum_seed", t.curriculum().seed)?;
            d.set_item("known_cells", o.known_cells)?;
            d.set_item("optimal", o.optimal)?;
            d.set_item("actions", o.actions)?;
            d.set_item("success", o.success)?;
            d.set_item("spl", o.spl)?;
        }
    }
    d.set_item("reset_seed", seeder_seed)?;
    Ok(d)
}

fn check_uv(a: &[f32]) -> PyResult<[f32; 2]> {
    match a {
        [u, v] => Ok([*u, *v]),
        _ => Err(errors::value(format!(
            "the global task's action is (u, v): 2 values, got {}",
            a.len()
        ))),
    }
}

/// One exploration-task env for `frontier_nav.tasks` (see the module docs).
#[pyclass(module = "frontier_nav._frontier_nav")]
pub struct CoreTask {
    kind: Kind,
    task: AnyTask,
    seeder: Option<Seeder>,
    episode: u64,
    held_out: bool,
    obs: Vec<f32>,
    mask: Vec<bool>,
    done: bool,
    closed: bool,
}

impl CoreTask {
    fn ready(&self, call: &str) -> PyResult<()> {
        if self.closed {
            return Err(errors::lifecycle(&format!("{call}() on a closed env")));
        }
        if self.seeder.is_none() {
            return Err(errors::lifecycle(&format!("{call}() before reset()")));
        }
        Ok(())
    }

    fn observation<'py>(
        &mut self,
        py: Python<'py>,
    ) -> (
        Bound<'py, PyArray1<f32>>,
        Option<Bound<'py, PyArray1<bool>>>,
    ) {
        self.task.write_obs(&mut self.obs, &mut self.mask);
        let obs = PyArray1::from_slice(py, &self.obs);
        let mask = (self.kind == Kind::Frontier).then(|| PyArray1::from_slice(py, &self.mask));
        (obs, mask)
    }
}

/// `(obs, mask or None, info)`.
type ResetOut<'py> = (
    Bound<'py, PyArray1<f32>>,
    Option<Bound<'py, PyArray1<bool>>>,
    Bound<'py, PyDict>,
);

/// `(obs, mask or None, reward, terminated, truncated, info)`.
type StepOut<'py> = (
    Bound<'py, PyArray1<f32>>,
    Option<Bound<'py, PyArray1<bool>>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// What one env's step returned: `(reward, terminated, truncated)` or the error.
type Stepped = Result<(f64, bool, bool), String>;

#[pymethods]
impl CoreTask {
    /// `kind` (`"global"`, `"frontier"`, `"local"`) with its config as JSON.
    #[new]
    #[pyo3(signature = (kind, config, *, held_out_layouts=false))]
    fn new(py: Python<'_>, kind: &str, config: &str, held_out_layouts: bool) -> PyResult<CoreTask> {
        let (kind, mut tasks) = py.detach(|| build(kind, config, 1))?;
        let task = tasks.pop().ok_or_else(|| errors::value("no task".into()))?;
        Ok(CoreTask {
            kind,
            obs: vec![0.0; task.obs_dim()],
            mask: vec![false; task.mask_len()],
            task,
            seeder: None,
            episode: 0,
            held_out: held_out_layouts,
            done: false,
            closed: false,
        })
    }

    /// `(obs_dim, cell_len, cell_low, scalar bound, discrete actions or None, mask length)`.
    fn spec(&self) -> (usize, usize, f32, f32, Option<usize>, usize) {
        let (n, lo, b) = self.task.obs_bounds();
        (
            self.task.obs_dim(),
            n,
            lo,
            b,
            self.task.discrete(),
            self.task.mask_len(),
        )
    }

    /// Starts an episode: with a seed, episode 0 of that seed; without, the next episode of
    /// the last seed. Returns `(obs, mask or None, info)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<ResetOut<'py>> {
        if self.closed {
            return Err(errors::lifecycle("reset() on a closed env"));
        }
        match seed {
            Some(s) => {
                self.seeder = Some(Seeder::new(s, self.held_out, self.task.layout())?);
                self.episode = 0;
                self.task.on_reset(s);
            }
            None if self.seeder.is_none() => {
                return Err(errors::value("the first reset() needs a seed".into()));
            }
            None => self.episode += 1,
        }
        let at_seed = self.seeder.as_ref().map_or(0, |s| s.seed);
        let at = EpisodeIndex {
            seed: at_seed,
            env: 0,
            episode: self.episode,
            num_envs: 1,
        };
        let (seeder, task) = (self.seeder.as_mut().expect("seeded above"), &mut self.task);
        py.detach(|| seeder.start(task, at))
            .map_err(errors::value)?;
        self.done = false;
        let (obs, mask) = self.observation(py);
        let info = info(py, &self.task, at_seed)?;
        Ok((obs, mask, info))
    }

    /// One step: a discrete action (frontier, local) or `(u, v)` (global). Returns `(obs,
    /// mask or None, reward, terminated, truncated, info)`.
    #[pyo3(signature = (action=0, uv=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: u32,
        uv: Option<PyReadonlyArray1<'py, f32>>,
    ) -> PyResult<StepOut<'py>> {
        self.ready("step")?;
        if self.done {
            return Err(errors::lifecycle(
                "step() after the episode ended; call reset()",
            ));
        }
        let uv = match (self.kind, uv) {
            (Kind::Global, Some(a)) => check_uv(a.as_slice().map_err(config_err)?)?,
            (Kind::Global, None) => {
                return Err(errors::value("the global task needs (u, v)".into()));
            }
            (_, _) => [0.0, 0.0],
        };
        if self.kind == Kind::Frontier
            && (action as usize >= self.mask.len() || !self.mask[action as usize])
        {
            return Err(errors::value(format!(
                "action {action} is masked out: this decision has {} candidates (see info['action_mask'])",
                self.mask.iter().filter(|&&m| m).count()
            )));
        }
        let task = &mut self.task;
        let (r, te, tr) = py.detach(|| task.step(action, uv)).map_err(errors::value)?;
        self.done = te || tr;
        let (obs, mask) = self.observation(py);
        let info = info(py, &self.task, self.seeder.as_ref().map_or(0, |s| s.seed))?;
        Ok((obs, mask, r, te, tr, info))
    }

    /// Global task: the canvas cell the nearest-frontier proposer would propose now (the
    /// target of the nearest frontier cluster), or `None` when no frontier is left.
    fn nearest_frontier_target(&mut self) -> PyResult<Option<(i32, i32)>> {
        self.ready("nearest_frontier_target")?;
        match &mut self.task {
            AnyTask::Global {
                task, frontiers, ..
            } => Ok(task.nearest_frontier_target(frontiers).map(|p| (p.x, p.y))),
            _ => Err(errors::value(
                "nearest_frontier_target() is for the global task".into(),
            )),
        }
    }

    /// Global task: proposes canvas cell `(x, y)` directly (as the protocol's nearest-frontier
    /// and frontier-selection proposers do). Returns what `step` returns.
    fn propose<'py>(&mut self, py: Python<'py>, x: i32, y: i32) -> PyResult<StepOut<'py>> {
        self.ready("propose")?;
        if self.done {
            return Err(errors::lifecycle(
                "propose() after the episode ended; call reset()",
            ));
        }
        let AnyTask::Global { task, last, .. } = &mut self.task else {
            return Err(errors::value("propose() is for the global task".into()));
        };
        let c = task.executor().map().side() as i64;
        let m = PROPOSE_MARGIN * c;
        if !(-m..c + m).contains(&(x as i64)) || !(-m..c + m).contains(&(y as i64)) {
            return Err(errors::value(format!(
                "target ({x}, {y}) is more than {PROPOSE_MARGIN} canvas sides off the {c}x{c} canvas"
            )));
        }
        let out = py.detach(|| task.propose(Pos::new(x, y)));
        *last = Some((out.target, out.waste));
        self.done = out.covered || out.truncated;
        let (obs, mask) = self.observation(py);
        let info = info(py, &self.task, self.seeder.as_ref().map_or(0, |s| s.seed))?;
        Ok((obs, mask, out.reward, out.covered, out.truncated, info))
    }

    /// Global task: the canvas cell the polar action `(u, v)` proposes now (after the
    /// config's `polar` fold), without proposing it.
    fn polar_target(&self, u: f64, v: f64) -> PyResult<(i32, i32)> {
        self.ready("polar_target")?;
        match &self.task {
            AnyTask::Global { task, .. } => {
                let p = task.polar_target(u, v);
                Ok((p.x, p.y))
            }
            _ => Err(errors::value(
                "polar_target() is for the global task".into(),
            )),
        }
    }

    /// Global task: the agent's canvas pose `(x, y, heading)`.
    fn agent(&self) -> PyResult<(i32, i32, u8)> {
        self.ready("agent")?;
        match &self.task {
            AnyTask::Global { task, .. } => {
                let a = task.executor().map().agent();
                Ok((a.pos.x, a.pos.y, a.dir as u8))
            }
            AnyTask::Frontier(t) => {
                let a = t.executor().map().agent();
                Ok((a.pos.x, a.pos.y, a.dir as u8))
            }
            AnyTask::Local(_) => Err(errors::value(
                "agent() is for the global and frontier tasks".into(),
            )),
        }
    }

    /// Local task: the oracle's labels at the current pose (every action that starts a
    /// shortest way to the goal), `[left, right, forward]`.
    fn oracle_actions(&mut self) -> PyResult<Vec<bool>> {
        self.ready("oracle_actions")?;
        match &mut self.task {
            AnyTask::Local(t) => Ok(t.oracle_actions().to_vec()),
            _ => Err(errors::value(
                "oracle_actions() is for the local task".into(),
            )),
        }
    }

    /// Local task: number of submaps.
    fn num_submaps(&self) -> PyResult<usize> {
        match &self.task {
            AnyTask::Local(t) => Ok(t.source().len()),
            _ => Err(errors::value("num_submaps() is for the local task".into())),
        }
    }

    /// The canvas side of the observed map (global and frontier tasks; the submap side for
    /// the local task).
    fn canvas_side(&self) -> usize {
        match &self.task {
            AnyTask::Global { task, .. } => task.executor().map().side(),
            AnyTask::Frontier(t) => t.layout().side,
            AnyTask::Local(t) => t.source().get(0).side(),
        }
    }

    /// Later calls raise.
    fn close(&mut self) {
        self.closed = true;
    }
}

/// N tasks stepped together with same-step autoreset, into numpy arrays it owns.
#[pyclass(module = "frontier_nav._frontier_nav")]
pub struct CoreTaskVec {
    kind: Kind,
    tasks: Vec<AnyTask>,
    started: Vec<u64>,
    held_out: bool,
    seeder: Option<Seeder>,
    dim: usize,
    mlen: usize,
    /// Per-step results of the parallel part (reused).
    results: Vec<Stepped>,
    obs: Py<PyArray2<f32>>,
    final_obs: Py<PyArray2<f32>>,
    mask: Py<PyArray2<bool>>,
    final_mask: Py<PyArray2<bool>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    ended: Py<PyArray1<bool>>,
    pool: Option<rayon::ThreadPool>,
    closed: bool,
}

fn slice_err(e: impl std::fmt::Display) -> PyErr {
    errors::lifecycle(&format!("output array is not contiguous: {e}"))
}

#[pymethods]
impl CoreTaskVec {
    /// `num_envs` tasks of `kind` with its JSON config; `num_threads` > 1 steps them on a
    /// rayon pool of that many threads.
    #[new]
    #[pyo3(signature = (kind, config, *, num_envs, held_out_layouts=false, num_threads=1))]
    fn new(
        py: Python<'_>,
        kind: &str,
        config: &str,
        num_envs: usize,
        held_out_layouts: bool,
        num_threads: usize,
    ) -> PyResult<CoreTaskVec> {
        if num_envs == 0 || num_envs > 1 << 16 {
            return Err(errors::value(format!(
                "num_envs must be in 1..=65536, got {num_envs}"
            )));
        }
        if num_threads == 0 || num_threads > 1024 {
            return Err(errors::value(format!(
                "num_threads must be in 1..=1024, got {num_threads}"
            )));
        }
        let (kind, tasks) = py.detach(|| build(kind, config, num_envs))?;
        let (dim, mlen) = (tasks[0].obs_dim(), tasks[0].mask_len());
        let pool = if num_threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(num_threads)
                    .build()
                    .map_err(|e| errors::lifecycle(&format!("cannot start threads: {e}")))?,
            )
        } else {
            None
        };
        let n = num_envs;
        Ok(CoreTaskVec {
            kind,
            started: vec![0; n],
            tasks,
            held_out: held_out_layouts,
            seeder: None,
            dim,
            mlen,
            results: vec![Ok((0.0, false, false)); n],
            obs: PyArray2::<f32>::zeros(py, [n, dim], false).unbind(),
            final_obs: PyArray2::<f32>::zeros(py, [n, dim], false).unbind(),
            mask: PyArray2::<bool>::zeros(py, [n, mlen], false).unbind(),
            final_mask: PyArray2::<bool>::zeros(py, [n, mlen], false).unbind(),
            reward: PyArray1::<f64>::zeros(py, n, false).unbind(),
            terminated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            truncated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            ended: PyArray1::<bool>::zeros(py, n, false).unbind(),
            pool,
            closed: false,
        })
    }

    /// `(obs_dim, cell_len, cell_low, scalar bound, discrete actions or None, mask length)`.
    fn spec(&self) -> (usize, usize, f32, f32, Option<usize>, usize) {
        let (n, lo, b) = self.tasks[0].obs_bounds();
        (self.dim, n, lo, b, self.tasks[0].discrete(), self.mlen)
    }

    /// The owned arrays `(obs, mask, reward, terminated, truncated, ended, final_obs,
    /// final_mask)`, overwritten by every `reset` / `step`.
    #[allow(clippy::type_complexity)]
    fn buffers<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray2<bool>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray2<bool>>,
    ) {
        (
            self.obs.bind(py).clone(),
            self.mask.bind(py).clone(),
            self.reward.bind(py).clone(),
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
            self.ended.bind(py).clone(),
            self.final_obs.bind(py).clone(),
            self.final_mask.bind(py).clone(),
        )
    }

    /// Starts episode 0 of every env for reset seed `seed` (see the module docs); with `None`,
    /// each env starts its next episode of the last seed (the first reset needs a seed).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<()> {
        if self.closed {
            return Err(errors::lifecycle("reset() on a closed vector env"));
        }
        let mut seeder = match (seed, self.seeder.take()) {
            (Some(s), _) => {
                self.started.fill(0);
                Seeder::new(s, self.held_out, self.tasks[0].layout())?
            }
            (None, Some(s)) => s,
            (None, None) => return Err(errors::value("the first reset() needs a seed".into())),
        };
        let seed = seeder.seed;
        let n = self.tasks.len();
        let obs = self.obs.bind(py);
        let mut obs = obs.readwrite();
        let obs = obs.as_slice_mut().map_err(slice_err)?;
        let mask = self.mask.bind(py);
        let mut mask = mask.readwrite();
        let mask = mask.as_slice_mut().map_err(slice_err)?;
        let (tasks, started, d, m) = (&mut self.tasks, &mut self.started, self.dim, self.mlen);
        let fresh = started.iter().all(|&k| k == 0);
        let res = py.detach(|| -> Result<(), String> {
            for (i, t) in tasks.iter_mut().enumerate() {
                if fresh {
                    t.on_reset(seed);
                }
                let at = EpisodeIndex {
                    seed,
                    env: i,
                    episode: started[i],
                    num_envs: n,
                };
                seeder.start(t, at)?;
                started[i] += 1;
                t.write_obs(&mut obs[i * d..(i + 1) * d], &mut mask[i * m..(i + 1) * m]);
            }
            Ok(())
        });
        self.seeder = Some(seeder);
        res.map_err(errors::value)?;
        for a in [&self.terminated, &self.truncated, &self.ended] {
            a.bind(py)
                .readwrite()
                .as_slice_mut()
                .map_err(slice_err)?
                .fill(false);
        }
        self.reward
            .bind(py)
            .readwrite()
            .as_slice_mut()
            .map_err(slice_err)?
            .fill(0.0);
        Ok(())
    }

    /// Steps every env: `actions` int64 `(N,)` (frontier, local) or float32 `(N, 2)`
    /// (global). An ended episode's last observation goes to `final_obs` (and `final_mask`)
    /// and its env starts the next episode in the same step (`ended[i]`).
    #[pyo3(signature = (discrete=None, continuous=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        discrete: Option<PyReadonlyArray1<'_, i64>>,
        continuous: Option<PyReadonlyArray2<'_, f32>>,
    ) -> PyResult<()> {
        if self.closed {
            return Err(errors::lifecycle("step() on a closed vector env"));
        }
        if self.seeder.is_none() {
            return Err(errors::lifecycle("step() before reset()"));
        }
        let n = self.tasks.len();
        let (acts_d, acts_c): (Vec<u32>, Vec<[f32; 2]>) = match (self.kind, discrete, continuous) {
            (Kind::Global, _, Some(c)) => {
                if c.shape() != [n, 2] {
                    return Err(errors::value(format!(
                        "actions must have shape ({n}, 2), got {:?}",
                        c.shape()
                    )));
                }
                let s = c.as_slice().map_err(slice_err)?;
                let mut v = Vec::with_capacity(n);
                for (i, uv) in s.chunks_exact(2).enumerate() {
                    if !(uv[0].is_finite() && uv[1].is_finite()) {
                        return Err(errors::value(format!(
                            "env {i}: the action must be finite, got {uv:?}"
                        )));
                    }
                    v.push([uv[0], uv[1]]);
                }
                (Vec::new(), v)
            }
            (Kind::Global, _, None) => {
                return Err(errors::value(
                    "the global task takes float32 actions of shape (N, 2)".into(),
                ));
            }
            (_, Some(a), _) => {
                if a.len() != n {
                    return Err(errors::value(format!(
                        "actions must have shape ({n},), got ({},)",
                        a.len()
                    )));
                }
                let s = a.as_slice().map_err(slice_err)?;
                let limit = self.tasks[0].discrete().unwrap_or(0);
                let mask = self.mask.bind(py).readonly();
                let mask = mask.as_slice().map_err(slice_err)?;
                let mut v = Vec::with_capacity(n);
                for (i, &x) in s.iter().enumerate() {
                    if x < 0 || x as usize >= limit {
                        return Err(errors::value(format!(
                            "env {i}: action must be in 0..{limit}, got {x}"
                        )));
                    }
                    if self.kind == Kind::Frontier && !mask[i * self.mlen + x as usize] {
                        return Err(errors::value(format!("env {i}: action {x} is masked out")));
                    }
                    v.push(x as u32);
                }
                (v, Vec::new())
            }
            (_, None, _) => {
                return Err(errors::value(
                    "this task takes int64 actions of shape (N,)".into(),
                ));
            }
        };
        let obs = self.obs.bind(py);
        let mut obs = obs.readwrite();
        let obs = obs.as_slice_mut().map_err(slice_err)?;
        let mask = self.mask.bind(py);
        let mut mask = mask.readwrite();
        let mask = mask.as_slice_mut().map_err(slice_err)?;
        let fobs = self.final_obs.bind(py);
        let mut fobs = fobs.readwrite();
        let fobs = fobs.as_slice_mut().map_err(slice_err)?;
        let fmask = self.final_mask.bind(py);
        let mut fmask = fmask.readwrite();
        let fmask = fmask.as_slice_mut().map_err(slice_err)?;
        let reward = self.reward.bind(py);
        let mut reward = reward.readwrite();
        let reward = reward.as_slice_mut().map_err(slice_err)?;
        let term = self.terminated.bind(py);
        let mut term = term.readwrite();
        let term = term.as_slice_mut().map_err(slice_err)?;
        let trunc = self.truncated.bind(py);
        let mut trunc = trunc.readwrite();
        let trunc = trunc.as_slice_mut().map_err(slice_err)?;
        let ended = self.ended.bind(py);
        let mut ended = ended.readwrite();
        let ended = ended.as_slice_mut().map_err(slice_err)?;
        let (tasks, results, pool) = (&mut self.tasks, &mut self.results, &self.pool);
        let (d, m) = (self.dim, self.mlen);
        let seeder = self.seeder.as_mut().expect("checked above");
        let started = &mut self.started;
        let seed = seeder.seed;
        py.detach(|| -> Result<(), String> {
            let one = |(i, (t, r)): (usize, (&mut AnyTask, &mut Stepped))| {
                let a = acts_d.get(i).copied().unwrap_or(0);
                let uv = acts_c.get(i).copied().unwrap_or([0.0, 0.0]);
                *r = t.step(a, uv).map_err(|e| format!("env {i}: {e}"));
            };
            match pool {
                None => tasks
                    .iter_mut()
                    .zip(results.iter_mut())
                    .enumerate()
                    .for_each(one),
                Some(p) => p.install(|| {
                    tasks
                        .par_iter_mut()
                        .zip(results.par_iter_mut())
                        .enumerate()
                        .for_each(one)
                }),
            }
            for i in 0..n {
                let (r, te, tr) = results[i].clone()?;
                reward[i] = r;
                term[i] = te;
                trunc[i] = tr;
                ended[i] = te || tr;
                let (o, mk) = (&mut obs[i * d..(i + 1) * d], &mut mask[i * m..(i + 1) * m]);
                if te || tr {
                    tasks[i].write_obs(
                        &mut fobs[i * d..(i + 1) * d],
                        &mut fmask[i * m..(i + 1) * m],
                    );
                    let at = EpisodeIndex {
                        seed,
                        env: i,
                        episode: started[i],
                        num_envs: n,
                    };
                    seeder.start(&mut tasks[i], at)?;
                    started[i] += 1;
                }
                tasks[i].write_obs(o, mk);
            }
            Ok(())
        })
        .map_err(errors::value)?;
        Ok(())
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.tasks.len()
    }

    /// Later calls raise.
    fn close(&mut self) {
        self.closed = true;
        self.pool = None;
    }
}
