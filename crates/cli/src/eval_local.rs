//! `frontier-nav eval local`: a local policy on held-out submaps.
//!
//! `eval local --policy PATH --episodes 2000 --seed 100000 --json` builds the submaps of
//! `--expert-episodes` expert episodes from env seed `--seed` (evaluation seeds are 100000 and
//! above, disjoint from training's and validation's), plays `--episodes` episodes with the most
//! likely action (argmax) — episode `i` on submap `i * len / episodes` of the known-area order
//! (`i % len` when there are fewer submaps), its start and goal drawn from the submap's seeded
//! stream — and prints one JSON object:
//!
//! `{"policy", "episodes", "success_rate", "spl", "mean_return", "by_size": [{"known_cells_max",
//! "episodes", "success_rate", "spl"}]}`, where `by_size` buckets the episodes by their submap's
//! known-area size in steps of 50 cells: the bucket with `known_cells_max = 50k` holds sizes in
//! `(50(k-1), 50k]`; empty buckets are left out. `by_side` does the same per canvas side
//! (`{"side", ...}`; `2 * max(W, H) + 2` for a `W x H` layout) and `by_distance` per optimal
//! action count (`{"optimal_max", ...}`, edges 10, 20, 40, ..., 640, then `null`: longer).
//! `--env ID` (repeatable) takes the expert episodes from other layouts than the policy's own.
//!
//! `--policy random` plays uniformly random actions (seeded by `--seed`), the baseline; its
//! task settings come from `--config` (a train-local TOML) or the defaults. A checkpoint
//! carries its own network, task and data settings. `--gif out.gif` also renders the first
//! `--gif-episodes` episodes: the submap (unseen black), the goal (green) and the agent, one
//! frame per action, with a status bar (episode, actions, budget in digits; green once the
//! goal is reached, red on a timeout).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, anyhow};
use fnav_agents::RunConfig;
use fnav_agents::local::TrainLocalConfig;
use fnav_agents::local::eval::{load_policy, play, report};
use fnav_tasks::Submap;
use fnav_tasks::local_task::{EvalSummary, LocalEpisode, LocalObservation};
use fnav_world::render::TileRenderer;
use image::RgbImage;

/// Arguments of `eval local`.
#[derive(clap::Args)]
pub struct Args {
    /// A file from `train local` (best_policy/best/last.safetensors,
    /// assets/local_policy.safetensors) or `random`.
    #[arg(long)]
    policy: String,
    /// Episodes to play.
    #[arg(long, default_value_t = 2000)]
    episodes: u64,
    /// Allow expert seeds below 100000 (training and validation layouts); evaluation numbers
    /// must not come from them.
    #[arg(long)]
    any_seed: bool,
    /// First expert env seed of the held-out submaps (evaluation: 100000 and above).
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    /// Take the submaps only from seeds whose layout is held out of training (maps never
    /// trained on; one layout structure in 8, see crates/tasks/src/seeds.rs).
    #[arg(long)]
    held_out_layouts: bool,
    /// Expert episodes whose submaps are evaluated on (about 15 submaps each in FourRooms).
    #[arg(long, default_value_t = 200)]
    expert_episodes: u64,
    /// Task settings for `--policy random` (a train-local TOML; checkpoints carry their own).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Batch of episodes played at once.
    #[arg(long, default_value_t = 32)]
    batch: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Also write an animated GIF of the first episodes.
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Episodes in the GIF.
    #[arg(long, default_value_t = 4)]
    gif_episodes: u64,
    /// Take the expert episodes from this env id instead of the policy's training envs
    /// (repeat it for a mixture; e.g. `--env FrontierNav-Floorplan-128x128-v0`). An
    /// agent-frame policy reads any canvas through its window.
    #[arg(long)]
    env: Vec<String>,
}

/// Runs `eval local`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.episodes == 0 {
        anyhow::bail!("--episodes must be positive");
    }
    crate::util::check_seeds(args.seed, args.expert_episodes, args.any_seed)?;
    let random = args.policy == "random";
    let (net, task, data) = if random {
        let cfg = match &args.config {
            Some(p) => TrainLocalConfig::load(p)?,
            None => TrainLocalConfig::default(),
        };
        (None, cfg.task, cfg.data)
    } else {
        let p = load_policy(Path::new(&args.policy))?;
        (Some(p.net), p.task, p.data)
    };
    let mut data = data;
    if let Some((first, rest)) = args.env.split_first() {
        data.env = first.clone();
        data.more_envs = rest.to_vec();
        for env in &args.env {
            fnav_world::make(env).map_err(|e| anyhow!("--env {env}: {e}"))?;
        }
        if task.window == 0 && task.observation == LocalObservation::Global {
            // A world-frame policy reads its own canvas only.
            let side = |env: &str| fnav_agents::local::config::canvas_side(env).unwrap_or(0);
            let want = net.as_ref().map_or(side(&args.env[0]), |n| n.height);
            if let Some(env) = args.env.iter().find(|e| side(e) != want) {
                anyhow::bail!(
                    "--env {env}: its canvas has side {}, the policy reads a {want}x{want} \
                     world-frame canvas only",
                    side(env)
                );
            }
        }
    }
    let source = data.source(args.seed, args.expert_episodes, args.held_out_layouts)?;
    eprintln!(
        "{} held-out submaps from {} expert episodes from seed {} ({})",
        source.len(),
        args.expert_episodes,
        args.seed,
        fnav_tasks::seeds::Seeds::new(args.seed, args.held_out_layouts).describe()
    );
    let n = args.batch.clamp(1, args.episodes as usize);
    let mut gif = args
        .gif
        .as_ref()
        .map(|_| GifBuilder::new(args.gif_episodes));
    let outcomes = play(
        net.as_ref(),
        &source,
        &task,
        args.episodes,
        n,
        args.seed,
        |i, submap, e| {
            if let Some(g) = gif.as_mut() {
                g.watch(i, submap, e);
            }
        },
    )?;
    let sum = EvalSummary::of(&outcomes);
    if let (Some(g), Some(path)) = (gif, &args.gif) {
        let (frames, bytes) = g.save(path)?;
        eprintln!("wrote {} ({frames} frames, {bytes} bytes)", path.display());
    }
    let v = report(&args.policy, &sum);
    if args.json {
        println!("{v}");
    } else {
        println!(
            "{}: {} episodes, success {:.3}, SPL {:.3}, mean return {:.1}",
            args.policy, sum.episodes, sum.success_rate, sum.spl, sum.mean_return
        );
        for b in &sum.by_side {
            println!(
                "  canvas {:>3}: {:>5} episodes, success {:.3}, SPL {:.3}",
                b.side, b.episodes, b.success_rate, b.spl
            );
        }
        for b in &sum.by_distance {
            let max = b.optimal_max.map_or("any".to_string(), |m| m.to_string());
            println!(
                "  optimal <= {:>3}: {:>5} episodes, success {:.3}, SPL {:.3}",
                max, b.episodes, b.success_rate, b.spl
            );
        }
        for b in &sum.by_size {
            println!(
                "  known <= {:>3}: {:>5} episodes, success {:.3}, SPL {:.3}",
                b.known_cells_max, b.episodes, b.success_rate, b.spl
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Tile size of the GIF.
const TILE: u32 = 10;

/// Collects frames of the first episodes (they may run interleaved in the batch) and writes
/// them one episode after the other.
struct GifBuilder {
    episodes: u64,
    /// Per episode: frames so far.
    frames: Vec<Vec<RgbImage>>,
    renderer: TileRenderer,
}

impl GifBuilder {
    fn new(episodes: u64) -> GifBuilder {
        GifBuilder {
            episodes,
            frames: vec![Vec::new(); episodes as usize],
            renderer: TileRenderer::new(TILE),
        }
    }

    fn watch(&mut self, i: u64, submap: &Submap, e: &LocalEpisode) {
        if i >= self.episodes {
            return;
        }
        let k = i as usize;
        let img =
            fnav_viz::map_render::submap_image(&mut self.renderer, submap, e.task.goal, e.pose);
        // Status bar: episode, actions taken, budget (digits); green once the goal is
        // reached, red on a timeout.
        let bar = fnav_viz::map_render::status_height(TILE);
        let colour = match (e.done, e.reached) {
            (true, true) => [40, 140, 40],
            (true, false) => [160, 40, 40],
            _ => [40, 40, 40],
        };
        let mut framed = RgbImage::from_pixel(img.width(), img.height() + bar, image::Rgb(colour));
        fnav_viz::map_render::blit(&mut framed, &img, 0, 0);
        let status = format!("{}  {} {}", i, e.actions, e.task.budget());
        fnav_viz::map_render::draw_text(
            &mut framed,
            &status,
            4,
            img.height() + 1,
            2,
            [255, 255, 255],
        );
        self.frames[k].push(framed);
    }

    /// Writes the GIF; returns its frames and bytes.
    fn save(self, path: &Path) -> Result<(usize, usize)> {
        let first = self
            .frames
            .iter()
            .find(|f| !f.is_empty())
            .and_then(|f| f.first())
            .ok_or_else(|| anyhow!("no frames to write"))?;
        let mut w = fnav_viz::gif::GifWriter::new(first.width(), first.height())?;
        for f in self.frames.iter().flatten() {
            w.push(f)?;
        }
        let frames = w.frames();
        Ok((frames, w.save(path)?))
    }
}
