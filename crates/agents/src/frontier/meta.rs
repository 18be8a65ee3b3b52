//! The metadata a frontier-selection policy file carries (besides the network's own format
//! tag and config, which the network writes), written and read here only.

use std::collections::BTreeMap;
use std::path::Path;

use fnav_learning::nets::FrontierPolicyConfig;
use fnav_tasks::frontier_task::FrontierTaskConfig;
use fnav_tasks::global_task::GlobalConfig;

use crate::Result;
use crate::error::ResultExt;

/// The `task` tag of a frontier-selection policy.
pub const TASK: &str = "frontier";

/// A frontier-selection policy file's metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontierMeta {
    /// The task it was trained on (`task_config`).
    pub task: FrontierTaskConfig,
    /// The network (`policy_config`).
    pub policy: FrontierPolicyConfig,
    /// The training stage that wrote it, `imitation` or `ppo` (`stage`).
    pub stage: String,
    /// Its validation result, JSON (`validation`).
    pub validation: Option<String>,
    /// Held-out agreement with the expert after imitation, JSON (`held_out_agreement`).
    pub held_out_agreement: Option<String>,
}

impl FrontierMeta {
    /// The file's extras.
    pub fn extras(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert(
            "task_config".into(),
            serde_json::to_string(&self.task).expect("serialisable"),
        );
        m.insert("task".into(), TASK.into());
        m.insert("stage".into(), self.stage.clone());
        m.insert(
            "policy_config".into(),
            serde_json::to_string(&self.policy).expect("serialisable"),
        );
        if let Some(v) = &self.validation {
            m.insert("validation".into(), v.clone());
        }
        if let Some(a) = &self.held_out_agreement {
            m.insert("held_out_agreement".into(), a.clone());
        }
        m
    }

    /// The global task a policy in `path` with `extras` is evaluated on under the paper's
    /// protocol: its own env (`task_config`), the defaults otherwise (files made before the
    /// key existed).
    pub fn protocol_task(path: &Path, extras: &BTreeMap<String, String>) -> Result<GlobalConfig> {
        let env_id = match extras.get("task_config") {
            Some(t) => {
                serde_json::from_str::<FrontierTaskConfig>(t)
                    .with_context(|| format!("{}: task_config", path.display()))?
                    .env
            }
            None => GlobalConfig::default().env_id,
        };
        Ok(GlobalConfig {
            env_id,
            ..GlobalConfig::default()
        })
    }
}
