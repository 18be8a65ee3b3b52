//! `frontier-nav demo`: the newcomer's main job. Explores one FourRooms layout with the learned
//! hierarchical explorer and the shipped weights (the frontier-selection policy picks the next
//! frontier cluster, the local policy drives there on the growing observed map; DESIGN.md
//! "Hierarchical explorer"), prints its low-level steps beside the same frontier policy with
//! planner-executed sub-goals and beside nearest-frontier (both replan rules) on the same layout,
//! and writes the hierarchical episode as a GIF. `--classical` runs the nearest-frontier demo.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use fnav_mapping::{EpisodeRunner, EpisodeStats, ExploreConfig, ExplorerKind, Replan};

use fnav_agents::explore::GlobalKind;
use fnav_agents::explore::registry::{ExplorerOptions, ExplorerSpec, LoadedExplorer};
use fnav_viz::gif::{EpisodeGif, record_episode};

/// Arguments of `demo` (none needed).
#[derive(clap::Args)]
pub struct Args {
    /// FourRooms layout seed (an evaluation layout: 100000 and above).
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    /// Output GIF: true map (agent, view highlighted) beside the observed map (unseen black,
    /// frontier clusters coloured, the chosen sub-goal framed, the local policy's path dotted),
    /// one frame per step.
    #[arg(long, default_value = "demo.gif")]
    out: PathBuf,
    /// Tile size in pixels.
    #[arg(long, default_value_t = 16)]
    tile: u32,
    /// Frontier-selection weights (default: the shipped assets/frontier_policy.safetensors).
    #[arg(long)]
    global: Option<String>,
    /// Local-policy weights (default: the shipped assets/local_any.safetensors, any map size).
    #[arg(long)]
    local: Option<PathBuf>,
    /// Run the classical demo instead: nearest-frontier with the pose planner.
    #[arg(long)]
    classical: bool,
}

/// Runs the demo.
pub fn run(args: Args) -> Result<ExitCode> {
    crate::util::check_seeds(args.seed, 1, false)?;
    crate::util::check_tile(args.tile)?;
    let env = "MiniGrid-FourRooms-v0";
    let layout = fnav_world::make(env)?;
    let on_change = ExploreConfig {
        explorer: ExplorerKind::NearestFrontier,
        replan: Replan::OnChange,
        ..ExploreConfig::default()
    };
    let commit = ExploreConfig {
        replan: Replan::Commit,
        record_curve: false,
        ..on_change.clone()
    };
    let nf = EpisodeRunner::with_layout(layout.clone(), on_change.clone())?.run(args.seed);
    let nf_commit = EpisodeRunner::with_layout(layout.clone(), commit)?.run(args.seed);
    let line = |name: &str, s: &EpisodeStats| {
        println!(
            "  {name:<44} {:>4} steps, {:>3} sub-goals, coverage {:.0}%{}",
            s.steps,
            s.decisions,
            100.0 * s.coverage,
            if s.covered { "" } else { " (not covered)" }
        )
    };
    let (shown, frames, bytes) = if args.classical {
        let mut runner =
            LoadedExplorer::Classical(ExplorerKind::NearestFrontier).runner(&layout, &on_change)?;
        let (s, frames, bytes) = record_episode(runner.as_mut(), args.seed, args.tile, &args.out)
            .with_context(|| format!("--gif {}", args.out.display()))?;
        println!(
            "{env} seed {}: {} reachable cells, low-level steps to cover them",
            args.seed, s.reachable
        );
        (s, frames, bytes)
    } else {
        let opts = ExplorerOptions {
            global: args.global.clone(),
            global_kind: GlobalKind::Frontier,
            local: args.local.clone(),
            ..ExplorerOptions::default()
        };
        let hier = ExplorerSpec::Learned("hierarchical").load(&opts)?;
        let planner = ExplorerSpec::Learned("learned-frontier").load(&ExplorerOptions {
            local: None,
            ..opts
        })?;
        let mut rec = EpisodeGif::new(args.tile);
        let mut s = EpisodeStats::default();
        hier.runner(&layout, &on_change)?
            .run_with(args.seed, &mut s, &mut rec);
        let (frames, bytes) = rec
            .save(&args.out)
            .with_context(|| format!("--out {}", args.out.display()))?;
        let mut lf = EpisodeStats::default();
        planner.runner(&layout, &on_change)?.run_with(
            args.seed,
            &mut lf,
            &mut fnav_mapping::NoObserver,
        );
        println!(
            "{env} seed {}: {} reachable cells, low-level steps to cover them",
            args.seed, s.reachable
        );
        line("hierarchical (frontier policy + local policy)", &s);
        line("learned-frontier (frontier policy + planner)", &lf);
        (s, frames, bytes)
    };
    line("nearest-frontier, re-deciding on change", &nf);
    line("nearest-frontier, committing to each plan", &nf_commit);
    println!(
        "wrote {} ({frames} frames, {} KiB, {} steps): true map | observed map (unseen black, \
         frontier clusters coloured, sub-goal framed white, {} dotted yellow), step count and \
         coverage bar",
        args.out.display(),
        bytes.div_ceil(1024),
        shown.steps,
        if args.classical {
            "plan"
        } else {
            "local policy's path to it"
        }
    );
    Ok(ExitCode::SUCCESS)
}
