//! Networks, PPO, rollouts, checkpoints and metric logs for frontier-nav, on burn.
//!
//! The crate knows nothing about grids or maps (it depends on no other frontier-nav crate but
//! `fnav-base`): tasks plug in through the [`env::VecEnv`] trait and pick a network that
//! implements [`policy::Policy`]; the agents layer (`fnav-agents`) builds each trained problem
//! from these parts. The PPO trainer ([`ppo::Trainer`])
//! reads CleanRL's order top to bottom: seeding, envs, agent, storage, rollout, GAE, epochs,
//! logging.
//!
//! burn 0.22 carries the backend in the [`Device`](burn::tensor::Device) rather than in a type
//! parameter, so everything here takes a device. The default, [`default_device`], is burn's
//! pure-Rust Flex CPU backend with autodiff; the `cuda` and `tch` features add GPU backends
//! without changing any code.

#![warn(missing_docs)]

pub mod agent;
pub mod checkpoint;
pub mod distributions;
pub mod env;
mod error;
pub mod gae;
pub mod grad_clip;
pub mod metrics;
pub mod nets;
pub mod optimizer;
pub mod params;
pub mod policy;
pub mod ppo;
pub mod rollout_buffer;
pub mod sharded;

pub use burn;
pub use error::{Error, Result};

/// The training device: burn's Flex CPU backend with autodiff (the `flex` feature, on by
/// default), or burn's first enabled backend otherwise.
pub fn default_device() -> burn::tensor::Device {
    #[cfg(feature = "flex")]
    {
        burn::tensor::Device::flex().autodiff()
    }
    #[cfg(not(feature = "flex"))]
    {
        burn::tensor::Device::default().autodiff()
    }
}
