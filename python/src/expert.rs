//! `frontier_nav.generate_expert`: the CLI's `generate expert`, writing the same `.npz`
//! shards and `manifest.json` (byte for byte: the output does not depend on the thread count)
//! for a Python pipeline to read with numpy.

use std::path::PathBuf;

use fnav_mapping::Replan;
use fnav_tasks::expert::{self, ExpertConfig};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// Generates nearest-frontier expert trajectories and their submaps into `out` (created;
/// it must be empty unless `force=True`, which replaces a previous dataset's files only),
/// as `frontier-nav generate expert` does: episode `i` uses env seed `seed + i` (held-out
/// layouts skipped below 100000), `shard_size` episodes per shard, deflate level
/// `compression_level` (0 stores), the expert under `replan` and a `budget`-step limit, on
/// `threads` worker threads (default: all cores). Returns the counts (`episodes`, `covered`,
/// `decisions`, `clusters`, `steps`, `shards`) and `bytes` written.
#[pyfunction]
#[pyo3(signature = (out, *, env="MiniGrid-FourRooms-v0", episodes=1000, seed=0, shard_size=1000, compression_level=1, replan="on-change", budget=2000, force=false, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn generate_expert<'py>(
    py: Python<'py>,
    out: PathBuf,
    env: &str,
    episodes: u64,
    seed: u64,
    shard_size: u64,
    compression_level: u32,
    replan: &str,
    budget: u32,
    force: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cfg = ExpertConfig {
        env: env.to_string(),
        episodes,
        seed,
        shard_size,
        compression_level,
        ..ExpertConfig::default()
    };
    cfg.explore.replan = match replan {
        "on-change" => Replan::OnChange,
        "commit" => Replan::Commit,
        other => {
            return Err(errors::value(format!(
                "replan {other:?} is not one of on-change, commit"
            )));
        }
    };
    cfg.explore.max_steps = budget;
    cfg.validate()
        .map_err(|e| errors::value(format!("generate_expert: {e}")))?;
    if threads == Some(0) {
        return Err(errors::value("threads must be at least 1".into()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| errors::value(format!("building the worker pool: {e}")))?;
    let summary = py
        .detach(|| pool.install(|| expert::generate(&cfg, &out, force, &|_| {})))
        .map_err(|e| errors::value(format!("generate_expert out={}: {e}", out.display())))?;
    let d = PyDict::new(py);
    let c = &summary.counts;
    d.set_item("episodes", c.episodes)?;
    d.set_item("covered", c.covered)?;
    d.set_item("decisions", c.decisions)?;
    d.set_item("clusters", c.clusters)?;
    d.set_item("steps", c.steps)?;
    d.set_item("shards", c.shards)?;
    d.set_item("bytes", summary.bytes)?;
    Ok(d)
}
