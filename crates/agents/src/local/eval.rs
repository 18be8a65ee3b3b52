//! Evaluating a local policy on held-out submaps: the most likely action (argmax, DESIGN.md's
//! "Local policy task"), or uniformly random actions as the baseline, played in batches by the
//! evaluation driver ([`evaluate`](super::env::evaluate)); validation during training uses the
//! same code.

use std::path::Path;

use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::checkpoint;
use fnav_learning::nets::ConvLstmPolicy;
use fnav_tasks::local_task::{
    EvalSummary, LocalEpisode, LocalOutcome, LocalTaskConfig, NUM_ACTIONS,
};
use fnav_tasks::{Submap, SubmapSource};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use super::config::DataConfig;
use super::env::evaluate;
use super::meta::LocalMeta;
use crate::Result;

/// A loaded local policy: the network and the settings it was trained with.
pub struct LoadedPolicy {
    /// The network.
    pub net: ConvLstmPolicy,
    /// Its task settings.
    pub task: LocalTaskConfig,
    /// Its data settings (env id, submap selection).
    pub data: DataConfig,
}

/// Loads a `train local` checkpoint; errors name the file.
pub fn load_policy(path: &Path) -> Result<LoadedPolicy> {
    let meta = LocalMeta::read(path)?;
    let device = fnav_learning::default_device();
    let net = checkpoint::load_policy(path, meta.policy.init_for_load(&device)?)?;
    let mut task = meta.task;
    task.window_for_net(net.height, net.width);
    Ok(LoadedPolicy {
        net,
        task,
        data: meta.data,
    })
}

/// Plays episodes `0..episodes` of `source` `batch` at a time with `policy`'s argmax, or with
/// uniformly random actions from a stream seeded by `seed` when `policy` is `None`;
/// `watch(i, submap, episode)` sees every episode after its start and each step. Outcomes in
/// episode order, whatever the batch.
pub fn play(
    policy: Option<&ConvLstmPolicy>,
    source: &SubmapSource,
    task: &LocalTaskConfig,
    episodes: u64,
    batch: usize,
    seed: u64,
    watch: impl FnMut(u64, &Submap, &LocalEpisode),
) -> Result<Vec<LocalOutcome>> {
    let n = batch.max(1);
    let mut agent = policy.map(|p| Agent::new(p, n));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut acted = Acted::default();
    evaluate(
        source,
        task,
        episodes,
        n,
        |obs, starts, acts| match agent.as_mut() {
            Some(a) => {
                a.act(
                    obs,
                    starts,
                    None,
                    ActMode::Deterministic,
                    &mut rng,
                    &mut acted,
                );
                acts.extend_from_slice(&acted.discrete);
            }
            None => acts.extend((0..n).map(|_| rng.random_range(0..NUM_ACTIONS as u32))),
        },
        watch,
    )
}

/// Validation during training: `policy`'s argmax on `tasks` episodes of `source`, 16 at a
/// time.
pub fn greedy_eval(
    policy: &ConvLstmPolicy,
    source: &SubmapSource,
    task: &LocalTaskConfig,
    tasks: u64,
) -> Result<Vec<LocalOutcome>> {
    let n = 16usize.min(tasks.max(1) as usize);
    play(Some(policy), source, task, tasks, n, 0, |_, _, _| {})
}

/// The JSON `eval local` prints.
pub fn report(policy: &str, sum: &EvalSummary) -> Value {
    json!({
        "policy": policy,
        "episodes": sum.episodes,
        "success_rate": sum.success_rate,
        "spl": sum.spl,
        "mean_return": sum.mean_return,
        "by_size": sum.by_size,
        "by_side": sum.by_side,
        "by_distance": sum.by_distance,
    })
}
