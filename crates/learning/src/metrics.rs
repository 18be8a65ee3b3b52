//! Training metrics as JSON Lines, one object per update, with CleanRL's names
//! (`charts/episodic_return`, `losses/approx_kl`, ...). Lines are appended and flushed after
//! every update so a crashed or resumed run keeps its whole history.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value, json};

use crate::ppo::UpdateStats;
use crate::{Error, Result};

/// The JSON object of one update. Missing values (no episode ended, constant returns) are
/// `null`; non-finite numbers too, since JSON has none.
pub fn update_record(stats: &UpdateStats) -> Value {
    let num = |x: f32| if x.is_finite() { json!(x) } else { Value::Null };
    let opt = |x: Option<f32>| x.map_or(Value::Null, num);
    let mut m = Map::new();
    m.insert("global_step".into(), json!(stats.global_step));
    m.insert("update".into(), json!(stats.update));
    m.insert("charts/episodic_return".into(), opt(stats.episodic_return));
    m.insert("charts/episodic_length".into(), opt(stats.episodic_length));
    m.insert("charts/episodes".into(), json!(stats.episodes));
    m.insert("charts/SPS".into(), num(stats.sps));
    m.insert("charts/learning_rate".into(), num(stats.learning_rate));
    m.insert("losses/value_loss".into(), num(stats.value_loss));
    m.insert("losses/policy_loss".into(), num(stats.policy_loss));
    m.insert("losses/entropy".into(), num(stats.entropy));
    m.insert("losses/approx_kl".into(), num(stats.approx_kl));
    m.insert("losses/clipfrac".into(), num(stats.clipfrac));
    m.insert(
        "losses/explained_variance".into(),
        opt(stats.explained_variance),
    );
    Value::Object(m)
}

/// An append-only JSONL metrics file.
#[derive(Debug)]
pub struct MetricsLog {
    path: PathBuf,
    file: File,
}

impl MetricsLog {
    /// Opens `path` for appending, creating it (and its directory) if needed.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let io = |source| Error::Io {
            path: path.clone(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(io)?;
        Ok(Self { path, file })
    }

    /// Opens `path` for a run resumed at update `update`: the lines of later updates (written
    /// after the checkpoint, before the run was killed) and a partial last line are dropped
    /// first (the file is rewritten atomically), so the resumed run's lines follow on without
    /// duplicates. Lines without an `update` field are kept.
    pub fn open_resumed(path: impl AsRef<Path>, update: u64) -> Result<Self> {
        Self::open_resumed_keeping(path, |v| {
            v.get("update")
                .and_then(Value::as_u64)
                .is_none_or(|u| u <= update)
        })
    }

    /// Like [`open_resumed`](Self::open_resumed) with the rule for which complete lines stay
    /// given by `keep` (e.g. per training phase); a partial last line is always dropped.
    /// Open it before any other handle on the file: the rewrite replaces the file.
    pub fn open_resumed_keeping(
        path: impl AsRef<Path>,
        keep: impl Fn(&Value) -> bool,
    ) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        if let Ok(text) = std::fs::read_to_string(&path) {
            let mut kept = String::with_capacity(text.len());
            let mut dropped = false;
            for line in text.split_inclusive('\n') {
                let ok = line.ends_with('\n')
                    && serde_json::from_str::<Value>(line).is_ok_and(|v| keep(&v));
                if ok {
                    kept.push_str(line);
                } else {
                    dropped = true;
                }
            }
            if dropped {
                fnav_base::write_atomic(&path, kept.as_bytes()).map_err(|source| Error::Io {
                    path: path.clone(),
                    source,
                })?;
            }
        }
        Self::open(path)
    }

    /// The file written to.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one update's line, with any `extra` fields (e.g. the task's own charts), and
    /// flushes it.
    pub fn log(&mut self, stats: &UpdateStats, extra: &[(&str, Value)]) -> Result<()> {
        let mut record = update_record(stats);
        if let Value::Object(m) = &mut record {
            for (k, v) in extra {
                m.insert((*k).to_string(), v.clone());
            }
        }
        let line = serde_json::to_string(&record).map_err(|e| Error::Metrics {
            path: self.path.clone(),
            problem: e.to_string(),
        })?;
        let io = |source| Error::Io {
            path: self.path.clone(),
            source,
        };
        writeln!(self.file, "{line}").map_err(io)?;
        self.file.flush().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(update: u64) -> UpdateStats {
        UpdateStats {
            update,
            global_step: update * 64,
            episodic_return: Some(1.5),
            episodic_length: None,
            episodes: 3,
            sps: 1000.0,
            learning_rate: 2.5e-4,
            value_loss: 0.1,
            policy_loss: -0.01,
            entropy: 1.0,
            approx_kl: 0.001,
            clipfrac: 0.0,
            explained_variance: Some(f32::NAN),
        }
    }

    #[test]
    fn appends_one_flushed_line_per_update_with_cleanrl_names() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run/metrics.jsonl");
        let mut log = MetricsLog::open(&path).unwrap();
        log.log(&stats(1), &[]).unwrap();
        log.log(&stats(2), &[("charts/coverage", json!(0.5))])
            .unwrap();
        drop(log);
        let mut log = MetricsLog::open(&path).unwrap();
        log.log(&stats(3), &[]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 3);
        for key in [
            "global_step",
            "charts/episodic_return",
            "charts/episodic_length",
            "charts/SPS",
            "charts/learning_rate",
            "losses/value_loss",
            "losses/policy_loss",
            "losses/entropy",
            "losses/approx_kl",
            "losses/clipfrac",
            "losses/explained_variance",
        ] {
            assert!(lines[0].get(key).is_some(), "missing {key}");
        }
        assert_eq!(lines[1]["global_step"], json!(128));
        assert_eq!(lines[1]["charts/coverage"], json!(0.5));
        assert_eq!(lines[0]["charts/episodic_length"], Value::Null);
        assert_eq!(lines[0]["losses/explained_variance"], Value::Null);
    }

    /// A run killed after logging updates past its last checkpoint resumes without repeating
    /// them: later lines and a torn last line are dropped, earlier ones kept byte for byte.
    #[test]
    fn resumed_logs_drop_lines_after_the_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("metrics.jsonl");
        let mut log = MetricsLog::open(&path).unwrap();
        for u in 1..=5 {
            log.log(&stats(u), &[]).unwrap();
        }
        drop(log);
        let full = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, format!("{full}{{\"update\": 6, \"glo")).unwrap();
        let mut log = MetricsLog::open_resumed(&path, 3).unwrap();
        log.log(&stats(4), &[]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let updates: Vec<u64> = text
            .lines()
            .map(|l| {
                serde_json::from_str::<Value>(l).unwrap()["update"]
                    .as_u64()
                    .unwrap()
            })
            .collect();
        assert_eq!(updates, vec![1, 2, 3, 4]);
        assert!(
            text.starts_with(
                &full
                    .lines()
                    .take(3)
                    .map(|l| format!("{l}\n"))
                    .collect::<String>()
            )
        );
    }
}
