//! The small interface every RL task of this layer offers to a vectorised env: start an episode,
//! write its observation (and action mask), take one action, report how the episode went.
//!
//! One generic vectorised env in the agents layer (`fnav_agents::TaskVecEnv`) steps `N` of
//! them and does the slot, seeding, auto-reset and episode bookkeeping once for every task, as
//! EnvPool's pool does for its tasks. Which layout (or submap) an episode uses is the task's
//! business: [`Task::start`] receives the episode's place in the run ([`EpisodeIndex`]) and
//! turns it into a layout seed, a curriculum pick, and so on.
//!
//! Implemented here by the global proposal task ([`GlobalTask`]), the frontier-selection task
//! ([`FrontierTask`]) and the local task's curriculum slot
//! ([`CurriculumSlot`](crate::local_train::CurriculumSlot)).

use crate::frontier_task::FrontierTask;
use crate::global_task::GlobalTask;
use crate::seeds::{is_held_out, train_layout_seed, training_seed_by};

/// Where an episode sits in a vectorised run: the run's reset seed, the env (slot) it runs in,
/// and how many episodes that slot has started since the reset before this one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EpisodeIndex {
    /// The seed the vectorised env was reset with.
    pub seed: u64,
    /// The slot, `0..num_envs`.
    pub env: usize,
    /// Episodes this slot started since the reset before this one (0 for the first).
    pub episode: u64,
    /// Number of slots.
    pub num_envs: usize,
}

impl EpisodeIndex {
    /// The training layout seed of this episode ([`train_layout_seed`]): never a validation
    /// or evaluation seed.
    pub fn train_layout_seed(&self) -> u64 {
        train_layout_seed(self.seed, self.env, self.episode, self.num_envs)
    }
}

/// The action space of a task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskActions {
    /// `n` discrete actions; `masked` when the task writes an action mask.
    Discrete {
        /// Number of actions.
        n: usize,
        /// Whether [`Task::write_obs`] fills a mask of `n` entries.
        masked: bool,
    },
    /// A real vector of `dim` entries.
    Continuous {
        /// Number of action dimensions.
        dim: usize,
    },
}

/// One action handed to [`Task::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskAction<'a> {
    /// An index into the discrete actions.
    Discrete(u32),
    /// A real vector, as sampled (the task clips if it needs to).
    Continuous(&'a [f32]),
}

/// What one [`Task::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskStep {
    /// The task's reward for the step.
    pub reward: f64,
    /// The episode reached its terminal state (covered, goal reached).
    pub terminated: bool,
    /// The episode was cut off (budget spent, stuck).
    pub truncated: bool,
    /// It was cut off by its budget (a time limit), not by a state it cannot leave: PPO
    /// bootstraps the rest of the episode from the value of its last observation.
    pub time_limit: bool,
    /// Low-level world steps the step took (a proposal or decision executes many).
    pub low_level_steps: u32,
}

/// An RL task that a vectorised env can step; see the module docs.
pub trait Task: Send {
    /// What an ended episode reports (read before the next episode starts).
    type Outcome: Send;

    /// Length of the flat observation.
    fn obs_dim(&self) -> usize;

    /// The action space.
    fn actions(&self) -> TaskActions;

    /// Starts the episode at `at` (picks its layout, resets the bookkeeping).
    fn start(&mut self, at: EpisodeIndex);

    /// Takes one action. An error is a broken invariant of the task, not an episode end.
    fn step(&mut self, action: TaskAction<'_>) -> Result<TaskStep, String>;

    /// Writes the observation into `obs` (`obs_dim` values) and, for a masked discrete task,
    /// the allowed actions into `mask` (empty otherwise).
    fn write_obs(&mut self, obs: &mut [f32], mask: &mut [bool]);

    /// Decisions taken in the current episode (the episode length PPO reports).
    fn decisions(&self) -> u32;

    /// The current episode's outcome (called when it ended).
    fn outcome(&self) -> Self::Outcome;

    /// Called on every slot when the vectorised env is reset with `seed`, before the first
    /// [`start`](Task::start) (default: nothing).
    fn on_reset(&mut self, _seed: u64) {}

    /// The slots' complete state as bytes (`finished[k]`: episodes slot `k` finished since the
    /// reset), for checkpoints that resume bit for bit; `None` (the default) when the task
    /// cannot save itself: a resumed run then restarts its episodes with a fresh seeded reset.
    fn save_slots(_slots: &[&Self], _finished: &[u64]) -> Option<Vec<u8>>
    where
        Self: Sized,
    {
        None
    }

    /// Restores a state made by [`save_slots`](Task::save_slots); returns each slot's
    /// finished-episode count.
    fn load_slots(_slots: &mut [&mut Self], _state: &[u8]) -> Result<Vec<u64>, String>
    where
        Self: Sized,
    {
        Err("this environment cannot restore a saved state".into())
    }
}

/// A global-task episode's outcome: whether it was covered, after how many proposals and
/// low-level steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoverageOutcome {
    /// Reached the coverage threshold.
    pub covered: bool,
    /// Decisions (proposals) made.
    pub decisions: u32,
    /// Low-level steps taken.
    pub steps: u32,
}

fn continuous(action: TaskAction<'_>, dim: usize) -> Result<&[f32], String> {
    match action {
        TaskAction::Continuous(a) if a.len() == dim => Ok(a),
        TaskAction::Continuous(a) => Err(format!("expected {dim} action values, got {}", a.len())),
        TaskAction::Discrete(_) => Err("this task takes continuous actions".into()),
    }
}

/// The paper's polar proposal task: one continuous `(u, v)` per step; training episodes on
/// [`EpisodeIndex::train_layout_seed`], held-out layouts skipped; saved for exact resumes as
/// each slot's seed and actions, replayed on load.
/// A global-task slot's saved episode: episodes finished, the episode's seed and its
/// visited cells.
type SlotLog = (u64, u64, Vec<(i32, i32)>);

impl Task for GlobalTask {
    type Outcome = CoverageOutcome;

    fn obs_dim(&self) -> usize {
        self.obs_layout().len()
    }

    fn actions(&self) -> TaskActions {
        TaskActions::Continuous { dim: 2 }
    }

    fn start(&mut self, at: EpisodeIndex) {
        // Held-out layouts are skipped (`seeds::training_seed_by`); the last reset stays.
        training_seed_by(at.train_layout_seed(), |s| {
            self.reset(s);
            is_held_out(self.executor().env().grid())
        });
    }

    fn step(&mut self, action: TaskAction<'_>) -> Result<TaskStep, String> {
        let a = continuous(action, 2)?;
        let out = self.step_polar(a[0] as f64, a[1] as f64);
        Ok(TaskStep {
            reward: out.reward,
            terminated: out.covered,
            truncated: out.truncated,
            time_limit: out.truncated,
            low_level_steps: out.steps,
        })
    }

    fn save_slots(slots: &[&Self], finished: &[u64]) -> Option<Vec<u8>> {
        let logs: Vec<SlotLog> = slots
            .iter()
            .zip(finished)
            .map(|(t, &n)| {
                let (seed, cells) = t.episode_log();
                (n, seed, cells.iter().map(|p| (p.x, p.y)).collect())
            })
            .collect();
        serde_json::to_vec(&logs).ok()
    }

    fn load_slots(slots: &mut [&mut Self], state: &[u8]) -> Result<Vec<u64>, String> {
        let logs: Vec<SlotLog> =
            serde_json::from_slice(state).map_err(|e| format!("global env state: {e}"))?;
        check_slots(logs.len(), slots.len(), "global")?;
        for (t, (_, seed, cells)) in slots.iter_mut().zip(&logs) {
            let cells: Vec<fnav_world::Pos> = cells
                .iter()
                .map(|&(x, y)| fnav_world::Pos::new(x, y))
                .collect();
            t.replay(*seed, &cells);
        }
        Ok(logs.iter().map(|l| l.0).collect())
    }

    fn write_obs(&mut self, obs: &mut [f32], _mask: &mut [bool]) {
        GlobalTask::write_obs(self, obs);
    }

    fn decisions(&self) -> u32 {
        self.proposals()
    }

    fn outcome(&self) -> CoverageOutcome {
        CoverageOutcome {
            covered: self.covered(),
            decisions: self.proposals(),
            steps: self.steps(),
        }
    }
}

/// The frontier-selection task: one masked candidate index per step; training episodes on
/// [`EpisodeIndex::train_layout_seed`], held-out layouts skipped; saved for exact resumes as
/// each slot's seed and actions, replayed on load.
impl Task for FrontierTask {
    type Outcome = CoverageOutcome;

    fn obs_dim(&self) -> usize {
        self.layout().obs_dim()
    }

    fn actions(&self) -> TaskActions {
        TaskActions::Discrete {
            n: self.layout().max_candidates,
            masked: true,
        }
    }

    fn start(&mut self, at: EpisodeIndex) {
        // Held-out layouts are skipped (`seeds::training_seed_by`); the last reset stays.
        training_seed_by(at.train_layout_seed(), |s| {
            self.reset(s);
            is_held_out(self.executor().env().grid())
        });
    }

    fn step(&mut self, action: TaskAction<'_>) -> Result<TaskStep, String> {
        let TaskAction::Discrete(k) = action else {
            return Err("the frontier task takes discrete actions".into());
        };
        let out = FrontierTask::step(self, k as usize).map_err(|e| e.to_string())?;
        Ok(TaskStep {
            reward: out.reward as f64,
            terminated: out.covered,
            truncated: out.truncated,
            // Stuck (no reachable frontier left) is a state the episode cannot leave: no
            // bootstrap from an observation without candidates.
            time_limit: out.truncated && !self.stuck(),
            low_level_steps: out.steps,
        })
    }

    fn save_slots(slots: &[&Self], finished: &[u64]) -> Option<Vec<u8>> {
        let logs: Vec<(u64, u64, &[u32])> = slots
            .iter()
            .zip(finished)
            .map(|(t, &n)| {
                let (seed, picks) = t.episode_log();
                (n, seed, picks)
            })
            .collect();
        serde_json::to_vec(&logs).ok()
    }

    fn load_slots(slots: &mut [&mut Self], state: &[u8]) -> Result<Vec<u64>, String> {
        let logs: Vec<(u64, u64, Vec<u32>)> =
            serde_json::from_slice(state).map_err(|e| format!("frontier env state: {e}"))?;
        check_slots(logs.len(), slots.len(), "frontier")?;
        for (t, (_, seed, picks)) in slots.iter_mut().zip(&logs) {
            t.replay(*seed, picks)
                .map_err(|e| format!("frontier env state does not replay: {e}"))?;
        }
        Ok(logs.iter().map(|l| l.0).collect())
    }

    fn write_obs(&mut self, obs: &mut [f32], mask: &mut [bool]) {
        FrontierTask::write_obs(self, obs, mask);
    }

    fn decisions(&self) -> u32 {
        FrontierTask::decisions(self)
    }

    fn outcome(&self) -> CoverageOutcome {
        CoverageOutcome {
            covered: self.covered(),
            decisions: FrontierTask::decisions(self),
            steps: self.steps(),
        }
    }
}

/// Checks that a saved env state holds as many slots as the env.
fn check_slots(saved: usize, have: usize, what: &str) -> Result<(), String> {
    if saved == have {
        Ok(())
    } else {
        Err(format!(
            "{what} env state holds {saved} envs, this env has {have}"
        ))
    }
}
