//! The local policy driving to a sub-goal on the live observed map.
//!
//! The local policy was trained on frozen submaps ([`fnav_tasks::local_task`]); here the map
//! grows while it moves. Each step the driver builds the observation exactly as the local task
//! does — [`LocalEpisode::write_obs`] on the current map as a submap (a [`LiveSubmap`], which
//! answers as `Submap::from_map` would and is brought up to date from the map's journal, so a
//! step costs what it changed, not the canvas), refreshed whenever the last step changed the
//! map — with the agent's live pose and the
//! sub-goal, runs the ConvLSTM's acting step carrying its LSTM state
//! ([`ConvLstmInference`], the network's function hand-written), takes the most likely action
//! (left, right or forward; DESIGN.md evaluates the local policy by argmax) and steps the
//! [`Executor`], which observes, so the map grows.
//!
//! A drive starts with a fresh LSTM state (the policy was trained one navigation task per
//! episode) and ends ([`DriveEnd`]) at the goal cell in any heading, when its budget
//! `2 * optimal + 10` is spent (optimal = the local task's pose-space shortest action count on
//! the observed map when the goal was set: closed doors are walls to the local policy), when
//! the map is covered, when the episode's step budget is spent, or — with the on-change rule,
//! like the classical runner's `Replan::OnChange` — as soon as a goal that was a frontier cell
//! is no longer one.
//!
//! **Any map size, doors (issue 13).** A policy that reads the agent frame sees a fixed
//! window around the agent (`LocalTaskConfig::window`; a policy trained on one canvas of side
//! `S` is given `window = S` when it is loaded, which changes nothing on that canvas), so it
//! runs on every canvas. A goal farther than the window reaches is approached through
//! *waypoints*: the pose planner's cheapest plan to the goal on the observed map (closed doors
//! passable at one `toggle`, as DESIGN.md counts them) is followed up to its last cell within
//! `(window - 1) / 2` of the agent (Chebyshev), and that cell is the local policy's goal; on
//! reaching it the next waypoint is planned. A closed door on the plan ends the waypoint in
//! front of it; standing there, the driver turns and toggles by the plan (the local policy has
//! no `toggle`, and a closed door is a wall in its observation), after which the open door is
//! free and the policy drives on. With every cell of the map within reach (FourRooms on its
//! 40x40 canvas) and no closed door, the waypoint is the goal and a drive is exactly the
//! policy's own. The drive's budget is `2 * optimal + 10` for the whole plan to the goal.
//!
//! **Spins.** Three turns in a row are never on a shortest path (one turn the other way does
//! the same), and a deterministic policy that spins once on a map spins until the budget ends
//! (a few hundred wasted steps on a large map). After the policy's third turn in a row the
//! planner takes over toward the waypoint up to and including its next `forward`, then the
//! policy drives on; [`DriveOutcome::rescues`] counts those actions and
//! [`DriveOutcome::policy_actions`] the policy's own, so the share is reported.

use std::path::Path;

use fnav_mapping::{Executor, ObservedMap, PosePlanner, StepReport};
use fnav_tasks::local_task::{LocalEpisode, LocalTaskConfig, NUM_ACTIONS};
use fnav_tasks::{LiveSubmap, LocalMap, NavTask};
use fnav_world::{Action, Pos};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::params::Params;
use crate::sampling::{argmax, sample};
use crate::{CHECKPOINT_FORMAT, ConvLstmInference, ConvLstmShape, Error, Result};

/// What the driver reads of a `train local` file's `policy_config` (the fields of
/// `fnav-learning`'s `ConvLstmPolicyConfig` that the weights do not tell).
#[derive(serde::Deserialize)]
struct PolicyShape {
    channels: usize,
    height: usize,
    width: usize,
    goal_dim: usize,
    num_actions: usize,
    kernel: usize,
    strides: Vec<usize>,
}

/// Bounds of one drive besides the sub-goal's own budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveLimits {
    /// The episode's low-level step budget: the drive stops when the executor has taken this
    /// many steps in total.
    pub max_steps: u32,
    /// Coverage fraction at which the episode is covered and the drive stops.
    pub coverage_threshold: f64,
    /// Stop as soon as a goal that was a frontier cell when set is no longer one.
    pub on_change: bool,
}

/// Why a drive ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveEnd {
    /// Standing on the goal cell.
    Reached,
    /// The sub-goal budget `2 * optimal + 10` was spent first.
    Budget,
    /// The map reached the coverage threshold.
    Covered,
    /// The episode's step budget was spent.
    EpisodeBudget,
    /// On-change rule: the goal is no longer a frontier.
    TargetGone,
    /// No path to the goal on the observed map (no step taken).
    Unreachable,
}

/// What one drive did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DriveOutcome {
    /// How it ended.
    pub end: DriveEnd,
    /// Low-level steps taken.
    pub steps: u32,
    /// Optimal action count when the goal was set (0 when unreachable).
    pub optimal: u32,
    /// Actions the planner took after the policy turned three times in a row (see
    /// [`LocalDriver::drive_started`]).
    pub rescues: u32,
    /// Actions the local policy took (the rest: scripted turns and toggles at closed doors,
    /// and rescues).
    pub policy_actions: u32,
}

/// The local policy as a sub-goal driver (see the module docs). Holds its own copy of the
/// network, so one driver per thread runs episodes in parallel.
#[derive(Clone, Debug)]
pub struct LocalDriver {
    /// The network's acting step (hand-written, [`ConvLstmInference`]) and its LSTM state.
    net: ConvLstmInference,
    /// Whether drives sample the policy's actions (else argmax).
    sampling: bool,
    /// The canvas the network reads, for the error message of [`LocalDriver::check_side`].
    net_canvas: (usize, usize),
    task: LocalTaskConfig,
    obs: Vec<f32>,
    /// The map as the local task reads it, as of the last refresh.
    submap: LiveSubmap,
    /// The local task of the current leg (`None` until the first leg is planned).
    episode: Option<LocalEpisode>,
    nav: Option<NavTask>,
    planner: PosePlanner,
    /// Draws the actions of a sampled drive ([`LocalDriver::set_sampling`]); unused by argmax.
    rng: ChaCha8Rng,
    logits: Vec<f32>,
    first: bool,
    /// The drive's goal (the sub-goal of the whole drive; the policy's goal is `waypoint`).
    goal: Pos,
    /// The current waypoint (the goal when it is within reach).
    waypoint: Pos,
    /// The action the driver takes itself next (turning to and toggling a closed door).
    script: Option<Action>,
    /// The planner's plan to the goal (scratch).
    plan: Vec<Action>,
    /// The cost of the whole plan to the goal when [`LocalDriver::start`] set it (the
    /// drive's budget is `2 * optimal + 10`).
    optimal: u32,
}

/// Chebyshev distance between two cells.
fn chebyshev(a: Pos, b: Pos) -> i32 {
    (a.x - b.x).abs().max((a.y - b.y).abs())
}

impl LocalDriver {
    /// A driver for the acting kernel `net` of a local policy that reads a `net_canvas`
    /// (height, width) canvas and chooses among `num_actions` actions, trained with task
    /// settings `task` (its observation and frame).
    pub fn new(
        net: ConvLstmInference,
        net_canvas: (usize, usize),
        num_actions: usize,
        mut task: LocalTaskConfig,
    ) -> Result<LocalDriver> {
        // An agent-frame policy trained on one canvas reads any canvas through a window of
        // that side (see the module docs).
        task.window_for_net(net_canvas.0, net_canvas.1);
        task.validate().map_err(|e| Error::Config(e.to_string()))?;
        if num_actions != NUM_ACTIONS {
            return Err(Error::Mismatch(format!(
                "the local policy has Discrete {{ n: {num_actions} }}, the local task takes \
                 {NUM_ACTIONS} actions"
            )));
        }
        Ok(LocalDriver {
            obs: vec![0.0; net.obs_dim()],
            net,
            sampling: false,
            net_canvas,
            task,
            submap: LiveSubmap::new(),
            episode: None,
            nav: None,
            planner: PosePlanner::new(),
            rng: ChaCha8Rng::seed_from_u64(0),
            logits: Vec::with_capacity(NUM_ACTIONS),
            first: true,
            goal: Pos::new(0, 0),
            waypoint: Pos::new(0, 0),
            script: None,
            plan: Vec::new(),
            optimal: 0,
        })
    }

    /// Loads a `train local` file (e.g. `assets/local_any.safetensors`) without burn: the
    /// network shape from the metadata `policy_config`, the task settings from `task_config`,
    /// the weights under `policy.`. Errors name the file.
    pub fn load(path: &Path) -> Result<LocalDriver> {
        let (params, meta) = Params::read(path, "policy.")?;
        Self::from_file_params(&params, &meta)
    }

    /// [`LocalDriver::load`] of a file's bytes (e.g. a policy embedded in a binary); `source`
    /// names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<LocalDriver> {
        let (params, meta) = Params::from_bytes(bytes, source, "policy.")?;
        Self::from_file_params(&params, &meta)
    }

    fn from_file_params(
        params: &Params,
        meta: &std::collections::HashMap<String, String>,
    ) -> Result<LocalDriver> {
        match meta.get("format").map(String::as_str) {
            Some(CHECKPOINT_FORMAT) => {}
            Some(other) => {
                return Err(params.error(format!("format `{other}`: not a `train local` file")));
            }
            None => return Err(params.error("no format tag: not a `train local` file")),
        }
        if let Some(kind) = meta.get("extra.task") {
            return Err(params.error(format!(
                "this is a `train {kind}` policy, not a `train local` one"
            )));
        }
        let json = |key: &str| {
            meta.get(&format!("extra.{key}"))
                .ok_or_else(|| params.error(format!("no {key} in the metadata (train local)")))
        };
        let shape: PolicyShape = serde_json::from_str(json("policy_config")?)
            .map_err(|e| params.error(format!("policy_config: {e}")))?;
        let task: LocalTaskConfig = serde_json::from_str(json("task_config")?)
            .map_err(|e| params.error(format!("task_config: {e}")))?;
        let kernel = ConvLstmInference::from_params(
            params,
            &ConvLstmShape {
                channels: shape.channels,
                height: shape.height,
                width: shape.width,
                goal_dim: shape.goal_dim,
                kernel: shape.kernel,
                strides: shape.strides,
            },
        )?;
        LocalDriver::new(kernel, (shape.height, shape.width), shape.num_actions, task)
    }

    /// How far (Chebyshev) from the agent a waypoint may lie: `(window - 1) / 2` for a
    /// windowed view, unlimited for a view of the whole canvas.
    fn reach(&self) -> Option<i32> {
        (self.task.window > 0).then(|| ((self.task.window - 1) / 2) as i32)
    }

    /// Plans from the agent's pose to the goal on `map` (doors passable) and sets the next
    /// leg: a scripted action (`script`, at a closed door) or a waypoint for the policy, whose
    /// local episode starts afresh (LSTM state zeroed). Returns the plan's cost, `None` when
    /// the goal cannot be reached.
    fn plan_leg(&mut self, map: &ObservedMap) -> Option<u32> {
        let start = map.agent();
        let cost =
            self.planner
                .plan_to_cells(map.plan_grid(), start, &[self.goal], &mut self.plan)?;
        let reach = self.reach();
        let (mut pose, mut moved, mut last) = (start, false, start.pos);
        self.script = None;
        for &a in &self.plan {
            match a {
                Action::Forward => {
                    let next = pose.pos + pose.dir.vec();
                    if reach.is_some_and(|r| chebyshev(next, start.pos) > r) {
                        break;
                    }
                    pose.pos = next;
                    last = next;
                    moved = true;
                }
                Action::Left => pose.dir = pose.dir.left(),
                Action::Right => pose.dir = pose.dir.right(),
                _ => {
                    // A toggle (closed door): the waypoint stops in front of it; standing
                    // there already, the driver turns and toggles itself.
                    if !moved {
                        self.script = Some(self.plan[0]);
                    }
                    break;
                }
            }
        }
        if self.script.is_none() {
            self.waypoint = last;
            self.submap.update(map);
            // The local task's optimal action count (closed doors are walls to it).
            let optimal = self
                .planner
                .search_until(self.submap.plan_grid(), start, |p| p.pos == last)
                .map_or(cost, |(_, c)| c);
            let nav = NavTask {
                start,
                goal: last,
                optimal,
            };
            match &mut self.episode {
                Some(e) => e.restart(&self.submap, nav),
                None => self.episode = Some(LocalEpisode::new(&self.task, &self.submap, nav)),
            }
            self.nav = Some(nav);
            self.first = true;
        }
        Some(cost)
    }

    /// `None`: the following drives take the most likely action (DESIGN.md's evaluation rule);
    /// `Some(seed)`: they sample the policy's actions from a stream seeded by `seed`. The
    /// hierarchical explorer samples only when it retries a goal whose argmax drive ran out of
    /// budget: the argmax policy, started from the same pose with the same map, would repeat
    /// the same loop, and sampling is what breaks it.
    pub fn set_sampling(&mut self, seed: Option<u64>) {
        match seed {
            Some(s) => {
                self.rng = ChaCha8Rng::seed_from_u64(s);
                self.sampling = true;
            }
            None => self.sampling = false,
        }
    }

    /// The task settings the policy was trained with.
    pub fn task_config(&self) -> &LocalTaskConfig {
        &self.task
    }

    /// Checks that the policy reads the observation a canvas of side `side` gives (always, for
    /// a windowed agent-frame policy; a world-frame policy reads only its own canvas).
    pub fn check_side(&self, side: usize) -> Result<()> {
        let want = self.net.obs_dim();
        let got = self.task.obs_dim(side);
        if want != got {
            let (h, w) = self.net_canvas;
            return Err(Error::Mismatch(format!(
                "the local policy reads a {h}x{w} canvas ({want} values) but this layout's \
                 observed map has side {side} ({got} values)"
            )));
        }
        Ok(())
    }

    /// Starts a drive from the agent's pose on `map` to `goal`: plans to it (closed doors
    /// passable), sets the first leg (see the module docs) and zeroes the LSTM state. Returns
    /// the drive's task, whose `optimal` is the plan's cost (toggles included); `None` when
    /// `goal` cannot be reached on the map. Panics if the map's side does not fit the policy
    /// ([`LocalDriver::check_side`]).
    pub fn start(&mut self, map: &ObservedMap, goal: Pos) -> Option<NavTask> {
        let start = map.agent();
        self.goal = goal;
        let optimal = self.plan_leg(map)?;
        self.optimal = optimal;
        Some(NavTask {
            start,
            goal,
            optimal,
        })
    }

    /// The observation the next [`LocalDriver::act`] reads (also written by it), for tests.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// Writes the observation of the agent's pose on `map` for the started drive into the
    /// driver's buffer; `map_changed` says whether the map changed since the last call (or
    /// [`LocalDriver::start`]), which refreshes the submap (every change since the last
    /// refresh: the same as a submap rebuilt from the map).
    pub fn observe(&mut self, map: &ObservedMap, map_changed: bool) {
        let nav = self.nav.expect("LocalDriver::observe before start");
        if map_changed {
            self.submap.update(map);
            if let Some(e) = &mut self.episode {
                // Restart keeps the episode's buffers; the pose is set below.
                e.restart(&self.submap, nav);
            }
        }
        let e = self.episode.as_mut().expect("start built the episode");
        e.pose = map.agent();
        e.write_obs(&self.submap, &mut self.obs);
    }

    /// Observes ([`LocalDriver::observe`]) and returns the policy's action (the most likely one
    /// unless sampling is on, [`LocalDriver::set_sampling`]), advancing the LSTM state.
    pub fn act(&mut self, map: &ObservedMap, map_changed: bool) -> Action {
        self.observe(map, map_changed);
        let first = std::mem::replace(&mut self.first, false);
        self.net.step(&self.obs, first, &mut self.logits);
        // As `Agent::act` at batch 1 in `ActMode::Deterministic` (argmax, no draw) or
        // `ActMode::Sample` (one draw).
        let action = if self.sampling {
            sample(&self.logits, &mut self.rng)
        } else {
            argmax(&self.logits)
        };
        match action {
            0 => Action::Left,
            1 => Action::Right,
            _ => Action::Forward,
        }
    }

    /// Drives the executor's agent to `goal` (see the module docs); `on_step` sees every step.
    pub fn drive(
        &mut self,
        exec: &mut Executor,
        goal: Pos,
        limits: &DriveLimits,
        on_step: &mut dyn FnMut(&Executor, &StepReport),
    ) -> DriveOutcome {
        if self.start(exec.map(), goal).is_none() {
            return DriveOutcome {
                end: DriveEnd::Unreachable,
                steps: 0,
                optimal: 0,
                rescues: 0,
                policy_actions: 0,
            };
        }
        self.drive_started(exec, limits, on_step)
    }

    /// Drives to the goal of the last [`LocalDriver::start`], which must have been called on
    /// the executor's current map and returned a task.
    pub fn drive_started(
        &mut self,
        exec: &mut Executor,
        limits: &DriveLimits,
        on_step: &mut dyn FnMut(&Executor, &StepReport),
    ) -> DriveOutcome {
        assert!(
            self.nav.is_some() || self.script.is_some(),
            "LocalDriver::drive_started before start"
        );
        let (goal, optimal) = (self.goal, self.optimal);
        let budget = 2 * optimal + 10;
        let was_frontier = exec.map().is_frontier(goal);
        let mut steps = 0u32;
        let mut changed = false;
        let (mut turns, mut rescues, mut policy_actions) = (0u32, 0u32, 0u32);
        let end = loop {
            if exec.coverage().fraction() >= limits.coverage_threshold {
                break DriveEnd::Covered;
            }
            if exec.map().agent().pos == goal {
                break DriveEnd::Reached;
            }
            if exec.steps() >= limits.max_steps {
                break DriveEnd::EpisodeBudget;
            }
            if steps >= budget {
                break DriveEnd::Budget;
            }
            if limits.on_change && was_frontier && !exec.map().is_frontier(goal) {
                break DriveEnd::TargetGone;
            }
            if self.script.is_none() && exec.map().agent().pos == self.waypoint {
                // The waypoint is reached: plan the next leg from here.
                if self.plan_leg(exec.map()).is_none() {
                    break DriveEnd::Unreachable;
                }
                changed = false;
                continue;
            }
            let a = match self.script {
                Some(a) => a,
                None if turns >= 3 => {
                    // Three turns in a row are never on a shortest path (one turn the other
                    // way does the same): the policy is spinning, and being deterministic it
                    // would spin until the budget ends. The planner takes over toward the
                    // waypoint up to and including its next forward; then the policy drives
                    // on (its LSTM state kept).
                    rescues += 1;
                    let m = exec.map();
                    let a = match self.planner.plan_to_cells(
                        m.plan_grid(),
                        m.agent(),
                        &[self.waypoint],
                        &mut self.plan,
                    ) {
                        Some(_) if !self.plan.is_empty() => self.plan[0],
                        _ => break DriveEnd::Unreachable,
                    };
                    if a == Action::Forward {
                        turns = 0;
                    }
                    a
                }
                None => {
                    let a = self.act(exec.map(), changed);
                    policy_actions += 1;
                    turns = if a == Action::Forward { 0 } else { turns + 1 };
                    a
                }
            };
            let rep = exec.step(a);
            steps += 1;
            on_step(exec, &rep);
            changed = rep.update.newly_seen > 0 || rep.update.changed > 0;
            if self.script.is_some() && self.plan_leg(exec.map()).is_none() {
                break DriveEnd::Unreachable;
            }
        };
        DriveOutcome {
            end,
            steps,
            optimal,
            rescues,
            policy_actions,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::make;

    pub(crate) fn shipped() -> LocalDriver {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/local_policy.safetensors");
        LocalDriver::load(&path).expect("shipped local policy loads")
    }

    /// Drives and checks, before every action, that the driver's observation (its live
    /// submap, refreshed on change from the map's journal) equals a fresh
    /// `LocalEpisode::write_obs` on a fresh `Submap::from_map` of the same map, pose and
    /// goal (the leg's waypoint): the paper's policy on FourRooms, and the any-size policy
    /// (window and distance plane) on a 64x64 floorplan, where goals lie beyond the window.
    #[test]
    fn observation_equals_the_local_task_on_the_live_map() {
        use fnav_tasks::{Submap, SubmapOrigin};
        let any = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/local_any.safetensors");
        let any = LocalDriver::load(&any).unwrap();
        for (mut d, id, seeds, min_checked) in [
            (shipped(), "MiniGrid-FourRooms-v0", 100_000u64..100_003, 20),
            (any, "FrontierNav-Floorplan-64x64-v0", 100_000..100_003, 40),
        ] {
            let mut exec = Executor::new(make(id).unwrap(), 7).unwrap();
            let mut fr = fnav_mapping::Frontiers::new();
            let mut pl = PosePlanner::new();
            let mut checked = 0;
            let mut rebuilt = 0;
            for seed in seeds {
                exec.reset(seed);
                for _ in 0..10 {
                    fr.update(exec.map(), &mut pl);
                    let Some(goal) = crate::proposer::frontier_goal(exec.map(), &fr, &pl, &[])
                    else {
                        break;
                    };
                    let nav = d
                        .start(exec.map(), goal)
                        .expect("a frontier goal is reachable");
                    if d.script.is_some() {
                        continue; // a door first: the driver toggles, no observation
                    }
                    let mut changed = false;
                    for _ in 0..nav.budget() {
                        if exec.map().agent().pos == d.waypoint {
                            break;
                        }
                        let a = d.act(exec.map(), changed);
                        let sub = Submap::from_map(exec.map(), SubmapOrigin::default());
                        let task = NavTask {
                            start: exec.map().agent(),
                            goal: d.waypoint,
                            optimal: nav.optimal,
                        };
                        let mut ep = LocalEpisode::new(d.task_config(), &sub, task);
                        let mut want = vec![0.0; d.observation().len()];
                        ep.write_obs(&sub, &mut want);
                        assert_eq!(
                            d.observation(),
                            &want[..],
                            "{id} seed {seed}, step {}",
                            exec.steps()
                        );
                        checked += 1;
                        rebuilt += changed as u32;
                        let rep = exec.step(a);
                        changed = rep.update.newly_seen > 0 || rep.update.changed > 0;
                    }
                }
            }
            assert!(
                checked > min_checked && rebuilt > 3,
                "{id}: {checked} observations, {rebuilt} after changes"
            );
        }
    }

    #[test]
    fn drives_reach_nearby_goals_and_respect_every_budget() {
        let mut d = shipped();
        // The shipped agent-frame policy reads any canvas through its 40x40 window.
        d.check_side(40).unwrap();
        d.check_side(52).unwrap();
        d.check_side(258).unwrap();
        let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        let mut fr = fnav_mapping::Frontiers::new();
        let mut pl = PosePlanner::new();
        let (mut reached, mut drives) = (0, 0);
        for seed in 100_000u64..100_004 {
            exec.reset(seed);
            let limits = DriveLimits {
                max_steps: 300,
                coverage_threshold: 1.0,
                on_change: false,
            };
            for _ in 0..6 {
                fr.update(exec.map(), &mut pl);
                let Some(goal) = crate::proposer::frontier_goal(exec.map(), &fr, &pl, &[]) else {
                    break;
                };
                let before = exec.steps();
                let mut seen = 0;
                let out = d.drive(&mut exec, goal, &limits, &mut |_, _| seen += 1);
                assert_eq!(out.steps, exec.steps() - before);
                assert_eq!(seen, out.steps);
                assert!(out.steps <= 2 * out.optimal + 10, "{out:?}");
                assert!(out.optimal >= 1);
                match out.end {
                    DriveEnd::Reached => assert_eq!(exec.map().agent().pos, goal),
                    DriveEnd::Budget => assert_eq!(out.steps, 2 * out.optimal + 10),
                    DriveEnd::EpisodeBudget => assert_eq!(exec.steps(), 300),
                    e => panic!("unexpected end {e:?}"),
                }
                drives += 1;
                reached += (out.end == DriveEnd::Reached) as u32;
            }
        }
        // The shipped policy reaches most nearby frontier goals (eval local: high success).
        assert!(reached * 10 >= drives * 7, "{reached} of {drives} reached");
        // An unseen goal is unreachable and costs nothing.
        exec.reset(100_000);
        let out = d.drive(
            &mut exec,
            Pos::new(0, 0),
            &DriveLimits {
                max_steps: 2000,
                coverage_threshold: 1.0,
                on_change: false,
            },
            &mut |_, _| {},
        );
        assert_eq!(
            (out.end, out.steps, exec.steps()),
            (DriveEnd::Unreachable, 0, 0)
        );
    }

    fn text_exec(text: &str) -> Executor {
        let state = fnav_world::textmap::parse(text, Path::new("test.txt")).unwrap();
        let layout: std::sync::Arc<dyn fnav_world::Layout> =
            std::sync::Arc::new(fnav_world::layout::FixedLayout::new(state));
        Executor::new(layout, 7).unwrap()
    }

    const OPEN: DriveLimits = DriveLimits {
        max_steps: 2000,
        coverage_threshold: 1.1,
        on_change: false,
    };

    /// A goal behind a closed door: the driver drives to the door, toggles it (the local
    /// policy has no toggle and sees the door as a wall) and goes through. Before issue 13 the
    /// door made the goal unreachable and the drive ended at once.
    #[test]
    fn drives_open_closed_doors_on_the_way() {
        let mut d = shipped();
        let mut exec = text_exec("#########\n#>..#...#\n#...D...#\n#...#...#\n#########\n");
        exec.reset(0);
        let door = exec.map().to_canvas(Pos::new(4, 2));
        assert_eq!(exec.map().passage_at(door), fnav_mapping::Passage::Door);
        let mut actions = Vec::new();
        let out = d.drive(&mut exec, door, &OPEN, &mut |_, rep| {
            actions.push(rep.action.unwrap())
        });
        assert_eq!(out.end, DriveEnd::Reached, "{out:?} {actions:?}");
        assert!(actions.contains(&Action::Toggle), "{actions:?}");
        assert!(out.steps <= 2 * out.optimal + 10);
    }

    /// A goal far beyond the 40x40 window (a 47-cell corridor on a 100x100 canvas) is reached
    /// through waypoints within the window's reach.
    #[test]
    fn reaches_goals_beyond_the_window_through_waypoints() {
        let mut d = shipped();
        let wall = "#".repeat(49);
        let row = format!("#{}#", ".".repeat(47));
        let start = format!("#>{}#", ".".repeat(46));
        let text = format!("{wall}\n{start}\n{row}\n{row}\n{wall}\n");
        let mut exec = text_exec(&text);
        exec.reset(0);
        assert_eq!(exec.map().side(), 100);
        let home = exec.map().agent().pos;
        // Walk to the far end so the corridor is on the map, then turn around.
        for _ in 0..46 {
            exec.step(Action::Forward);
        }
        exec.step(Action::Left);
        exec.step(Action::Left);
        let out = d.drive(&mut exec, home, &OPEN, &mut |_, _| {});
        assert_eq!(out.end, DriveEnd::Reached, "{out:?}");
        assert!(
            out.optimal >= 46 && out.steps <= out.optimal + 10,
            "{out:?}"
        );
    }
}
