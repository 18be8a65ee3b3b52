//! The local navigation task (`fnav_tasks::local_task`) as a [`VecEnv`], and the batched
//! evaluation driver on held-out submaps.
//!
//! **Training env.** [`LocalVecEnv`] steps `N` [`CurriculumSlot`]s (a [`LocalEpisode`] each)
//! on submaps of one shared [`SubmapSource`], handed out by the task's
//! [`Curriculum`](fnav_tasks::local_task::Curriculum) (known-area order, each submap
//! `repeats` episodes per env, then uniform draws). Actions are discrete (left, right,
//! forward); an episode ends *terminated* at the goal and *truncated* when its budget
//! `2 * optimal + 10` is spent, and the env starts the curriculum's next episode at once.
//! Rewards handed to PPO are the task's times `reward_scale` (a training-only normalisation:
//! +100 becomes +1 at the default 0.01); the episode returns it reports are the task's own.
//!
//! The env saves its state (per env: episode counter, task, pose, actions, return), so a
//! resumed run continues the curriculum exactly where it stopped.
//!
//! **Evaluation.** [`evaluate`] plays episodes `0..episodes` of
//! [`eval_task`](fnav_tasks::local_task::eval_task) several at once (for batched inference)
//! and returns their outcomes in episode order, whatever the batch size.

use std::sync::Arc;

use fnav_learning::env::VecEnv;
use fnav_mapping::PosePlanner;
use fnav_tasks::local_task::{
    CurriculumConfig, LocalEpisode, LocalOutcome, LocalTaskConfig, NUM_ACTIONS, eval_task,
};
use fnav_tasks::local_train::CurriculumSlot;
use fnav_tasks::{Submap, SubmapSource};

use crate::vec_env::TaskVecEnv;
use crate::{Error, Result};

/// `N` local-task episodes stepped together for PPO; see the module docs.
pub type LocalVecEnv = TaskVecEnv<CurriculumSlot>;

/// The training env: `curriculum.num_envs` slots over `source` (in its curriculum order),
/// stepped one after another (a step is microseconds), PPO's rewards scaled by
/// `reward_scale`.
pub fn local_env(
    source: Arc<SubmapSource>,
    config: LocalTaskConfig,
    curriculum: &CurriculumConfig,
    reward_scale: f32,
) -> Result<LocalVecEnv> {
    let slots = CurriculumSlot::slots(source, config, curriculum)
        .map_err(|e| Error::Config(e.to_string()))?;
    TaskVecEnv::new(slots, false, reward_scale)
}

impl TaskVecEnv<CurriculumSlot> {
    fn first(&self) -> &CurriculumSlot {
        self.tasks()
            .next()
            .expect("a vectorised env has at least one env")
    }

    /// The submaps.
    pub fn source(&self) -> &SubmapSource {
        self.first().source()
    }

    /// The task settings.
    pub fn config(&self) -> &LocalTaskConfig {
        self.first().config()
    }

    /// Mean fraction of the curriculum the envs have passed (1 after its end).
    pub fn curriculum_progress(&self) -> f64 {
        let n = self.spec().num_envs.max(1) as f64;
        self.tasks()
            .enumerate()
            .map(|(k, s)| s.curriculum().progress(k, self.finished_in(k)))
            .sum::<f64>()
            / n
    }

    /// Curriculum stage: the smallest number of submaps any env has finished (its slot index).
    pub fn curriculum_stage(&self) -> u64 {
        self.tasks()
            .enumerate()
            .map(|(k, s)| self.finished_in(k) / s.curriculum().repeats as u64)
            .min()
            .unwrap_or(0)
    }

    /// Mean known-area size of the envs' current submaps.
    pub fn mean_known_cells(&self) -> f64 {
        let n = self.spec().num_envs.max(1) as f64;
        self.tasks()
            .map(|s| s.submap().known_cells() as f64)
            .sum::<f64>()
            / n
    }

    /// The oracle's labels for env `k`'s current pose (see
    /// [`LocalEpisode::oracle_actions`]): every action that starts a shortest way to the goal.
    pub fn oracle_actions(&mut self, k: usize) -> [bool; NUM_ACTIONS] {
        self.task_mut(k).oracle_actions()
    }
}

/// Plays evaluation episodes `0..episodes` (see the module docs) `num_envs` at a time.
///
/// `act(obs, starts, actions)` chooses one action per slot for `obs` `[num_envs * obs_dim]`;
/// `starts[k]` is true when slot `k`'s observation begins an episode (idle slots at the end
/// show zeros and their actions are ignored). `watch(i, submap, episode)` sees episode `i`
/// after its start and after every step (for GIFs). Returns outcomes in episode order.
pub fn evaluate(
    source: &SubmapSource,
    config: &LocalTaskConfig,
    episodes: u64,
    num_envs: usize,
    mut act: impl FnMut(&[f32], &[bool], &mut Vec<u32>),
    mut watch: impl FnMut(u64, &Submap, &LocalEpisode),
) -> Result<Vec<LocalOutcome>> {
    config
        .validate()
        .map_err(|e| Error::Config(e.to_string()))?;
    if source.is_empty() {
        return Err(Error::Config("evaluation has no submaps".into()));
    }
    let n = num_envs.max(1);
    let side = source.get(0).side();
    let d = config.obs_dim(side);
    let mut planner = PosePlanner::new();
    let mut out: Vec<Option<LocalOutcome>> = vec![None; episodes as usize];
    // (episode index, submap, episode) per slot; None once the episodes run out.
    let mut slots: Vec<Option<(u64, usize, LocalEpisode)>> = Vec::with_capacity(n);
    let mut next = 0u64;
    let new_slot = |next: &mut u64, planner: &mut PosePlanner| {
        if *next >= episodes {
            return None;
        }
        let i = *next;
        *next += 1;
        let (s, task) = eval_task(source, i, episodes, planner);
        Some((i, s, LocalEpisode::new(config, source.get(s), task)))
    };
    for _ in 0..n {
        let s = new_slot(&mut next, &mut planner);
        if let Some((i, m, e)) = &s {
            watch(*i, source.get(*m), e);
        }
        slots.push(s);
    }
    let mut obs = vec![0.0f32; n * d];
    let mut starts = vec![true; n];
    let mut actions = Vec::with_capacity(n);
    while slots.iter().any(Option::is_some) {
        for (k, s) in slots.iter_mut().enumerate() {
            let o = &mut obs[k * d..(k + 1) * d];
            match s {
                Some((_, m, e)) => e.write_obs(source.get(*m), o),
                None => o.fill(0.0),
            }
        }
        actions.clear();
        act(&obs, &starts, &mut actions);
        if actions.len() != n {
            return Err(Error::Env(format!(
                "the actor chose {} actions for {n} envs",
                actions.len()
            )));
        }
        for k in 0..n {
            starts[k] = false;
            let Some((i, m, e)) = &mut slots[k] else {
                starts[k] = true;
                continue;
            };
            e.step(source.get(*m), actions[k]);
            watch(*i, source.get(*m), e);
            if e.done {
                out[*i as usize] = Some(e.outcome());
                slots[k] = new_slot(&mut next, &mut planner);
                if let Some((i, m, e)) = &slots[k] {
                    watch(*i, source.get(*m), e);
                }
                starts[k] = true;
            }
        }
    }
    Ok(out.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_learning::env::{Actions, StepBuffers};
    use fnav_tasks::SubmapConfig;
    use fnav_tasks::expert::ExpertConfig;

    fn source() -> Arc<SubmapSource> {
        let expert = ExpertConfig {
            episodes: 2,
            seed: 100,
            ..ExpertConfig::default()
        };
        Arc::new(SubmapSource::generate(&expert, SubmapConfig::default()).unwrap())
    }

    #[test]
    fn env_steps_resets_and_restores_its_state() {
        let src = source();
        let cur = CurriculumConfig {
            num_envs: 3,
            repeats: 2,
            seed: 0,
        };
        let cfg = LocalTaskConfig::default();
        let mut env = local_env(src.clone(), cfg.clone(), &cur, 0.01).unwrap();
        let spec = env.spec();
        assert_eq!(spec.obs_dim, 4 * 40 * 40 + 7);
        let mut buf = StepBuffers::new(&spec);
        env.reset(1, &mut buf).unwrap();
        let mut rng = 7u64;
        let mut ended = 0;
        for t in 0..300 {
            let acts: Vec<u32> = (0..3)
                .map(|_| {
                    rng = fnav_mapping::explorer::mix_seed(rng, t);
                    (rng % 3) as u32
                })
                .collect();
            buf.episodes.clear();
            env.step(Actions::Discrete(&acts), &mut buf).unwrap();
            ended += buf.episodes.len();
            for k in 0..3 {
                if buf.terminated[k] {
                    assert!((buf.rewards[k] - 1.0).abs() < 1e-6);
                }
            }
        }
        assert!(ended > 0);
        assert_eq!(env.drain_finished().len(), ended);
        // Save, step both, compare.
        let state = env.save_state().unwrap();
        let mut other = local_env(src, cfg, &cur, 0.01).unwrap();
        let mut buf2 = StepBuffers::new(&spec);
        other.load_state(&state).unwrap();
        for _ in 0..50 {
            env.step(Actions::Discrete(&[2, 0, 2]), &mut buf).unwrap();
            other
                .step(Actions::Discrete(&[2, 0, 2]), &mut buf2)
                .unwrap();
            assert_eq!(buf.obs, buf2.obs);
            assert_eq!(buf.rewards, buf2.rewards);
        }
    }

    #[test]
    fn evaluation_is_in_episode_order_for_any_batch_size() {
        let src = source();
        let cfg = LocalTaskConfig::default();
        // A memoryless actor (forward unless the observation's agent is on a blocked front;
        // here simply: forward, forward, right by observation checksum) gives the same
        // outcome per episode whatever the batch.
        let d = cfg.obs_dim(40);
        let run = |n: usize| {
            evaluate(
                &src,
                &cfg,
                25,
                n,
                |obs, _, acts| {
                    for k in 0..n {
                        let o = &obs[k * d..(k + 1) * d];
                        let h: f32 = o[4 * 1600..].iter().sum::<f32>() + o[4 * 1600];
                        acts.push(if h.to_bits().is_multiple_of(3) { 1 } else { 2 });
                    }
                },
                |_, _, _| {},
            )
            .unwrap()
        };
        let a = run(1);
        assert_eq!(a.len(), 25);
        assert_eq!(a, run(4));
        assert_eq!(a, run(32));
    }
}

#[cfg(test)]
pub(crate) mod learning_test {
    use super::*;
    use fnav_learning::nets::ConvLstmPolicyConfig;
    use fnav_learning::ppo::{PpoConfig, Trainer};
    use fnav_mapping::Frame;
    use fnav_tasks::SubmapConfig;
    use fnav_tasks::local_task::EvalSummary;
    use fnav_tasks::submap::SubmapOrigin;

    /// A 10x10 canvas: two 4x8 rooms split by a wall at x = 5 with one gap at y = 7; walls
    /// around, nothing unseen inside.
    pub(crate) fn two_rooms() -> Submap {
        let side = 10;
        let mut cells = vec![[2u8, 5, 0]; side * side];
        for x in 1..9 {
            for y in 1..9 {
                if x != 5 || y == 7 {
                    cells[x * side + y] = [1, 0, 0];
                }
            }
        }
        Submap::from_cells(side, &cells, SubmapOrigin::default()).unwrap()
    }

    /// The two-rooms task of the short learning tests: its submap source, the agent-frame task
    /// and a curriculum of 8 envs.
    pub(crate) fn two_rooms_setup() -> (Arc<SubmapSource>, LocalTaskConfig, CurriculumConfig) {
        let source = Arc::new(SubmapSource::from_submaps(
            vec![two_rooms()],
            SubmapConfig::default(),
        ));
        let task = LocalTaskConfig {
            frame: Frame::Agent,
            ..LocalTaskConfig::default()
        };
        let cur = CurriculumConfig {
            num_envs: 8,
            repeats: 20,
            seed: 0,
        };
        (source, task, cur)
    }

    /// A small conv-LSTM for the 10x10 two-rooms canvas.
    pub(crate) fn small_net() -> ConvLstmPolicyConfig {
        ConvLstmPolicyConfig {
            channels: 4,
            height: 10,
            width: 10,
            goal_dim: 7,
            filters: 16,
            strides: vec![2, 1, 1, 1],
            lstm_hidden: 32,
            ..Default::default()
        }
    }

    /// On a tiny submap, a short PPO run learns to reach goals far more often than chance.
    #[test]
    fn short_training_beats_a_random_policy() {
        let (source, task, cur) = two_rooms_setup();
        let env = local_env(source.clone(), task.clone(), &cur, 0.01).unwrap();
        let net = small_net();
        let device = fnav_learning::default_device();
        let policy = net.init(&device, 3).unwrap();
        let ppo = PpoConfig {
            total_timesteps: 80_000,
            num_steps: 32,
            num_minibatches: 1,
            update_epochs: 3,
            learning_rate: 2e-3,
            anneal_lr: false,
            clip_vloss: false,
            seq_len: 16,
            ..PpoConfig::default()
        };
        let started = std::time::Instant::now();
        let mut trainer = Trainer::new(ppo, policy, env, device).unwrap();
        while !trainer.finished() {
            trainer.train_update().unwrap();
        }
        let episodes = 200;
        let play = |policy| {
            crate::local::eval::play(policy, &source, &task, episodes, 16, 5, |_, _, _| {}).unwrap()
        };
        let learned = EvalSummary::of(&play(Some(trainer.policy())));
        let random = EvalSummary::of(&play(None));
        eprintln!(
            "after {} steps in {:.1} s: learned success {:.3} spl {:.3}, random success {:.3} spl {:.3}",
            trainer.global_step(),
            started.elapsed().as_secs_f64(),
            learned.success_rate,
            learned.spl,
            random.success_rate,
            random.spl
        );
        assert!(
            learned.success_rate >= random.success_rate + 0.25 && learned.success_rate >= 0.6,
            "learned {learned:?} vs random {random:?}"
        );
    }
}
