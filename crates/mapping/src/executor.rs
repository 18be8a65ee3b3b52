//! Executing plans in the world: step, observe, integrate, count coverage, check the plan.
//!
//! DESIGN.md counts every primitive action as a low-level step and observes after each one, so
//! the map grows while the agent moves. [`Executor`] owns the world [`Env`], the
//! [`ObservedMap`] and the [`Coverage`] of one episode and keeps them in step. After every step
//! the rest of the plan is checked against the map; when a newly seen cell blocks it (or the
//! world did not do what the plan expected) [`Executor::follow`] stops with
//! [`FollowEnd::Blocked`] and [`Executor::navigate`] replans to the same goals.

use std::sync::Arc;

use fnav_world::{Action, Env, Layout, Pos};

use crate::coverage::Coverage;
use crate::error::{Error, Result};
use crate::observed_map::{ObservedMap, Update};
use crate::pose::Pose;
use crate::pose_planner::PosePlanner;
use crate::traversable::Passage;

/// What one [`Executor::step`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    /// The action taken.
    pub action: Option<Action>,
    /// What the map integration changed.
    pub update: Update,
    /// Newly seen cells that are in the reachable area.
    pub newly_covered: u32,
}

/// Whether [`Executor::follow`] goes on after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Keep executing.
    Continue,
    /// Stop now (covered, budget spent, target gone, ...).
    Stop,
}

/// How a [`Executor::follow`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FollowEnd {
    /// Every action was executed.
    Done,
    /// The step callback asked to stop.
    Stopped,
    /// The rest of the plan is no longer valid on the map (or the world diverged from it).
    Blocked,
}

/// How a [`Executor::navigate`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NavEnd {
    /// Standing on a goal.
    Reached,
    /// The step callback asked to stop.
    Stopped,
    /// No path to any goal on the current map (possibly after replanning).
    Unreachable,
}

/// The world, the observed map and the coverage of one episode (see the module docs).
#[derive(Clone, Debug)]
pub struct Executor {
    env: Env,
    map: ObservedMap,
    coverage: Coverage,
    obs: Vec<u8>,
    steps: u32,
    seed: u64,
}

impl Executor {
    /// Checks that layout seed `seed` leaves something to explore: fails with
    /// [`Error::NothingToExplore`] when only the agent's start cell is reachable (procedural
    /// families connect every free cell; this catches text maps and odd parameters).
    pub fn check_explorable(layout: Arc<dyn Layout>, view: usize, seed: u64) -> Result<()> {
        let mut probe = Executor::new(layout, view)?;
        probe.reset(seed);
        if probe.coverage().reachable_cells() <= 1 {
            return Err(Error::NothingToExplore { seed });
        }
        Ok(())
    }

    /// An executor on `layout` with a `view`-sized view. MiniGrid's `max_steps` is lifted
    /// (exploration has its own budget) and the goal is plain floor: termination is ignored.
    pub fn new(layout: Arc<dyn Layout>, view: usize) -> Result<Executor> {
        Executor::from_env(Env::new(layout, view)?)
    }

    /// An executor around an existing env (e.g. [`Env::from_state`] for a fixed map); lifts its
    /// `max_steps`. Call [`Executor::reset`] before stepping.
    pub fn from_env(mut env: Env) -> Result<Executor> {
        env.set_max_steps(u32::MAX)?;
        let (w, h) = (env.grid().width(), env.grid().height());
        let v = env.view_size();
        Ok(Executor {
            map: ObservedMap::new(w, h)?,
            env,
            coverage: Coverage::new(),
            obs: vec![0; v * v * 3],
            steps: 0,
            seed: 0,
        })
    }

    /// Starts episode `seed`: resets the env, the map (start cell recorded empty), the coverage,
    /// and integrates the first observation.
    pub fn reset(&mut self, seed: u64) {
        self.env.reset(seed);
        self.seed = seed;
        self.steps = 0;
        let (w, h) = (self.env.grid().width(), self.env.grid().height());
        self.map
            .reset(w, h, self.env.agent_pos(), self.env.agent_dir());
        self.coverage.reset(self.env.grid(), self.env.agent_pos());
        self.coverage.observe(&self.map);
        self.observe();
    }

    fn observe(&mut self) -> (Update, u32) {
        self.env.observe(&mut self.obs);
        let up = self.map.integrate(
            &self.obs,
            self.env.visibility(),
            self.env.agent_pos(),
            self.env.agent_dir(),
            self.env.view_size(),
        );
        let cov = self.coverage.observe(&self.map);
        (up, cov)
    }

    /// One low-level step: act, observe, integrate, update coverage.
    pub fn step(&mut self, action: Action) -> StepReport {
        self.env.step(action);
        self.steps += 1;
        let (update, newly_covered) = self.observe();
        StepReport {
            action: Some(action),
            update,
            newly_covered,
        }
    }

    /// The pose the map predicts after `action` from `pose` (toggle and blocked moves stay).
    fn predict(&self, pose: Pose, action: Action) -> Pose {
        match action {
            Action::Left => Pose::new(pose.pos, pose.dir.left()),
            Action::Right => Pose::new(pose.pos, pose.dir.right()),
            Action::Forward if self.map.passage_at(pose.front()) == Passage::Free => {
                Pose::new(pose.front(), pose.dir)
            }
            _ => pose,
        }
    }

    /// Whether `plan` can still be executed from the agent's pose on the current map: every
    /// `forward` enters a free cell (or a door the plan has just toggled), every `toggle` faces
    /// a closed door.
    pub fn plan_is_valid(&self, plan: &[Action]) -> bool {
        let mut pose = self.map.agent();
        let mut opened = false;
        for &a in plan {
            match a {
                Action::Left => pose.dir = pose.dir.left(),
                Action::Right => pose.dir = pose.dir.right(),
                Action::Toggle => {
                    if self.map.passage_at(pose.front()) != Passage::Door {
                        return false;
                    }
                    opened = true;
                }
                Action::Forward => {
                    let c = self.map.passage_at(pose.front());
                    if !(c == Passage::Free || (opened && c == Passage::Door)) {
                        return false;
                    }
                    pose.pos = pose.front();
                    opened = false;
                }
                _ => return false,
            }
        }
        true
    }

    /// Executes `plan` step by step; after each step `on_step` sees the executor and the report
    /// and may stop. Returns how it ended and the number of steps taken.
    pub fn follow(
        &mut self,
        plan: &[Action],
        mut on_step: impl FnMut(&Executor, &StepReport) -> Control,
    ) -> (FollowEnd, usize) {
        for (k, &a) in plan.iter().enumerate() {
            let expected = self.predict(self.map.agent(), a);
            let rep = self.step(a);
            if on_step(self, &rep) == Control::Stop {
                return (FollowEnd::Stopped, k + 1);
            }
            let rest = &plan[k + 1..];
            if rest.is_empty() {
                break;
            }
            let moved_as_planned = self.map.agent() == expected;
            let map_changed = rep.update.newly_seen > 0 || rep.update.changed > 0;
            if !moved_as_planned || (map_changed && !self.plan_is_valid(rest)) {
                return (FollowEnd::Blocked, k + 1);
            }
        }
        (FollowEnd::Done, plan.len())
    }

    /// Goes to any of the `goals` canvas cells (any final heading) on the observed map, replanning
    /// from scratch whenever the plan gets blocked. `plan` is scratch for the actions.
    pub fn navigate(
        &mut self,
        planner: &mut PosePlanner,
        goals: &[Pos],
        plan: &mut Vec<Action>,
        mut on_step: impl FnMut(&Executor, &StepReport) -> Control,
    ) -> NavEnd {
        loop {
            if goals.contains(&self.map.agent().pos) {
                return NavEnd::Reached;
            }
            let grid = self.map.plan_grid();
            if planner
                .plan_to_cells(grid, self.map.agent(), goals, plan)
                .is_none()
            {
                return NavEnd::Unreachable;
            }
            match self.follow(plan, &mut on_step).0 {
                FollowEnd::Stopped => return NavEnd::Stopped,
                FollowEnd::Done | FollowEnd::Blocked => {}
            }
        }
    }

    /// The world env.
    #[inline]
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// The observed map.
    #[inline]
    pub fn map(&self) -> &ObservedMap {
        &self.map
    }

    /// Coverage of the current episode.
    #[inline]
    pub fn coverage(&self) -> &Coverage {
        &self.coverage
    }

    /// Low-level steps taken this episode.
    #[inline]
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The env seed of the current episode.
    #[inline]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The last observation (`V * V * 3`).
    #[inline]
    pub fn observation(&self) -> &[u8] {
        &self.obs
    }

    /// Checks that the agent's canvas pose agrees with the world (a debugging invariant).
    pub fn check_pose(&self) -> Result<()> {
        let w = self.map.to_world(self.map.agent().pos);
        if w != self.env.agent_pos() || self.map.agent().dir != self.env.agent_dir() {
            return Err(Error::Size(format!(
                "canvas pose maps to {w:?}, world agent is at {:?}",
                self.env.agent_pos()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::{Cell, Color, Dir, DoorState, Grid, State, make};

    #[test]
    fn reset_counts_the_first_view_and_steps_count() {
        let mut ex = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        ex.reset(100000);
        assert_eq!(ex.coverage().reachable_cells(), 260);
        assert!(ex.coverage().seen_cells() > 1);
        let before = ex.coverage().seen_cells();
        ex.step(Action::Left);
        ex.step(Action::Left);
        assert_eq!(ex.steps(), 2);
        assert!(ex.coverage().seen_cells() > before, "turning round reveals");
        ex.check_pose().unwrap();
        assert_eq!(ex.env().max_steps(), u32::MAX);
    }

    #[test]
    fn navigate_opens_a_closed_door_and_stays_on_the_known_map() {
        // 7x5 room split by a wall at x = 3 with a closed door at (3, 2).
        let mut g = Grid::new(7, 5).unwrap();
        g.wall_rect(0, 0, 7, 5);
        g.vert_wall(3, 0, None);
        g.set(Pos::new(3, 2), Cell::door(Color::Blue, DoorState::Closed));
        let state = State {
            grid: g,
            agent_pos: Pos::new(1, 2),
            agent_dir: Dir::Right,
            carrying: None,
            step_count: 0,
            max_steps: 100,
            see_through_walls: false,
        };
        let mut ex = Executor::from_env(Env::from_state(state, 7).unwrap()).unwrap();
        ex.reset(0);
        let m = ex.map();
        let door = m.to_canvas(Pos::new(3, 2));
        assert_eq!(m.passage_at(door), Passage::Door);
        let mut planner = PosePlanner::new();
        let mut plan = Vec::new();
        let beyond = door + Pos::new(2, 0);
        let go = |ex: &mut Executor, planner: &mut PosePlanner, plan: &mut Vec<Action>, g: Pos| {
            ex.navigate(planner, &[g], plan, |_, _| Control::Continue)
        };
        // Behind the closed door is unseen: the planner stays on the known map.
        assert_eq!(
            go(&mut ex, &mut planner, &mut plan, beyond),
            NavEnd::Unreachable
        );
        assert_eq!(go(&mut ex, &mut planner, &mut plan, door), NavEnd::Reached);
        assert_eq!(ex.steps(), 3, "forward, toggle, forward");
        assert_eq!(ex.env().agent_pos(), Pos::new(3, 2));
        assert_eq!(ex.map().passage_at(door), Passage::Free, "seen open now");
        assert_eq!(
            go(&mut ex, &mut planner, &mut plan, beyond),
            NavEnd::Reached
        );
        assert_eq!(ex.steps(), 5);
        ex.check_pose().unwrap();
    }
}
