//! `frontier-nav generate`: datasets.
//!
//! `generate expert --episodes N --seed S --out DIR` writes nearest-frontier expert
//! trajectories as `.npz` shards plus `manifest.json` (schema: `fnav_tasks::expert::SCHEMA`).
//! Settings layer as everywhere: built-in defaults, then `--config FILE` (TOML of
//! `ExpertConfig`), then the flags given. Progress goes to stderr; the last line on stdout
//! summarises what was written.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use fnav_tasks::expert::{self, ExpertConfig};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `generate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Subcommand)]
enum What {
    /// Nearest-frontier expert trajectories and their submaps, as .npz shards + manifest.json.
    Expert(ExpertArgs),
}

#[derive(clap::Args)]
struct ExpertArgs {
    /// Episodes to generate (episode i uses env seed SEED + i).
    #[arg(long)]
    episodes: Option<u64>,
    /// Env seed of the first episode (training data: below 100000).
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory (created; must be empty unless --force).
    #[arg(long)]
    out: PathBuf,
    /// MiniGrid env id.
    #[arg(long)]
    env: Option<String>,
    /// Episodes per shard.
    #[arg(long)]
    shard_size: Option<u64>,
    /// Deflate level 0..=9 of the shard members (0 stores them).
    #[arg(long)]
    compression_level: Option<u32>,
    /// Worker threads (default: all cores). The output is the same for any count.
    #[arg(long)]
    threads: Option<usize>,
    /// TOML file with an ExpertConfig (flags override it).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Replace a previous dataset in --out (removes its manifest.json and shard-*.npz only).
    #[arg(long)]
    force: bool,
}

/// Runs `generate`.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.what {
        What::Expert(a) => expert_cmd(a),
    }
}

fn resolve(a: &ExpertArgs) -> Result<ExpertConfig> {
    let mut cfg = match &a.config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?
        }
        None => ExpertConfig::default(),
    };
    if let Some(v) = a.episodes {
        cfg.episodes = v;
    }
    if let Some(v) = a.seed {
        cfg.seed = v;
    }
    if let Some(v) = &a.env {
        cfg.env = v.clone();
    }
    if let Some(v) = a.shard_size {
        cfg.shard_size = v;
    }
    if let Some(v) = a.compression_level {
        cfg.compression_level = v;
    }
    cfg.validate().context("generate expert")?;
    Ok(cfg)
}

fn expert_cmd(a: ExpertArgs) -> Result<ExitCode> {
    let cfg = resolve(&a)?;
    if a.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("building the worker pool")?;
    let threads = pool.current_num_threads();
    let pb = if std::io::stderr().is_terminal() {
        let pb = ProgressBar::new(cfg.episodes);
        pb.set_style(
            ProgressStyle::with_template(
                "generate expert {bar:40} {pos}/{len} episodes {per_sec} eta {eta}",
            )
            .expect("valid template"),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    let t0 = Instant::now();
    let summary = pool
        .install(|| expert::generate(&cfg, &a.out, a.force, &|n| pb.inc(n)))
        .with_context(|| format!("generate expert --out {}", a.out.display()))?;
    pb.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let c = &summary.counts;
    println!(
        "generate expert: {} episodes ({} covered), {} decisions, {} steps, {} shards, {} bytes \
         ({:.1} MB) in {}, {secs:.1} s ({:.0} episodes/s, {threads} threads)",
        c.episodes,
        c.covered,
        c.decisions,
        c.steps,
        c.shards,
        summary.bytes,
        summary.bytes as f64 / 1e6,
        a.out.display(),
        c.episodes as f64 / secs.max(1e-9),
    );
    Ok(ExitCode::SUCCESS)
}
