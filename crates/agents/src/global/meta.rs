//! The metadata a `train global` checkpoint carries, written and read here only: what
//! `eval global`, the polar proposer and the hierarchical explorer need to rebuild the network
//! and the task from the file alone.

use std::collections::BTreeMap;
use std::path::Path;

use fnav_learning::checkpoint::{self, CheckpointInfo};
use fnav_learning::nets::MlpPolicyConfig;
use fnav_tasks::global_task::GlobalConfig;

use crate::Result;

/// The `task` tag of a global-policy checkpoint.
pub const TASK: &str = "global";

/// A `train global` checkpoint's metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalMeta {
    /// The network (`policy_config`).
    pub policy: MlpPolicyConfig,
    /// The task it was trained on (`task_config`).
    pub task: GlobalConfig,
    /// The best validation so far, as JSON (`best_validation`).
    pub best_validation: Option<serde_json::Value>,
}

impl GlobalMeta {
    /// The checkpoint extras (`policy_config`, `task_config`, `task`, `best_validation`).
    pub fn extras(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert(
            "policy_config".into(),
            serde_json::to_string(&self.policy).expect("serialisable"),
        );
        m.insert(
            "task_config".into(),
            serde_json::to_string(&self.task).expect("serialisable"),
        );
        m.insert("task".into(), TASK.into());
        if let Some(b) = &self.best_validation {
            m.insert("best_validation".into(), b.to_string());
        }
        m
    }

    /// Reads the metadata of `path`; errors name the file and the missing key.
    pub fn read(path: &Path) -> Result<GlobalMeta> {
        Self::from_info(path, &checkpoint::read_info(path)?)
    }

    /// Only the `best_validation` JSON of `path`, if it has one (what a resumed run needs).
    pub fn read_best(path: &Path) -> Result<Option<serde_json::Value>> {
        let info = checkpoint::read_info(path)?;
        Self::best_of(path, &info)
    }

    fn best_of(path: &Path, info: &CheckpointInfo) -> Result<Option<serde_json::Value>> {
        match info.extra.get("best_validation") {
            Some(b) => Ok(Some(serde_json::from_str(b).map_err(|e| {
                crate::Error::Msg(format!("{}: best_validation: {e}", path.display()))
            })?)),
            None => Ok(None),
        }
    }

    /// The metadata in `info` (read from `path`).
    pub fn from_info(path: &Path, info: &CheckpointInfo) -> Result<GlobalMeta> {
        crate::kind::expect_kind(path, info, TASK)?;
        let policy = info.extra_json(path, "policy_config", "train global")?;
        let task = info.extra_json(path, "task_config", "train global")?;
        let best_validation = Self::best_of(path, info)?;
        Ok(GlobalMeta {
            policy,
            task,
            best_validation,
        })
    }
}
