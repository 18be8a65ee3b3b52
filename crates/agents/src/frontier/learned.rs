//! The frontier policy as an explorer (`explore --explorer learned-frontier`) and as the
//! hierarchical explorer's scorer: [`FrontierScorer`] and [`LearnedFrontier`] live in
//! `fnav-infer` (burn-free, so the Python package runs them too); this is the bridge from a
//! burn network. Files load through [`FrontierPolicy::load`] (its checks and messages), then
//! the weights go to the hand-written kernel.

use std::path::Path;

use fnav_learning::burn::tensor::Device;
use fnav_learning::nets::FrontierPolicy;

pub use fnav_infer::{FrontierScorer, LearnedFrontier};

use crate::kernels::params_of;
use crate::{Error, Result};

/// A scorer with `net`'s current weights (see [`FrontierScorer`]).
pub fn scorer(net: &FrontierPolicy) -> Result<FrontierScorer> {
    let cfg = net.config();
    FrontierScorer::new(&params_of(net), &cfg.ignore_features, cfg.max_candidates)
        .map_err(|e| Error::Msg(format!("frontier policy: {e}")))
}

/// Loads a frontier-policy file into a scorer; errors name the file.
pub fn load_scorer(path: &Path, device: &Device) -> Result<FrontierScorer> {
    scorer(&FrontierPolicy::load(path, device)?)
}

/// Loads a frontier-policy file as the `learned-frontier` explorer; errors name the file.
pub fn load_learned_frontier(path: &Path, device: &Device) -> Result<LearnedFrontier> {
    Ok(LearnedFrontier::new(load_scorer(path, device)?))
}
