//! The local policy: goal-conditioned navigation on submaps (DESIGN.md, "Local policy task"),
//! end to end.
//!
//! - [`config`]: the `train local` settings ([`TrainLocalConfig`]);
//! - [`meta`]: the checkpoint metadata ([`LocalMeta`]), written and read in one place;
//! - [`env`]: the curriculum training env and the batched evaluation driver;
//! - [`dagger`]: the DAgger phase from the pose-space oracle;
//! - [`train`]: the training run ([`train::train`]);
//! - [`eval`]: argmax (or random) play on held-out submaps;
//! - [`driver`]: the policy driving to a sub-goal on the live observed map, for the
//!   hierarchical explorer.

pub mod config;
pub mod dagger;
pub mod driver;
pub mod env;
pub mod eval;
pub mod meta;
pub mod train;

pub use config::{DataConfig, LoopConfig, TrainLocalConfig};
pub use driver::{DriveEnd, DriveLimits, DriveOutcome, LocalDriver, load_local_policy};
pub use env::{LocalVecEnv, local_env};
pub use eval::{LoadedPolicy, load_policy};
pub use meta::LocalMeta;
