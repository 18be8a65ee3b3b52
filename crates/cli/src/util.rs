//! Small helpers shared by subcommands: env construction, atomic writes, JSON output.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use fnav_world::{Env, Layout};

/// The layout for `--env ID` or, when `map` is given, the fixed layout of a text map file
/// (the exploration jobs' own rule, [`fnav_agents::explore::job_layout`]).
pub fn layout(env_id: &str, map: Option<&Path>) -> Result<Arc<dyn Layout>> {
    Ok(fnav_agents::explore::job_layout(env_id, map)?)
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

/// `--seed`/`--episodes` checked as the exploration jobs check them
/// ([`fnav_agents::explore::check_job_seeds`]), the error naming the flag.
pub fn check_seeds(seed: u64, n: u64, any_seed: bool) -> Result<()> {
    Ok(fnav_agents::explore::check_job_seeds(seed, n, any_seed)?)
}

/// A progress bar on stderr for `n` items, hidden when stderr is not a terminal or `n` is small.
pub fn progress(n: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() || n < 2000 {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(n);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} {bar:40} {pos}/{len} {per_sec} eta {eta}",
        )
        .expect("valid template"),
    );
    pb.set_prefix(what.to_string());
    pb
}
