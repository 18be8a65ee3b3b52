//! `frontier-nav render`: draw an environment (full grid + agent view) to PNG.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use fnav_world::render::{self, TileRenderer};

/// Arguments of `render`.
#[derive(clap::Args)]
pub struct Args {
    /// MiniGrid id of the layout.
    #[arg(long, default_value = "MiniGrid-FourRooms-v0")]
    env: String,
    /// Layout seed (MiniGrid-compatible for FourRooms and Empty).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A text map file to render instead of `--env`.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Output PNG of the full grid, the agent's view highlighted.
    #[arg(long, default_value = "fourrooms.png")]
    out: PathBuf,
    /// Also write the agent's egocentric view to this PNG.
    #[arg(long)]
    view_out: Option<PathBuf>,
    /// Tile size in pixels.
    #[arg(long, default_value_t = 32)]
    tile: u32,
}

/// Renders and writes the PNG(s).
pub fn run(args: Args) -> Result<ExitCode> {
    let layout = crate::util::layout(&args.env, args.map.as_deref())?;
    let mut env = crate::util::env(layout, args.seed)?;
    let mut r = TileRenderer::new(args.tile);
    let img = render::render_env(&mut r, &mut env);
    render::save_png(&img, &args.out).with_context(|| format!("--out {}", args.out.display()))?;
    eprintln!(
        "wrote {} ({}x{})",
        args.out.display(),
        img.width(),
        img.height()
    );
    if let Some(v) = &args.view_out {
        let img = render::render_view(&mut r, &mut env);
        render::save_png(&img, v).with_context(|| format!("--view-out {}", v.display()))?;
        eprintln!("wrote {}", v.display());
    }
    Ok(ExitCode::SUCCESS)
}
