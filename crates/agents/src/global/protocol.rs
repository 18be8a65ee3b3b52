//! The paper's evaluation protocol (DESIGN.md, "Paper evaluation protocol") over any proposer
//! of the global task.
//!
//! **Protocol.** [`evaluate`] runs episodes on consecutive seeds `S, S + 1, ...` (several at
//! once, in lock step, for batched inference) and accounts them in seed order exactly as if they
//! had run back to back: with a proposal budget, episodes count while the running total of
//! proposals stays within it, and the episode in progress when it is reached is dropped; an
//! episode that hit `max_proposals` uncovered counts as not covered. The summary's means are
//! over covered episodes; the episode reward is `1 - 0.9 * proposals / max_proposals`.

use std::collections::BTreeMap;

use fnav_mapping::Frontiers;
use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
use fnav_tasks::seeds::Seeds;
use rayon::prelude::*;
use serde::Serialize;

use crate::{Error, Result};

/// What a proposer does for one env on one decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Choice {
    /// A polar action `(u, v)` (clipped by the task).
    Polar(f32, f32),
    /// Propose the target of the nearest frontier cluster (DESIGN.md's `nearest-frontier`
    /// proposer); with no frontier left, the agent's own cell (wasted).
    NearestFrontier,
    /// Propose this canvas cell (the frontier-selection policy's pick, see
    /// [`evaluate_tasks`]).
    Target(fnav_world::Pos),
}

/// How long [`evaluate`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    /// The paper's protocol: episodes back to back until this many proposals in total.
    Proposals(u64),
    /// Exactly this many complete episodes (the figure-9 histograms: 100).
    Episodes(usize),
}

/// One evaluation episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// Its layout seed.
    pub seed: u64,
    /// Whether it reached the coverage threshold within `max_proposals`.
    pub covered: bool,
    /// Proposals made.
    pub proposals: u32,
    /// Of those, used ones.
    pub used: u32,
    /// Low-level steps taken.
    pub steps: u32,
}

/// The protocol's report (DESIGN.md): counted episodes, covered ones, and means over covered.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProtocolSummary {
    /// Proposals made by the counted episodes (at most the budget).
    pub proposals: u64,
    /// Counted episodes that were covered.
    pub episodes_covered: usize,
    /// Mean of `1 - 0.9 * proposals / max_proposals` over covered episodes (0 if none).
    pub mean_reward: f64,
    /// Mean proposals per covered episode (0 if none).
    pub proposals_per_episode_mean: f64,
    /// Mean used proposals per covered episode (0 if none).
    pub used_per_episode_mean: f64,
    /// Mean low-level steps per covered episode (0 if none).
    pub steps_per_episode_mean: f64,
    /// Every counted episode, in seed order.
    pub episodes: Vec<EpisodeResult>,
}

impl ProtocolSummary {
    /// Summarises counted episodes (in seed order), `max_proposals` being the episode cap.
    pub fn from_episodes(episodes: Vec<EpisodeResult>, max_proposals: u32) -> Self {
        let covered: Vec<&EpisodeResult> = episodes.iter().filter(|e| e.covered).collect();
        let k = covered.len();
        let mean = |f: &dyn Fn(&EpisodeResult) -> f64| {
            if k == 0 {
                0.0
            } else {
                covered.iter().map(|e| f(e)).sum::<f64>() / k as f64
            }
        };
        ProtocolSummary {
            proposals: episodes.iter().map(|e| e.proposals as u64).sum(),
            episodes_covered: k,
            mean_reward: mean(&|e| 1.0 - 0.9 * e.proposals as f64 / max_proposals as f64),
            proposals_per_episode_mean: mean(&|e| e.proposals as f64),
            used_per_episode_mean: mean(&|e| e.used as f64),
            steps_per_episode_mean: mean(&|e| e.steps as f64),
            episodes,
        }
    }

    /// Ranks validation results: more covered episodes first, then higher mean reward.
    pub fn better_than(&self, other: &ProtocolSummary) -> bool {
        (self.episodes_covered, self.mean_reward) > (other.episodes_covered, other.mean_reward)
    }
}

struct EvalSlot {
    task: GlobalTask,
    frontiers: Frontiers,
    /// Episode index (its seed: the index-th of the run's [`Seeds`]).
    episode: u64,
}

/// Runs the protocol on the episode seeds `seeds` (a start seed, or [`Seeds`] with held-out
/// layouts only) with `parallel` episodes in lock step.
///
/// `choose(obs, starts, out)` fills one [`Choice`] per slot from the observations
/// `obs` (`[parallel * obs_dim]`, [`GlobalTask::write_obs`] layout) and `starts` (the slot's
/// observation begins an episode). The result depends on `parallel` only through the order in
/// which a stochastic `choose` draws its random numbers.
pub fn evaluate(
    cfg: &GlobalConfig,
    seeds: impl Into<Seeds>,
    budget: Budget,
    parallel: usize,
    mut choose: impl FnMut(&[f32], &[bool], &mut [Choice]),
) -> Result<ProtocolSummary> {
    let d = GlobalTask::new(cfg.clone())
        .map_err(|e| Error::Config(e.to_string()))?
        .obs_layout()
        .len();
    let mut obs = vec![0.0f32; parallel.max(1) * d];
    evaluate_tasks(cfg, seeds, budget, parallel, |tasks, starts, out| {
        for (task, o) in tasks.iter().zip(obs.chunks_mut(d)) {
            task.write_obs(o);
        }
        choose(&obs[..tasks.len() * d], starts, out)
    })
}

/// [`evaluate`] for proposers that read the tasks themselves rather than their observation
/// vectors (the frontier-selection policy reads the observed map and its frontiers):
/// `choose(tasks, starts, out)` sees every slot's task in its state before the proposal.
pub fn evaluate_tasks(
    cfg: &GlobalConfig,
    seeds: impl Into<Seeds>,
    budget: Budget,
    parallel: usize,
    mut choose: impl FnMut(&[&GlobalTask], &[bool], &mut [Choice]),
) -> Result<ProtocolSummary> {
    let parallel = parallel.max(1);
    let seeds: Seeds = seeds.into();
    let seed = seeds.start;
    // Episodes are capped at ten million (below); their seeds must all exist.
    if seed.checked_add(MAX_EPISODES + parallel as u64).is_none() {
        return Err(Error::Env(format!(
            "seed {seed}: the protocol's episodes would run past the last seed"
        )));
    }
    let template = GlobalTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
    let mut stream = seeds.stream(template.executor().env().layout());
    let mut slots: Vec<EvalSlot> = Vec::with_capacity(parallel);
    for k in 0..parallel as u64 {
        let mut task = template.clone();
        task.reset(stream.nth(k).map_err(Error::Env)?);
        slots.push(EvalSlot {
            task,
            frontiers: Frontiers::new(),
            episode: k,
        });
    }
    let mut next_episode = parallel as u64;
    let mut done: BTreeMap<u64, EpisodeResult> = BTreeMap::new();
    let mut starts = vec![true; parallel];
    let mut choices = vec![Choice::Polar(0.0, 0.0); parallel];
    loop {
        if let Some(counted) = finished(&done, &slots, budget) {
            let episodes: Vec<EpisodeResult> = done.into_values().take(counted).collect();
            return Ok(ProtocolSummary::from_episodes(episodes, cfg.max_proposals));
        }
        let tasks: Vec<&GlobalTask> = slots.iter().map(|s| &s.task).collect();
        choose(&tasks, &starts, &mut choices);
        let ended: Vec<Option<EpisodeResult>> = slots
            .par_iter_mut()
            .zip(choices.par_iter())
            .map(|(slot, &choice)| {
                let out = match choice {
                    Choice::Polar(u, v) => slot.task.step_polar(u as f64, v as f64),
                    Choice::NearestFrontier => {
                        let g = slot
                            .task
                            .nearest_frontier_target(&mut slot.frontiers)
                            .unwrap_or(slot.task.executor().map().agent().pos);
                        slot.task.propose(g)
                    }
                    Choice::Target(g) => slot.task.propose(g),
                };
                (out.covered || out.truncated).then(|| EpisodeResult {
                    seed: slot.task.executor().seed(),
                    covered: out.covered,
                    proposals: slot.task.proposals(),
                    used: slot.task.used(),
                    steps: slot.task.steps(),
                })
            })
            .collect();
        for (k, result) in ended.into_iter().enumerate() {
            starts[k] = result.is_some();
            if let Some(r) = result {
                done.insert(slots[k].episode, r);
                let slot = &mut slots[k];
                slot.episode = next_episode;
                slot.task
                    .reset(stream.nth(next_episode).map_err(Error::Env)?);
                next_episode += 1;
            }
        }
        if next_episode > MAX_EPISODES {
            return Err(Error::Env(
                "evaluation ran past ten million episodes".into(),
            ));
        }
    }
}

/// The protocol gives up after this many episodes (a proposer that never ends an episode).
const MAX_EPISODES: u64 = 10_000_000;

/// `Some(number of counted episodes)` once the protocol's outcome is known.
fn finished(
    done: &BTreeMap<u64, EpisodeResult>,
    slots: &[EvalSlot],
    budget: Budget,
) -> Option<usize> {
    match budget {
        Budget::Episodes(n) => {
            let prefix = done
                .keys()
                .enumerate()
                .take_while(|&(i, &k)| i as u64 == k)
                .count();
            (prefix >= n).then_some(n)
        }
        Budget::Proposals(b) => {
            let mut total = 0u64;
            let mut m = 0u64;
            for (&k, r) in done {
                if k != m {
                    break;
                }
                let next = total + r.proposals as u64;
                if next > b {
                    return Some(m as usize);
                }
                total = next;
                m += 1;
                if total == b {
                    return Some(m as usize);
                }
            }
            // Episode m is in flight: once its proposals so far pass the budget it is the
            // one in progress when the budget is reached.
            slots
                .iter()
                .find(|s| s.episode == m)
                .filter(|s| total + s.task.proposals() as u64 >= b)
                .map(|_| m as usize)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocol_counts_in_seed_order_whatever_the_parallelism() {
        let cfg = GlobalConfig::default();
        let nf = |_: &[f32], _: &[bool], out: &mut [Choice]| out.fill(Choice::NearestFrontier);
        let a = evaluate(&cfg, 100_000, Budget::Proposals(120), 1, nf).unwrap();
        let b = evaluate(&cfg, 100_000, Budget::Proposals(120), 4, nf).unwrap();
        assert_eq!(a, b);
        assert!(a.proposals <= 120 && a.episodes_covered >= 3, "{a:?}");
        assert_eq!(a.episodes[0].seed, 100_000);
        let total: u64 = a.episodes.iter().map(|e| e.proposals as u64).sum();
        assert_eq!(total, a.proposals);
        let e = evaluate(&cfg, 100_000, Budget::Episodes(5), 3, nf).unwrap();
        assert_eq!(e.episodes.len(), 5);
        assert_eq!(e.episodes[..3], a.episodes[..3]);
        // Seeds that would run past u64::MAX are an error, not a wrap to training seeds.
        assert!(evaluate(&cfg, u64::MAX - 5, Budget::Proposals(10), 1, nf).is_err());
        // A policy stuck on its own cell covers nothing and uses the whole cap per episode.
        let stuck = |_: &[f32], _: &[bool], out: &mut [Choice]| out.fill(Choice::Polar(-1.0, 0.0));
        let s = evaluate(&cfg, 100_000, Budget::Proposals(2500), 2, stuck).unwrap();
        assert_eq!(
            (s.episodes_covered, s.episodes.len(), s.proposals),
            (0, 2, 2000)
        );
    }
}
