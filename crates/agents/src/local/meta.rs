//! The metadata a `train local` file carries, written and read here only: `eval local`, the
//! local driver of the hierarchical explorer and a resumed run rebuild the network, the task and
//! the data settings from the file alone.

use std::collections::BTreeMap;
use std::path::Path;

use fnav_learning::checkpoint::{self, CheckpointInfo};
use fnav_learning::nets::ConvLstmPolicyConfig;
use fnav_tasks::local_task::{EvalSummary, LocalTaskConfig};
use serde::Serialize;

use super::config::DataConfig;
use crate::Result;

/// A `train local` file's metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalMeta {
    /// The network (`policy_config`).
    pub policy: ConvLstmPolicyConfig,
    /// The task (`task_config`).
    pub task: LocalTaskConfig,
    /// Where its submaps came from (`data_config`).
    pub data: DataConfig,
    /// The validation `(success rate, SPL)` it was saved with (`val_success_rate`, `val_spl`).
    pub val: Option<(f64, f64)>,
    /// The training phase, `imitation` or `ppo` (`phase`).
    pub phase: Option<String>,
    /// Env steps over both phases when saved (`total_steps`).
    pub total_steps: Option<u64>,
    /// Frames of the imitation phase before PPO (`imitation_frames`).
    pub imitation_frames: Option<u64>,
}

/// JSON of a config section, for checkpoint metadata.
fn js<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

impl LocalMeta {
    /// The metadata of a run's files: `policy`, `task`, `data`, and the validation `val`.
    pub fn new(
        policy: &ConvLstmPolicyConfig,
        task: &LocalTaskConfig,
        data: &DataConfig,
        val: Option<&EvalSummary>,
    ) -> LocalMeta {
        LocalMeta {
            policy: policy.clone(),
            task: task.clone(),
            data: data.clone(),
            val: val.map(|v| (v.success_rate, v.spl)),
            phase: None,
            total_steps: None,
            imitation_frames: None,
        }
    }

    /// The checkpoint extras.
    pub fn extras(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("policy_config".into(), js(&self.policy));
        m.insert("task_config".into(), js(&self.task));
        m.insert("data_config".into(), js(&self.data));
        if let Some((s, p)) = self.val {
            m.insert("val_success_rate".into(), s.to_string());
            m.insert("val_spl".into(), p.to_string());
        }
        if let Some(p) = &self.phase {
            m.insert("phase".into(), p.clone());
        }
        if let Some(t) = self.total_steps {
            m.insert("total_steps".into(), t.to_string());
        }
        if let Some(f) = self.imitation_frames {
            m.insert("imitation_frames".into(), f.to_string());
        }
        m
    }

    /// Reads the metadata of `path`; errors name the file and the missing key.
    pub fn read(path: &Path) -> Result<LocalMeta> {
        Self::from_info(path, &checkpoint::read_info(path)?)
    }

    /// The network and task of `info` only (what the local driver needs; files from before
    /// `data_config` existed load too).
    pub fn policy_and_task(
        path: &Path,
        info: &CheckpointInfo,
    ) -> Result<(ConvLstmPolicyConfig, LocalTaskConfig)> {
        crate::kind::expect_kind(path, info, "local")?;
        Ok((
            info.extra_json(path, "policy_config", "train local")?,
            info.extra_json(path, "task_config", "train local")?,
        ))
    }

    /// The metadata in `info` (read from `path`).
    pub fn from_info(path: &Path, info: &CheckpointInfo) -> Result<LocalMeta> {
        let (policy, task) = Self::policy_and_task(path, info)?;
        let data = info.extra_json(path, "data_config", "train local")?;
        let num = |k: &str| info.extra.get(k).and_then(|v| v.parse::<f64>().ok());
        let int = |k: &str| info.extra.get(k).and_then(|v| v.parse::<u64>().ok());
        Ok(LocalMeta {
            policy,
            task,
            data,
            val: num("val_success_rate").zip(num("val_spl")),
            phase: info.extra.get("phase").cloned(),
            total_steps: int("total_steps"),
            imitation_frames: int("imitation_frames"),
        })
    }
}
