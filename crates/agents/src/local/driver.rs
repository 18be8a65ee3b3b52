//! The bridge from a burn local policy to the hierarchical explorer's local driver.
//!
//! The driver itself ([`LocalDriver`]) lives in `fnav-infer`, burn-free, so that the Python
//! package runs the hierarchical explorer too; it acts through the ConvLSTM's hand-written
//! kernel. Here a burn network (a loaded file, or one in memory) becomes a driver: the CLI
//! loads files through burn's loader (its checks and messages), then converts.

use std::path::Path;

use fnav_learning::burn::tensor::Device;
use fnav_learning::checkpoint;
use fnav_learning::env::ActionSpace;
use fnav_learning::nets::ConvLstmPolicy;
use fnav_learning::policy::Policy;
use fnav_tasks::local_task::LocalTaskConfig;

pub use fnav_infer::local_driver::{DriveEnd, DriveLimits, DriveOutcome, LocalDriver};

use crate::{Error, Result};

/// Loads a `train local` checkpoint (e.g. `assets/local_policy.safetensors`) the way
/// `eval local` does: the network shape from the metadata `policy_config`, the task settings
/// (observation, frame) from `task_config`, then the weights. Errors name the file.
pub fn load_local_policy(
    path: &Path,
    device: &Device,
) -> Result<(ConvLstmPolicy, LocalTaskConfig)> {
    let info = checkpoint::read_info(path)?;
    let (net_cfg, task) = super::meta::LocalMeta::policy_and_task(path, &info)?;
    let net = checkpoint::load_policy(path, net_cfg.init_for_load(device)?)?;
    Ok((net, task))
}

/// A driver for `net` (its current weights, through the acting kernel) trained with task
/// settings `task`.
pub fn driver_of(net: &ConvLstmPolicy, task: LocalTaskConfig) -> Result<LocalDriver> {
    let actions = match net.action_space() {
        ActionSpace::Discrete { n } => n,
        other => {
            return Err(Error::Mismatch(format!(
                "the local policy has {other:?}, the local task takes {} actions",
                fnav_tasks::local_task::NUM_ACTIONS
            )));
        }
    };
    let kernel = crate::kernels::conv_lstm_kernel(net)?;
    Ok(LocalDriver::new(
        kernel,
        (net.height, net.width),
        actions,
        task,
    )?)
}

/// Loads `path` ([`load_local_policy`]) onto `device` as a driver.
pub fn load_driver(path: &Path, device: &Device) -> Result<LocalDriver> {
    let (net, task) = load_local_policy(path, device)?;
    driver_of(&net, task)
}
