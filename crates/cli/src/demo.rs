//! `frontier-nav demo`: the newcomer's main job. Explores one FourRooms layout with the best
//! explorer available (nearest-frontier, re-deciding on change; later issues swap in the learned
//! explorer), prints a short summary beside nearest-frontier committing to each plan on the
//! same layout, and writes the episode as a GIF.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use fnav_mapping::{EpisodeRunner, ExploreConfig, ExplorerKind, Replan};

/// Arguments of `demo` (none needed).
#[derive(clap::Args)]
pub struct Args {
    /// FourRooms layout seed.
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    /// Output GIF: true map (agent, view highlighted) beside the observed map (unseen black,
    /// frontier clusters coloured, target framed, plan dotted), one frame per step.
    #[arg(long, default_value = "demo.gif")]
    out: PathBuf,
    /// Tile size in pixels.
    #[arg(long, default_value_t = 16)]
    tile: u32,
}

/// Runs the demo.
pub fn run(args: Args) -> Result<ExitCode> {
    let env = "MiniGrid-FourRooms-v0";
    let layout = fnav_world::make(env)?;
    let best = ExploreConfig {
        explorer: ExplorerKind::NearestFrontier,
        replan: Replan::OnChange,
        ..ExploreConfig::default()
    };
    let (s, frames, bytes) =
        crate::explore::write_gif(&layout, &best, args.seed, args.tile, &args.out)?;
    let commit = ExploreConfig {
        replan: Replan::Commit,
        record_curve: false,
        ..best.clone()
    };
    let c = EpisodeRunner::with_layout(layout, commit)?.run(args.seed);
    println!(
        "{env} seed {}: nearest-frontier (on-change) {} in {} low-level steps, {} sub-goals, \
         coverage {:.0}% of {} reachable cells",
        args.seed,
        if s.covered {
            "covered the map"
        } else {
            "stopped"
        },
        s.steps,
        s.decisions,
        100.0 * s.coverage,
        s.reachable
    );
    println!(
        "  for comparison, nearest-frontier committing to each plan: {} steps, {} sub-goals, \
         coverage {:.0}%",
        c.steps,
        c.decisions,
        100.0 * c.coverage
    );
    println!(
        "wrote {} ({frames} frames, {} KiB): true map | observed map (unseen black, frontier \
         clusters coloured, target framed white, plan dotted yellow), step count and coverage bar",
        args.out.display(),
        bytes.div_ceil(1024)
    );
    Ok(ExitCode::SUCCESS)
}
