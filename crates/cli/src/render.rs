//! `frontier-nav render`: draw an environment (full grid + agent view) to PNG, or one of the
//! paper's figures: `--figure 2` (the environment beside the agent's observed map after its first
//! observation) and `--figure 3` (a strip of observed-map snapshots from one nearest-frontier
//! episode, taken at its decisions, in curriculum order: by known-area size) and `--figure 4`
//! (the local task: a submap cut from the nearest-frontier expert's episode with a start and a
//! goal, its pose-space cost-to-goal heatmap, the baseline's 7x7 local view and the 40x40
//! global view in the agent frame, the last two exactly as the network reads them).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeRunner, Executor, ExploreConfig, Frontiers, ObservedMap,
};
use fnav_world::Layout;
use fnav_world::render::{self, TileRenderer};

use fnav_viz::map_render::{self, Overlay, Window};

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
    /// Draw one of the paper's figures instead: 2 = the environment beside the observed map
    /// (40x40 canvas for FourRooms) after the first observation; 3 = a strip of observed-map
    /// snapshots (submaps) from one nearest-frontier episode, ordered by known-area size;
    /// 4 = a local-task submap (the expert episode of `--env`/`--seed`, its median-size
    /// submap, the task of repeat 0), its cost-to-goal heatmap, the local (7x7) and the global
    /// (40x40, agent frame) view.
    #[arg(long, value_name = "N")]
    figure: Option<u32>,
    /// Snapshots in the figure-3 strip (evenly spaced over the episode's decisions).
    #[arg(long, default_value_t = 8)]
    count: usize,
    /// Output PNG (default: fourrooms.png, figure2.png, figure3.png or figure4.png).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the agent's egocentric view to this PNG (plain render only).
    #[arg(long)]
    view_out: Option<PathBuf>,
    /// Tile size in pixels (default: 32 for the plain render, 16 for figure 2, 12 for figure 3).
    #[arg(long)]
    tile: Option<u32>,
}

/// Renders and writes the PNG(s).
pub fn run(args: Args) -> Result<ExitCode> {
    let layout = crate::util::layout(&args.env, args.map.as_deref())?;
    match args.figure {
        None => plain(&args, layout),
        Some(2) => figure2(&args, layout),
        Some(3) => figure3(&args, layout),
        Some(4) if args.map.is_some() => {
            bail!("--figure 4 draws an expert submap of --env; it does not read --map")
        }
        Some(4) => figure4(&args),
        Some(n) => bail!("--figure {n}: known figures are 2, 3 and 4"),
    }
}

fn save(img: &image::RgbImage, out: &Path) -> Result<()> {
    render::save_png(img, out).with_context(|| format!("--out {}", out.display()))?;
    eprintln!("wrote {} ({}x{})", out.display(), img.width(), img.height());
    Ok(())
}

fn plain(args: &Args, layout: Arc<dyn Layout>) -> Result<ExitCode> {
    let out = args.out.clone().unwrap_or_else(|| "fourrooms.png".into());
    let mut env = crate::util::env(layout, args.seed)?;
    let mut r = TileRenderer::try_new(args.tile.unwrap_or(32)).context("--tile")?;
    let img = render::try_render_env(&mut r, &mut env).context("--tile")?;
    save(&img, &out)?;
    if let Some(v) = &args.view_out {
        let img = render::try_render_view(&mut r, &mut env).context("--tile")?;
        render::save_png(&img, v).with_context(|| format!("--view-out {}", v.display()))?;
        eprintln!("wrote {}", v.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The paper's figure 2: the environment (agent, view highlighted) beside the agent's observed
/// map on the whole canvas after the first observation (frontier clusters coloured).
fn figure2(args: &Args, layout: Arc<dyn Layout>) -> Result<ExitCode> {
    let out = args.out.clone().unwrap_or_else(|| "figure2.png".into());
    let mut ex = Executor::new(layout, 7)?;
    ex.reset(args.seed);
    let mut r = TileRenderer::try_new(args.tile.unwrap_or(16)).context("--tile")?;
    let truth = map_render::true_map(&mut r, ex.env());
    let mut f = Frontiers::new();
    f.detect(ex.map());
    let overlay = Overlay {
        trail: &[],
        frontiers: Some(&f),
        agent: true,
        ..Overlay::default()
    };
    let seen = map_render::observed_map(&mut r, ex.map(), Window::canvas(ex.map()), &overlay);
    let t = r.tile_size();
    save(&map_render::side_by_side(&[&truth, &seen], t / 2), &out)?;
    Ok(ExitCode::SUCCESS)
}

/// Keeps a copy of the observed map at every decision.
#[derive(Default)]
struct Snapshots(Vec<ObservedMap>);

impl EpisodeObserver for Snapshots {
    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        self.0.push(rec.map.clone());
    }
}

/// The paper's figure 3: submaps in curriculum order.
fn figure3(args: &Args, layout: Arc<dyn Layout>) -> Result<ExitCode> {
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let out = args.out.clone().unwrap_or_else(|| "figure3.png".into());
    let mut runner = EpisodeRunner::with_layout(layout, ExploreConfig::default())?;
    let mut snaps = Snapshots::default();
    let mut stats = fnav_mapping::EpisodeStats::default();
    runner.run_with(args.seed, &mut stats, &mut snaps);
    let mut maps = snaps.0;
    if maps.is_empty() {
        bail!("seed {}: the episode made no decision", args.seed);
    }
    maps.sort_by_key(ObservedMap::seen_count);
    let n = args.count.min(maps.len());
    let picked: Vec<&ObservedMap> = (0..n)
        .map(|k| {
            &maps[if n == 1 {
                0
            } else {
                k * (maps.len() - 1) / (n - 1)
            }]
        })
        .collect();
    // One window for all: the largest submap's seen bounding box, so the strip lines up.
    let (lo, hi) = picked.last().expect("n >= 1").seen_bbox();
    let win = Window::bbox(lo, hi, 1);
    let mut r = TileRenderer::try_new(args.tile.unwrap_or(12)).context("--tile")?;
    let imgs: Vec<_> = picked
        .iter()
        .map(|m| map_render::observed_map(&mut r, m, win, &Overlay::default()))
        .collect();
    let refs: Vec<&image::RgbImage> = imgs.iter().collect();
    eprintln!(
        "seed {}: {} decisions, known cells of the {n} snapshots: {:?}",
        args.seed,
        maps.len(),
        picked.iter().map(|m| m.seen_count()).collect::<Vec<_>>()
    );
    save(&map_render::side_by_side(&refs, r.tile_size() / 2), &out)?;
    Ok(ExitCode::SUCCESS)
}

/// The paper's figure 4: the local task on one submap. Panels, left to right: the submap
/// (white known free, grey known blocked, black unseen) with the start pose (red triangle on
/// black) and the goal (green); the fewest actions to the goal from each cell
/// (pose-space, best heading; pale = near, dark = far); the baseline's 7x7 egocentric view
/// (agent at the bottom centre facing up; white free, grey blocked, red not visible, green
/// goal); the global view of the local policy, 40x40 centred on the agent and rotated so that
/// it faces up (white free, grey blocked, red the agent, green the goal, black unseen).
fn figure4(args: &Args) -> Result<ExitCode> {
    use fnav_tasks::local_task::{LocalEpisode, LocalObservation, LocalTaskConfig, PoseCostToGo};
    let out = args.out.clone().unwrap_or_else(|| "figure4.png".into());
    let expert = fnav_tasks::expert::ExpertConfig {
        env: args.env.clone(),
        episodes: 1,
        seed: args.seed,
        ..Default::default()
    };
    let source = fnav_tasks::SubmapSource::generate(
        &expert,
        fnav_tasks::SubmapConfig {
            decision_stride: 3,
            ..Default::default()
        },
    )
    .with_context(|| format!("expert submaps of {} seed {}", args.env, args.seed))?;
    if source.is_empty() {
        bail!(
            "{} seed {}: the expert episode gave no submaps",
            args.env,
            args.seed
        );
    }
    let idx = source.len() / 2;
    let submap = source.get(idx);
    let mut planner = fnav_mapping::PosePlanner::new();
    let task = source.task(idx, 0, &mut planner);
    let t = args.tile.unwrap_or(12);
    let mut r = TileRenderer::try_new(t).context("--tile")?;
    let colours = [[235, 235, 235], [110, 110, 110], [200, 40, 40], [0, 200, 0]];
    let world = LocalTaskConfig {
        frame: fnav_mapping::Frame::World,
        ..LocalTaskConfig::default()
    };
    let mut wobs = vec![0.0; world.obs_dim(submap.side())];
    LocalEpisode::new(&world, submap, task).write_obs(submap, &mut wobs);
    // World frame: plane entry [x][y]; the agent's tile shows its heading.
    let mut map = map_render::planes_image(&wobs, submap.side(), t, colours, |x, y| (x, y));
    let a = task.start;
    r.draw(
        &mut map,
        a.pos.x as u32,
        a.pos.y as u32,
        fnav_world::Cell::EMPTY,
        Some(a.dir),
        None,
    );
    let cost = PoseCostToGo::new(submap, task.goal);
    let heat = map_render::cost_heatmap(submap, task.goal, t, |p| {
        fnav_world::Dir::ALL
            .iter()
            .filter_map(|&d| cost.cost(submap, fnav_mapping::Pose::new(p, d)))
            .min()
    });
    let global = LocalTaskConfig {
        frame: fnav_mapping::Frame::Agent,
        ..LocalTaskConfig::default()
    };
    let view = LocalTaskConfig {
        observation: LocalObservation::View,
        goal_vector: false,
        ..LocalTaskConfig::default()
    };
    let side = submap.side();
    let mut obs = vec![0.0; global.obs_dim(side)];
    LocalEpisode::new(&global, submap, task).write_obs(submap, &mut obs);
    // Window [i][j]: i steps ahead of the agent (up), j to its right.
    let gview = map_render::planes_image(&obs, side, t, colours, |i, j| (j, side - 1 - i));
    let v = view.view_size;
    let mut vobs = vec![0.0; view.obs_dim(side)];
    LocalEpisode::new(&view, submap, task).write_obs(submap, &mut vobs);
    // View [i][j] is MiniGrid's [x][y]: the agent at the bottom centre facing up.
    let vt = (side as u32 * t / v as u32).max(1);
    let lview = map_render::planes_image(&vobs, v, vt, colours, |i, j| (i, j));
    eprintln!(
        "{} seed {}: submap {idx} of {} ({} known cells), start {:?} goal {:?}, {} actions",
        args.env,
        args.seed,
        source.len(),
        submap.known_cells(),
        task.start,
        task.goal,
        task.optimal
    );
    save(
        &map_render::side_by_side(&[&map, &heat, &lview, &gview], t),
        &out,
    )?;
    Ok(ExitCode::SUCCESS)
}
