//! The local navigation task as one slot of a training env: episodes on submaps of a shared
//! [`SubmapSource`], handed out by the [`Curriculum`] (known-area order, each submap `repeats`
//! episodes per env, then uniform draws).
//!
//! Actions are discrete (left, right, forward); an episode ends *terminated* at the goal and
//! *truncated* when its budget `2 * optimal + 10` is spent. The slot's curriculum seed is the
//! configured seed mixed with the vectorised env's reset seed, so a reset with another seed
//! draws other submaps after the curriculum's end. A slot can save and restore its episode
//! ([`SlotState`]), so a resumed run continues the curriculum exactly where it stopped.

use std::sync::Arc;

use fnav_base::mix_seed;
use fnav_mapping::{Pose, PosePlanner};
use serde::{Deserialize, Serialize};

use crate::local_task::{
    Curriculum, CurriculumConfig, LocalEpisode, LocalOutcome, LocalTaskConfig, NUM_ACTIONS,
    pose_from_parts, pose_parts,
};
use crate::task::{EpisodeIndex, Task, TaskAction, TaskActions, TaskStep};
use crate::{Error, NavTask, Result, Submap, SubmapSource};

/// One env of the local training task; see the module docs.
#[derive(Clone, Debug)]
pub struct CurriculumSlot {
    source: Arc<SubmapSource>,
    config: LocalTaskConfig,
    curriculum: Curriculum,
    base_seed: u64,
    planner: PosePlanner,
    episode: LocalEpisode,
    submap: usize,
    obs_dim: usize,
}

/// A slot's saved episode (the curriculum position is the env's episode counter).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotState {
    /// Index of the episode's submap.
    pub submap: usize,
    /// Episodes the slot finished since the reset.
    pub count: u64,
    /// Start pose `(x, y, dir)`.
    pub start: (i32, i32, u8),
    /// Goal cell.
    pub goal: (i32, i32),
    /// Optimal action count.
    pub optimal: u32,
    /// Current pose.
    pub pose: (i32, i32, u8),
    /// Actions taken.
    pub actions: u32,
    /// Return so far.
    pub episode_return: f64,
}

fn pose_of(p: (i32, i32, u8)) -> Result<Pose> {
    pose_from_parts(p.0, p.1, p.2).ok_or_else(|| Error::Format(format!("bad heading {}", p.2)))
}

impl CurriculumSlot {
    /// The `curriculum.num_envs` slots over `source` (in its curriculum order), each on its
    /// first pick of the unmixed curriculum seed until the env is reset.
    pub fn slots(
        source: Arc<SubmapSource>,
        config: LocalTaskConfig,
        curriculum: &CurriculumConfig,
    ) -> Result<Vec<CurriculumSlot>> {
        config.validate()?;
        curriculum.validate()?;
        if source.is_empty() {
            return Err(Error::Config("the local task has no submaps".into()));
        }
        let side = source.get(0).side();
        let mut planner = PosePlanner::new();
        let cur = Curriculum {
            num_envs: curriculum.num_envs,
            repeats: curriculum.repeats,
            len: source.len(),
            seed: curriculum.seed,
        };
        Ok((0..curriculum.num_envs)
            .map(|k| {
                let (i, rep) = cur.pick(k, 0);
                let task = source.task(i, rep, &mut planner);
                CurriculumSlot {
                    episode: LocalEpisode::new(&config, source.get(i), task),
                    submap: i,
                    obs_dim: config.obs_dim(side),
                    source: source.clone(),
                    config: config.clone(),
                    curriculum: cur,
                    base_seed: curriculum.seed,
                    planner: PosePlanner::new(),
                }
            })
            .collect())
    }

    /// The submaps.
    pub fn source(&self) -> &SubmapSource {
        &self.source
    }

    /// The task settings.
    pub fn config(&self) -> &LocalTaskConfig {
        &self.config
    }

    /// The curriculum (its seed is the current mixed one).
    pub fn curriculum(&self) -> &Curriculum {
        &self.curriculum
    }

    /// The current episode's submap.
    pub fn submap(&self) -> &Submap {
        self.source.get(self.submap)
    }

    /// The oracle's labels for the current pose (see [`LocalEpisode::oracle_actions`]):
    /// every action that starts a shortest way to the goal.
    pub fn oracle_actions(&mut self) -> [bool; NUM_ACTIONS] {
        self.episode.oracle_actions(self.source.get(self.submap))
    }

    /// The slot's state with `count` finished episodes, for checkpoints.
    pub fn save(&self, count: u64) -> SlotState {
        let e = &self.episode;
        SlotState {
            submap: self.submap,
            count,
            start: pose_parts(e.task.start),
            goal: (e.task.goal.x, e.task.goal.y),
            optimal: e.task.optimal,
            pose: pose_parts(e.pose),
            actions: e.actions,
            episode_return: e.episode_return,
        }
    }

    /// Restores a [`save`](CurriculumSlot::save)d state with curriculum seed `seed`.
    pub fn restore(&mut self, seed: u64, st: &SlotState) -> Result<()> {
        if st.submap >= self.source.len() {
            return Err(Error::Format(
                "local env state names a missing submap".into(),
            ));
        }
        let task = NavTask {
            start: pose_of(st.start)?,
            goal: pose_of((st.goal.0, st.goal.1, 0))?.pos,
            optimal: st.optimal,
        };
        self.curriculum.seed = seed;
        self.submap = st.submap;
        self.episode.restart(self.source.get(st.submap), task);
        self.episode.pose = pose_of(st.pose)?;
        self.episode.actions = st.actions;
        self.episode.episode_return = st.episode_return;
        Ok(())
    }
}

impl Task for CurriculumSlot {
    type Outcome = LocalOutcome;

    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn actions(&self) -> TaskActions {
        TaskActions::Discrete {
            n: NUM_ACTIONS,
            masked: false,
        }
    }

    fn on_reset(&mut self, seed: u64) {
        self.curriculum.seed = mix_seed(self.base_seed, seed);
    }

    fn start(&mut self, at: EpisodeIndex) {
        let (i, rep) = self.curriculum.pick(at.env, at.episode);
        let task = self.source.task(i, rep, &mut self.planner);
        self.submap = i;
        self.episode.restart(self.source.get(i), task);
    }

    fn step(&mut self, action: TaskAction<'_>) -> Result<TaskStep, String> {
        let TaskAction::Discrete(a) = action else {
            return Err("the local task takes discrete actions".into());
        };
        let r = self.episode.step(self.source.get(self.submap), a);
        Ok(TaskStep {
            reward: r.reward as f64,
            terminated: r.reached,
            truncated: r.timed_out,
            time_limit: r.timed_out,
            low_level_steps: 1,
        })
    }

    fn write_obs(&mut self, obs: &mut [f32], _mask: &mut [bool]) {
        self.episode.write_obs(self.source.get(self.submap), obs);
    }

    fn decisions(&self) -> u32 {
        self.episode.actions
    }

    fn outcome(&self) -> LocalOutcome {
        self.episode.outcome()
    }

    /// `(curriculum seed, [SlotState])` as JSON.
    fn save_slots(slots: &[&Self], finished: &[u64]) -> Option<Vec<u8>> {
        let seed = slots.first()?.curriculum.seed;
        let states: Vec<SlotState> = slots
            .iter()
            .zip(finished)
            .map(|(s, &count)| s.save(count))
            .collect();
        serde_json::to_vec(&(seed, states)).ok()
    }

    fn load_slots(slots: &mut [&mut Self], state: &[u8]) -> Result<Vec<u64>, String> {
        let (seed, states): (u64, Vec<SlotState>) =
            serde_json::from_slice(state).map_err(|e| format!("local env state: {e}"))?;
        if states.len() != slots.len() {
            return Err(format!(
                "local env state holds {} envs, this env has {}",
                states.len(),
                slots.len()
            ));
        }
        for (slot, st) in slots.iter_mut().zip(&states) {
            slot.restore(seed, st).map_err(|e| e.to_string())?;
        }
        Ok(states.iter().map(|s| s.count).collect())
    }
}
