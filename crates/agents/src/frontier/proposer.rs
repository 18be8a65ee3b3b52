//! The frontier-selection policy as a proposer of the hierarchical explorer
//! ([`FrontierProposer`], `fnav-infer`'s), loaded through burn's loader.

use std::path::Path;

use fnav_learning::burn::tensor::Device;

pub use fnav_infer::proposer::FrontierProposer;

use super::learned::load_scorer;
use crate::Result;

/// Loads frontier-policy weights as a proposer; errors name the file.
pub fn load_frontier_proposer(path: &Path, device: &Device) -> Result<FrontierProposer> {
    Ok(FrontierProposer::new(load_scorer(path, device)?))
}
