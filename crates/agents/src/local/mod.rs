//! The local policy: goal-conditioned navigation on submaps (DESIGN.md, "Local policy task"),
//! end to end.
//!
//! - [`config`]: the `train local` settings ([`TrainLocalConfig`]);
//! - [`meta`]: the checkpoint metadata ([`LocalMeta`]), written and read in one place;
//! - [`env`]: the curriculum training env and the batched evaluation driver;
//! - [`dagger`]: the DAgger phase from the pose-space oracle;
//! - [`train`]: the training run ([`train::train`]);
//! - [`eval`]: argmax (or random) play on held-out submaps;
//! - [`driver`]: a burn network as the hierarchical explorer's local driver (the driver
//!   itself, [`LocalDriver`], is `fnav-infer`'s, burn-free).

pub mod config;
pub mod dagger;
pub mod driver;
pub mod env;
pub mod eval;
pub mod meta;
pub mod train;

pub use config::{DataConfig, LoopConfig, TrainLocalConfig};
pub use driver::{
    DriveEnd, DriveLimits, DriveOutcome, LocalDriver, driver_of, load_driver, load_local_policy,
};
pub use env::{LocalVecEnv, local_env};
pub use eval::{LoadedPolicy, load_policy};
pub use meta::LocalMeta;
