//! Small helpers shared by subcommands: env construction, atomic writes, JSON output.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use fnav_world::{Env, Layout, textmap};

/// The layout for `--env ID` or, when `map` is given, the fixed layout of a text map file.
pub fn layout(env_id: &str, map: Option<&Path>) -> Result<Arc<dyn Layout>> {
    match map {
        Some(p) => {
            let state = textmap::load(p)?;
            Ok(Arc::new(fnav_world::layout::FixedLayout::new(state)))
        }
        None => fnav_world::make(env_id).with_context(|| format!("--env {env_id}")),
    }
}

/// A fresh env of `layout`, reset to `seed`.
pub fn env(layout: Arc<dyn Layout>, seed: u64) -> Result<Env> {
    let mut env = Env::new(layout, 7)?;
    env.reset(seed);
    Ok(env)
}

/// Writes bytes atomically: a temp file beside `path`, then a rename, so a crash never leaves
/// a half-written output.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    fnav_base::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Checks a `--tile` size against the renderer's range before any work starts.
pub fn check_tile(tile: u32) -> Result<()> {
    fnav_world::render::TileRenderer::try_new(tile)
        .map(|_| ())
        .context("--tile")
}
