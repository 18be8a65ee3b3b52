//! The frontier-selection task (`fnav_tasks::frontier_task`) as a [`VecEnv`] for PPO
//! fine-tuning, and the two evaluations of a frontier-selection policy.
//!
//! **Training env.** [`FrontierVecEnv`] steps `N` [`FrontierTask`]s (rayon over envs: one
//! decision plans and executes a whole sub-goal, tens of microseconds to milliseconds, so the
//! work per env is large enough to pay for the threads), one decision each per step. The
//! action is a candidate index, the mask the task's (candidates that exist), the reward the
//! task's `-(low-level steps) / step_scale`, so the return is minus the normalised steps to
//! coverage. An episode ends *terminated* when covered and *truncated* at the step budget (or
//! stuck); the env then resets itself on its next training seed, exactly the schedule of
//! [`train_layout_seed`](fnav_tasks::seeds::train_layout_seed) (never a validation or
//! evaluation seed). The env does not save its
//! state: a resumed run restarts episodes from a derived seed.
//!
//! **Steps to coverage.** [`evaluate_explore`] runs one episode per seed with the policy's
//! masked argmax (batched over `parallel` episodes in lock step; the result does not depend on
//! `parallel`) and summarises them like `explore --json` ([`ExploreSummary`]).
//!
//! **Paper protocol.** [`evaluate_protocol`] runs the 20,000-proposal protocol of
//! [`protocol::evaluate_tasks`] with one proposal per decision: the chosen candidate's target
//! cell, through [`GlobalTask::propose`] (the way the nearest-frontier proposer runs, so both
//! sit in the same table).

use fnav_learning::burn::module::Module;
use fnav_learning::burn::tensor::{Device, Tensor, TensorData};
use fnav_mapping::{EpisodeStats, ExploreSummary, Frontiers, PosePlanner};
use fnav_tasks::frontier_task::{
    FrontierObsLayout, FrontierTask, FrontierTaskConfig, MAP_CHANNELS, RowLayout, RowWriter,
    write_candidates, write_map_planes,
};
use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
use fnav_tasks::seeds::Seeds;
use rayon::prelude::*;

use crate::explore::proposer::cluster_goal;
use crate::global::protocol::{self, Budget, Choice, ProtocolSummary};
use crate::vec_env::TaskVecEnv;
use crate::{Error, Result};
use fnav_learning::distributions::categorical_argmax;
use fnav_learning::nets::frontier_net::FrontierPolicy;

/// `N` frontier tasks stepped together for PPO; see the module docs.
pub type FrontierVecEnv = TaskVecEnv<FrontierTask>;

/// The training env: `num_envs` frontier tasks with settings `cfg` (validated), stepped over
/// rayon's threads; call [`VecEnv::reset`](fnav_learning::env::VecEnv::reset) first (the
/// trainer does).
pub fn frontier_env(cfg: &FrontierTaskConfig, num_envs: usize) -> Result<FrontierVecEnv> {
    if num_envs == 0 {
        return Err(Error::Config(
            "frontier env: num_envs must be at least 1".into(),
        ));
    }
    let task = FrontierTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
    TaskVecEnv::new(vec![task; num_envs], true, 1.0)
}

impl TaskVecEnv<FrontierTask> {
    /// The observation layout.
    pub fn layout(&self) -> FrontierObsLayout {
        self.tasks()
            .next()
            .expect("a vectorised env has at least one env")
            .layout()
    }
}

/// Masked argmax of `policy` for `n` flat observations `obs` `[n * obs_dim]` (layout `l`)
/// with masks `[n * max_candidates]`: one candidate index per observation.
pub fn argmax_batch(
    policy: &FrontierPolicy,
    device: &Device,
    l: FrontierObsLayout,
    obs: &[f32],
    masks: &[bool],
    out: &mut Vec<usize>,
) {
    let n = masks.len() / l.max_candidates;
    let s = l.side;
    let map = Tensor::<2>::from_data(TensorData::new(obs.to_vec(), [n, l.obs_dim()]), device);
    let cands = map.clone().narrow(1, l.map_len(), l.cand_len()).reshape([
        n,
        l.max_candidates,
        l.cand_features,
    ]);
    let map = map
        .narrow(1, 0, l.map_len())
        .reshape([n, MAP_CHANNELS, s, s]);
    let logits = policy
        .logits_any(map, cands)
        .into_data()
        .try_to_vec::<f32>()
        .unwrap_or_default();
    let k = l.max_candidates;
    out.clear();
    for j in 0..n {
        let m = &masks[j * k..(j + 1) * k];
        out.push(categorical_argmax(&logits[j * k..(j + 1) * k], Some(m)).0 as usize);
    }
}

/// The inference copy of `policy` (no autodiff) and its device.
pub(crate) fn inference(policy: &FrontierPolicy) -> (FrontierPolicy, Device) {
    let net = policy.valid();
    let device = net
        .devices()
        .first()
        .cloned()
        .unwrap_or_else(fnav_learning::default_device)
        .inner();
    (net, device)
}

/// Checks that `policy` reads observations of layout `l`.
fn check_layout(policy: &FrontierPolicy, l: FrontierObsLayout) -> Result<()> {
    let c = policy.config();
    if c.map_channels != MAP_CHANNELS || c.cand_features != l.cand_features {
        return Err(Error::Mismatch(format!(
            "the policy reads {} map planes and {} candidate features, the task writes {} and {} \
             (rows of {})",
            c.map_channels,
            c.cand_features,
            MAP_CHANNELS,
            l.cand_features,
            RowLayout::widths()
        )));
    }
    if c.max_candidates != l.max_candidates {
        return Err(Error::Mismatch(format!(
            "the policy was built for {} candidates, the task offers {}",
            c.max_candidates, l.max_candidates
        )));
    }
    Ok(())
}

/// Runs one episode of `cfg` per seed of `seeds` with `policy`'s masked argmax, `parallel`
/// episodes in lock step (one batched forward pass per decision round), and returns the
/// episodes in seed order. Any canvas side works (the network pools over the map); the number
/// of candidate rows must be the policy's.
pub fn evaluate_explore(
    policy: &FrontierPolicy,
    cfg: &FrontierTaskConfig,
    seeds: impl Into<Seeds>,
    episodes: u64,
    parallel: usize,
) -> Result<Vec<EpisodeStats>> {
    let template = FrontierTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
    let l = template.layout();
    check_layout(policy, l)?;
    let (net, device) = inference(policy);
    let seeds: Vec<u64> = seeds
        .into()
        .first(template.executor().env().layout(), episodes)
        .map_err(Error::Env)?;
    let mut results = Vec::with_capacity(seeds.len());
    let (d, k) = (l.obs_dim(), l.max_candidates);
    let mut picks = Vec::new();
    for wave in seeds.chunks(parallel.max(1)) {
        let mut tasks: Vec<FrontierTask> = wave
            .iter()
            .map(|&s| {
                let mut t = template.clone();
                t.reset(s);
                t
            })
            .collect();
        let mut obs = vec![0.0f32; wave.len() * d];
        let mut masks = vec![false; wave.len() * k];
        loop {
            let live: Vec<usize> = (0..tasks.len()).filter(|&i| !tasks[i].done()).collect();
            if live.is_empty() {
                break;
            }
            let (o, m) = (&mut obs[..live.len() * d], &mut masks[..live.len() * k]);
            for (j, &i) in live.iter().enumerate() {
                tasks[i].write_obs(&mut o[j * d..(j + 1) * d], &mut m[j * k..(j + 1) * k]);
            }
            argmax_batch(&net, &device, l, o, m, &mut picks);
            let mut chosen: Vec<(&mut FrontierTask, usize)> = Vec::with_capacity(live.len());
            let mut it = live.iter().zip(&picks).peekable();
            for (i, t) in tasks.iter_mut().enumerate() {
                if let Some(&(&li, &p)) = it.peek()
                    && li == i
                {
                    chosen.push((t, p));
                    it.next();
                }
            }
            chosen
                .into_par_iter()
                .map(|(t, p)| t.step(p).map(|_| ()))
                .collect::<fnav_tasks::Result<Vec<()>>>()
                .map_err(|e| Error::Env(e.to_string()))?;
        }
        for (t, &s) in tasks.iter().zip(wave) {
            results.push(EpisodeStats {
                seed: s,
                covered: t.covered(),
                steps: t.steps(),
                decisions: t.decisions(),
                coverage: t.executor().coverage().fraction(),
                stuck: t.stuck(),
                ..EpisodeStats::default()
            });
        }
    }
    Ok(results)
}

/// [`evaluate_explore`] summarised like `explore --json`.
pub fn explore_summary(episodes: &[EpisodeStats]) -> ExploreSummary {
    ExploreSummary::from_stats(episodes)
}

/// Per-slot scratch of the protocol evaluation: the frontiers and pose search of the slot's
/// current map, and the candidate buffers.
struct ProtoScratch {
    frontiers: Frontiers,
    planner: PosePlanner,
    cluster_index: Vec<usize>,
    rows: RowWriter,
}

/// The paper's protocol (DESIGN.md) with the frontier-selection policy as proposer: at each
/// proposal the slot's frontiers are updated with every target, the policy picks a candidate
/// (masked argmax) and its target cell is proposed with [`GlobalTask::propose`]. A target on
/// the agent's own cell (a proposal there is always wasted) is replaced by the cluster's
/// cheapest other cell, and a cluster without one by the first candidate that has one, as the
/// nearest-frontier proposer does (otherwise the same wasted proposal repeats to the cap); with
/// no candidate the agent's own cell is proposed (wasted). `max_candidates` must be the policy's.
pub fn evaluate_protocol(
    policy: &FrontierPolicy,
    task: &GlobalConfig,
    seeds: impl Into<Seeds>,
    budget: Budget,
    parallel: usize,
) -> Result<ProtocolSummary> {
    let parallel = parallel.max(1);
    let side = GlobalTask::new(task.clone())
        .map_err(|e| Error::Config(e.to_string()))?
        .executor()
        .map()
        .side();
    let max_candidates = policy.config().max_candidates;
    // The policy's own row width says which rows it reads (another width is refused by
    // check_layout).
    let rows = RowLayout::of_width(policy.config().cand_features).unwrap_or_default();
    let l = FrontierObsLayout {
        side,
        max_candidates,
        cand_features: rows.width(),
    };
    check_layout(policy, l)?;
    let (net, device) = inference(policy);
    let (d, k) = (l.obs_dim(), l.max_candidates);
    let mut scratch: Vec<ProtoScratch> = (0..parallel)
        .map(|_| ProtoScratch {
            frontiers: Frontiers::new(),
            planner: PosePlanner::new(),
            cluster_index: Vec::new(),
            rows: RowWriter::new(rows),
        })
        .collect();
    let mut obs = vec![0.0f32; parallel * d];
    let mut masks = vec![false; parallel * k];
    let mut picks = Vec::new();
    protocol::evaluate_tasks(task, seeds, budget, parallel, |tasks, _starts, out| {
        let n = tasks.len();
        let counts: Vec<usize> = tasks
            .par_iter()
            .zip(scratch.par_iter_mut())
            .zip(obs.par_chunks_mut(d))
            .zip(masks.par_chunks_mut(k))
            .map(|(((t, s), o), m)| {
                let map = t.executor().map();
                s.frontiers.update(map, &mut s.planner);
                write_map_planes(map, &mut o[..l.map_len()]);
                write_candidates(
                    map,
                    &s.frontiers,
                    k,
                    &mut o[l.map_len()..d],
                    m,
                    &mut s.cluster_index,
                    &mut s.rows,
                )
            })
            .collect();
        argmax_batch(&net, &device, l, &obs[..n * d], &masks[..n * k], &mut picks);
        for j in 0..n {
            let map = tasks[j].executor().map();
            let own = map.agent().pos;
            let s = &scratch[j];
            // A usable cell of candidate `c` (candidates are clusters with a target): the
            // proposer's own rule, its target or, on the agent's own cell, the cluster's
            // cheapest other cell.
            let usable =
                |c: usize| cluster_goal(map, &s.frontiers, &s.planner, s.cluster_index[c], &[]);
            // The pick; if it has no usable cell, the first candidate (nearest-frontier order)
            // that has one, as the nearest-frontier proposer skips such clusters.
            let g = (counts[j] > 0)
                .then(|| usable(picks[j]).or_else(|| (0..counts[j]).find_map(usable)))
                .flatten();
            out[j] = Choice::Target(g.unwrap_or(own));
        }
    })
}

/// `eval global` on a frontier-selection policy file: the paper's protocol from layout `seed`
/// on the file's own env ([`FrontierMeta::protocol_task`]), deterministic picks.
pub fn evaluate_file(
    path: &std::path::Path,
    seeds: impl Into<Seeds>,
    budget: Budget,
    parallel: usize,
) -> Result<ProtocolSummary> {
    let device = fnav_learning::default_device();
    let (policy, extras) = FrontierPolicy::load_with_extras(path, &device)?;
    let task = super::meta::FrontierMeta::protocol_task(path, &extras)?;
    evaluate_protocol(&policy, &task, seeds, budget, parallel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_learning::env::{Actions, StepBuffers, VecEnv};
    use fnav_learning::nets::FrontierPolicyConfig;
    use fnav_tasks::seeds::train_layout_seed;

    fn small_cfg() -> FrontierTaskConfig {
        FrontierTaskConfig {
            max_candidates: 8,
            ..FrontierTaskConfig::default()
        }
    }

    #[test]
    fn vec_env_masks_rewards_and_resets_on_training_seeds() {
        let cfg = small_cfg();
        let mut env = frontier_env(&cfg, 3).unwrap();
        let spec = env.spec();
        assert!(spec.action_masks);
        let mut buf = StepBuffers::new(&spec);
        env.reset(11, &mut buf).unwrap();
        let mut ended = 0;
        let mut steps_sum = 0.0f32;
        for _ in 0..400 {
            // Candidate 0 is nearest-frontier's pick; it always exists while the episode runs.
            assert!(buf.action_masks.chunks(8).all(|m| m[0]));
            buf.episodes.clear();
            env.step(Actions::Discrete(&[0, 0, 0]), &mut buf).unwrap();
            steps_sum += buf.rewards.iter().sum::<f32>();
            ended += buf.episodes.len();
        }
        assert!(ended >= 3, "{ended}");
        assert!(env.episodes_terminated > 0);
        // Rewards are minus the low-level steps / step_scale.
        assert!((steps_sum * -cfg.step_scale - env.low_level_steps as f32).abs() < 1.0);
        let slot1 = env.tasks().nth(1).unwrap().executor().seed();
        assert_eq!(slot1, train_layout_seed(11, 1, env.finished_in(1), 3));
        // A missing candidate is an error, not a panic.
        let mut env = frontier_env(&cfg, 1).unwrap();
        let mut buf = StepBuffers::new(&env.spec());
        env.reset(0, &mut buf).unwrap();
        let missing = buf.action_masks.iter().position(|&m| !m).unwrap() as u32;
        assert!(env.step(Actions::Discrete(&[missing]), &mut buf).is_err());
    }

    #[test]
    fn explore_eval_is_independent_of_parallelism_and_protocol_runs() {
        let dev = fnav_learning::default_device();
        let cfg = small_cfg();
        let net = FrontierPolicyConfig {
            max_candidates: 8,
            hidden: 16,
            ..Default::default()
        }
        .init(&dev, 0)
        .unwrap();
        let a = evaluate_explore(&net, &cfg, 100_000, 3, 1).unwrap();
        let b = evaluate_explore(&net, &cfg, 100_000, 3, 3).unwrap();
        assert_eq!(a, b);
        assert_eq!(a[2].seed, 100_002);
        let s = evaluate_protocol(
            &net,
            &GlobalConfig::default(),
            100_000,
            Budget::Episodes(2),
            2,
        )
        .unwrap();
        assert_eq!(s.episodes.len(), 2);
    }
}
