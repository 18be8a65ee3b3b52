//! A training run's folder as `plot run` reads it: the updates logged in `metrics.jsonl`, and
//! what was trained, from the resolved `config.toml` every trainer saves beside them (so a
//! figure is titled by its config, not by the folder's name).

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// The rows of `dir/metrics.jsonl`, one JSON object per update; errors name the file and line.
pub(super) fn read_rows(dir: &Path) -> Result<Vec<Value>> {
    let metrics = dir.join("metrics.jsonl");
    let text = std::fs::read_to_string(&metrics)
        .with_context(|| format!("reading {}", metrics.display()))?;
    let mut rows: Vec<Value> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(line)
            .with_context(|| format!("{} line {}", metrics.display(), i + 1))?;
        rows.push(v);
    }
    if rows.is_empty() {
        bail!("{} has no updates yet", metrics.display());
    }
    Ok(rows)
}

/// Which trainer wrote a run, told apart by the sections of its config.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Problem {
    /// `train global`: the polar global policy.
    Global,
    /// `train local`: the local policy.
    Local,
    /// `train frontier`: the frontier-selection policy.
    Frontier,
}

/// What a run trained, for the titles of its figures.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct RunTitle {
    /// The problem and its key settings, e.g. `global policy (polar): FourRooms, sparse reward,
    /// world frame, two-channel cells, seed 1`; the folder's name without a readable config.
    head: String,
    /// What `global_step` counts (PPO env steps): proposals, low-level steps or decisions.
    step_unit: &'static str,
    /// Which trainer wrote it, when the config says.
    problem: Option<Problem>,
}

impl RunTitle {
    /// The title of the run in `dir`: from `dir/config.toml`, or the folder's name when that
    /// is missing or unreadable.
    pub(super) fn read(dir: &Path) -> RunTitle {
        std::fs::read_to_string(dir.join("config.toml"))
            .ok()
            .and_then(|text| text.parse::<toml::Table>().ok())
            .and_then(|cfg| RunTitle::from_config(&cfg))
            .unwrap_or_else(|| RunTitle {
                head: dir
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| dir.display().to_string()),
                step_unit: "steps",
                problem: None,
            })
    }

    /// The title from a run's resolved config; `None` when no trainer's sections are there.
    fn from_config(cfg: &toml::Table) -> Option<RunTitle> {
        let get = |path: &str| -> Option<String> {
            let mut v = cfg.get(path.split('.').next()?)?;
            for key in path.split('.').skip(1) {
                v = v.get(key)?;
            }
            match v {
                toml::Value::String(s) => Some(s.clone()),
                other => Some(other.to_string()),
            }
        };
        let has = |path: &str| get(path).is_some();
        let problem = if has("loop") || has("curriculum") {
            Problem::Local
        } else if has("task.max_candidates") || has("net.conv_channels") {
            Problem::Frontier
        } else if has("task.max_proposals") || has("task.r_max") {
            Problem::Global
        } else {
            return None;
        };
        let env = |key: &str| get(key).map(|id| short_env(&id));
        let with = |s: Option<String>, what: &str| s.map(|s| format!("{s} {what}"));
        let (name, unit, settings) = match problem {
            Problem::Global => (
                "global policy (polar)",
                "proposals",
                vec![
                    env("task.env_id"),
                    with(get("task.reward"), "reward"),
                    with(get("task.frame"), "frame"),
                    with(get("task.cells"), "cells"),
                ],
            ),
            Problem::Local => (
                "local policy",
                "env steps",
                vec![
                    env("data.env"),
                    with(get("task.reward"), "reward"),
                    with(get("task.observation"), "view"),
                    with(get("task.frame"), "frame"),
                    stages(
                        "DAgger",
                        has("imitation"),
                        get("loop.ppo").as_deref() != Some("false"),
                    ),
                ],
            ),
            Problem::Frontier => (
                "frontier selection",
                "decisions",
                vec![
                    env("task.env"),
                    get("task.replan"),
                    stages(
                        "imitation",
                        get("imitation.epochs").is_some_and(|e| e != "0"),
                        get("skip_ppo").as_deref() != Some("true"),
                    ),
                ],
            ),
        };
        let mut settings: Vec<String> = settings.into_iter().flatten().collect();
        settings.extend(get("ppo.seed").map(|s| format!("seed {s}")));
        Some(RunTitle {
            head: format!("{name}: {}", settings.join(", ")),
            step_unit: unit,
            problem: Some(problem),
        })
    }

    /// The title of the training curves (`plot run`).
    pub(super) fn curves(&self) -> String {
        match self.problem {
            Some(_) => format!(
                "{} (training curves over {}, global_step)",
                self.head, self.step_unit
            ),
            None => format!("{}: training curves (global_step)", self.head),
        }
    }

    /// The title of figure 5 (`plot run --figure 5`, a local run).
    pub(super) fn figure5(&self) -> String {
        match self.problem {
            Some(_) => format!("{}: mean episode return", self.head),
            None => format!(
                "{}: mean episode return during training (local policy)",
                self.head
            ),
        }
    }
}

/// The training stages a run went through: `imitation` (named `name`) then PPO, or either.
fn stages(name: &str, imitation: bool, ppo: bool) -> Option<String> {
    Some(match (imitation, ppo) {
        (true, true) => format!("{name} + PPO"),
        (true, false) => name.to_string(),
        _ => "PPO".to_string(),
    })
}

/// A MiniGrid id without its family prefix and version: `MiniGrid-FourRooms-v0` → `FourRooms`.
fn short_env(id: &str) -> String {
    let id = id.strip_prefix("MiniGrid-").unwrap_or(id);
    match id.rsplit_once("-v") {
        Some((name, v)) if !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()) => name,
        _ => id,
    }
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn title(toml: &str) -> Option<RunTitle> {
        RunTitle::from_config(&toml.parse().unwrap())
    }

    #[test]
    fn titles_say_what_was_trained_and_fall_back_to_the_folder() {
        let g = title(
            "num_envs = 4\n[task]\nenv_id = \"MiniGrid-FourRooms-v0\"\nreward = \"sparse\"\n\
             frame = \"world\"\nr_max = 19.0\nmax_proposals = 1000\ncells = \"signed\"\n\
             [ppo]\nseed = 1\n",
        )
        .unwrap();
        assert_eq!(
            g.curves(),
            "global policy (polar): FourRooms, sparse reward, world frame, signed cells, seed 1 \
             (training curves over proposals, global_step)"
        );
        let l = title(
            "[task]\nreward = \"shortest-path\"\nobservation = \"global\"\nframe = \"agent\"\n\
             [data]\nenv = \"MiniGrid-FourRooms-v0\"\n[loop]\nppo = false\n[imitation]\n\
             total_frames = 10\n[ppo]\nseed = 3\n",
        )
        .unwrap();
        assert_eq!(
            l.figure5(),
            "local policy: FourRooms, shortest-path reward, global view, agent frame, DAgger, \
             seed 3: mean episode return"
        );
        let f = title(
            "[task]\nenv = \"MiniGrid-Empty-8x8-v0\"\nmax_candidates = 32\nreplan = \"commit\"\n\
             [imitation]\nepochs = 0\n",
        )
        .unwrap();
        assert_eq!(f.head, "frontier selection: Empty-8x8, commit, PPO");
        assert_eq!(f.step_unit, "decisions");
        assert_eq!(title("[other]\nx = 1\n"), None);
        let dir = std::env::temp_dir().join("fnav-plot-run-title-without-config");
        let t = RunTitle::read(&dir);
        assert_eq!(t.head, "fnav-plot-run-title-without-config");
        assert!(t.figure5().ends_with("(local policy)"), "{}", t.figure5());
        assert_eq!(
            t.curves(),
            "fnav-plot-run-title-without-config: training curves (global_step)"
        );
    }
}
