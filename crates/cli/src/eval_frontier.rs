//! The frontier-selection policy under the paper's evaluation protocol, reached from
//! `frontier-nav eval global --policy FILE` when FILE is a frontier-policy file
//! (`train frontier`'s `best.safetensors`, `assets/frontier_policy.safetensors`).
//!
//! Each proposal is the target cell of the candidate the policy picks (masked argmax, so the
//! mode is always deterministic), proposed with `GlobalTask::propose` exactly as the
//! `nearest-frontier` proposer's; the protocol, budget and report are `eval global`'s (global
//! task defaults: r_max 19, 1000 proposals per episode) on the policy's env.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use fnav_learning::adapters::frontier::evaluate_protocol;
use fnav_learning::adapters::global::Budget;
use fnav_learning::nets::FrontierPolicy;
use fnav_tasks::frontier_task::FrontierTaskConfig;
use fnav_tasks::global_task::GlobalConfig;
use serde_json::json;

/// Whether `path` should be evaluated here rather than as a polar policy.
pub fn handles(path: &Path) -> bool {
    fnav_learning::nets::frontier_net::is_frontier_file(path)
}

/// Runs the protocol for the frontier policy in `path` and prints `eval global`'s report.
pub fn run(
    path: &Path,
    proposals: u64,
    seed: u64,
    parallel: usize,
    as_json: bool,
) -> Result<ExitCode> {
    let device = fnav_learning::default_device();
    let (policy, extras) = FrontierPolicy::load_with_extras(path, &device)?;
    let env_id = match extras.get("task_config") {
        Some(t) => {
            serde_json::from_str::<FrontierTaskConfig>(t)
                .with_context(|| format!("{}: task_config", path.display()))?
                .env
        }
        None => GlobalConfig::default().env_id,
    };
    let task = GlobalConfig {
        env_id,
        ..GlobalConfig::default()
    };
    let t0 = std::time::Instant::now();
    let s = evaluate_protocol(&policy, &task, seed, Budget::Proposals(proposals), parallel)?;
    let name = path.display().to_string();
    eprintln!(
        "{name} (deterministic): {} episodes covered in {proposals} proposals ({} counted \
         episodes), {:.1} s",
        s.episodes_covered,
        s.episodes.len(),
        t0.elapsed().as_secs_f64()
    );
    if as_json {
        println!(
            "{}",
            json!({
                "policy": name,
                "mode": "deterministic",
                "proposals": proposals,
                "episodes_covered": s.episodes_covered,
                "mean_reward": s.mean_reward,
                "proposals_per_episode_mean": s.proposals_per_episode_mean,
                "used_per_episode_mean": s.used_per_episode_mean,
                "steps_per_episode_mean": s.steps_per_episode_mean,
            })
        );
    } else {
        println!(
            "{name} (deterministic), {proposals} proposals from seed {seed}: {} episodes covered, \
             mean reward {:.3}, per covered episode {:.1} proposals, {:.1} used, {:.1} low-level \
             steps",
            s.episodes_covered,
            s.mean_reward,
            s.proposals_per_episode_mean,
            s.used_per_episode_mean,
            s.steps_per_episode_mean
        );
    }
    Ok(ExitCode::SUCCESS)
}
