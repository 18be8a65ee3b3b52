//! Adapters that turn the tasks layer's RL problems into [`VecEnv`](crate::env::VecEnv)s the
//! PPO trainer drives.

pub mod frontier;
pub mod global;
pub mod local;
