//! `frontier-nav demo`: the newcomer's main job.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use fnav_world::render::{self, TileRenderer};

/// Arguments of `demo` (none needed).
#[derive(clap::Args)]
pub struct Args {
    /// FourRooms layout seed.
    #[arg(long, default_value_t = 100000)]
    seed: u64,
    /// Output image.
    #[arg(long, default_value = "fourrooms.png")]
    out: PathBuf,
}

/// Renders the FourRooms layout and prints a summary.
pub fn run(args: Args) -> Result<ExitCode> {
    let layout = fnav_world::make("MiniGrid-FourRooms-v0")?;
    let mut env = crate::util::env(layout, args.seed)?;
    let img = render::render_env(&mut TileRenderer::new(32), &mut env);
    render::save_png(&img, &args.out)?;
    let p = env.agent_pos();
    println!(
        "MiniGrid-FourRooms-v0 seed {}: agent at ({}, {}) facing {:?}",
        args.seed,
        p.x,
        p.y,
        env.agent_dir()
    );
    println!(
        "exploration is coming in the mapping layer; wrote {}",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
