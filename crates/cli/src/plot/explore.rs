//! `frontier-nav plot explore`: mean coverage against low-level steps, one curve per explorer,
//! every explorer on the same seeds through the same loaders and episode runners as `explore`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use fnav_mapping::{ExploreSummary, ExplorerKind, Replan, mean_coverage_after};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use fnav_agents::explore::registry::{ExplorerOptions, ExplorerSpec, LoadedExplorer};

use super::explorer_entry::parse_entry;
use crate::figure::perr;
use crate::util::progress;
use fnav_agents::explore::{ExploreJob, GlobalKind};

/// Arguments of `plot explore`.
#[derive(clap::Args)]
#[command(after_help = EXPLORERS_HELP)]
pub struct Args {
    /// Comma-separated explorers, each `NAME[/GLOBAL][:REPLAN]` (see below), e.g.
    /// `nearest-frontier:commit,utility,learned-frontier,hierarchical/polar-sparse:commit`.
    #[arg(long, default_value = "nearest-frontier,utility,random-frontier")]
    explorers: String,
    #[command(flatten)]
    opts: ExploreJob,
    /// Last low-level step on the x axis.
    #[arg(long, default_value_t = 300)]
    steps: u32,
    /// Output PNG.
    #[arg(long, default_value = "coverage.png")]
    out: PathBuf,
    /// Image width and height in pixels.
    #[arg(long, num_args = 2, default_values_t = [960, 600])]
    size: Vec<u32>,
}

const EXPLORERS_HELP: &str = "\
--explorers entries are NAME[/GLOBAL][:REPLAN]:
  NAME    nearest-frontier, utility, frontier-tour, distance-advantage, room-first,
          random-frontier, random-walk, oracle
          (classical; oracle knows the true map, the lower-bound yardstick), learned-frontier
          (the frontier-selection policy, sub-goals executed by the pose planner) or hierarchical
          (a global policy proposes, the local policy assets/local_any.safetensors drives).
  GLOBAL  learned-frontier and hierarchical, the global policy: frontier (default,
          assets/frontier_policy.safetensors), any (assets/frontier_any.safetensors), families
          (the ensemble of frontier_any, frontier_small and frontier_mixed, `--global A+B+C`);
          hierarchical only: polar-sparse (assets/global_sparse.safetensors), polar-dense
          (assets/global_dense_agent.safetensors; polar policies are sampled, seeded per
          episode) or nearest-frontier (the classical proposer).
  REPLAN  commit or on-change, overriding --replan for that entry.
Every entry runs the same episodes (seeds SEED..SEED+EPISODES-1) with the same weights and rules
as `explore --explorer NAME` (learned-frontier and hierarchical load their default assets).
On-change curves are dashed. Each legend entry gives the episodes covered and their mean steps
(over covered episodes, as `explore`); stderr adds the median and p90 per entry.";

/// One curve: its label, mean coverage after 0..=steps steps, and whether it used on-change
/// (drawn dashed).
struct Curve {
    label: String,
    coverage: Vec<f64>,
    on_change: bool,
}

/// Runs `plot explore`.
pub fn run(a: Args) -> Result<ExitCode> {
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let (w, h) = (a.size[0], a.size[1]);
    if !(200..=8000).contains(&w) || !(150..=8000).contains(&h) {
        bail!("--size {w} {h}: width must be in 200..=8000 and height in 150..=8000");
    }
    let (layout, env_name) = a.opts.layout()?;
    let n = a.opts.episodes;
    crate::util::check_seeds(a.opts.seed, n, a.opts.any_seed)?;
    // Parse every entry and load every network before the first episode, so a bad entry or a
    // missing weights file fails at once.
    let mut jobs = Vec::new();
    for spec in a
        .explorers
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let e = parse_entry(spec)?;
        let (global, kind) = match &e.global {
            Some((g, k)) => (Some(g.as_str()), *k),
            None => (None, GlobalKind::Auto),
        };
        let learned = ExplorerSpec::parse(&e.name)?
            .load(&ExplorerOptions {
                global: global.map(str::to_string),
                global_kind: kind,
                local: None,
                ..ExplorerOptions::default()
            })
            .with_context(|| format!("--explorers {spec:?}"))?;
        // A learned runner ignores the config's explorer field.
        let kind = match learned {
            LoadedExplorer::Classical(k) => k,
            _ => ExplorerKind::NearestFrontier,
        };
        let mut cfg = a.opts.config(kind)?;
        if let Some(r) = e.replan {
            cfg.replan = r;
        }
        jobs.push((e, learned, cfg));
    }
    if jobs.is_empty() {
        bail!("--explorers names no explorer");
    }
    let mut curves: Vec<Curve> = Vec::new();
    for (e, learned, cfg) in &jobs {
        let mut label = e.name.clone();
        if let Some(g) = &e.global_name {
            label = format!("{label}/{g}");
        }
        label = format!("{label} ({})", cfg.replan.name());
        let pb = progress(n, &label);
        let stats = learned.run_episodes(&layout, cfg, a.opts.seeds(), n, &|| pb.inc(1))?;
        pb.finish_and_clear();
        let coverage: Vec<f64> = (0..=a.steps)
            .map(|k| mean_coverage_after(&stats, k))
            .collect();
        let s = ExploreSummary::from_stats(&stats);
        eprintln!(
            "{label}: {}/{n} covered, steps mean {:.1} median {:.1} p90 {:.1}, mean coverage \
             after {} steps {:.3}",
            s.covered,
            s.steps_mean,
            s.steps_median,
            s.steps_p90,
            a.steps,
            coverage[a.steps as usize]
        );
        let label = format!(
            "{label}: {}/{n} covered, mean {:.0} steps",
            s.covered, s.steps_mean
        );
        curves.push(Curve {
            label,
            coverage,
            on_change: cfg.replan == Replan::OnChange,
        });
    }
    let title = format!(
        "{env_name}: mean coverage, {} episodes from seed {}",
        a.opts.episodes, a.opts.seed
    );
    let img = draw(&curves, &title, w, h).context("drawing the plot")?;
    fnav_world::render::save_png(&img, &a.out)
        .with_context(|| format!("--out {}", a.out.display()))?;
    eprintln!("wrote {} ({w}x{h})", a.out.display());
    Ok(ExitCode::SUCCESS)
}

/// Line colours (matplotlib's tab10): distinct at a glance, unlike a generated palette.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draws the curves into an RGB image: one colour per curve, dashed for on-change, solid for
/// commit.
fn draw(curves: &[Curve], title: &str, w: u32, h: u32) -> Result<image::RgbImage> {
    let steps = curves[0].coverage.len() as u32 - 1;
    crate::figure::draw(w, h, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0u32..steps, 0f64..1.0)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("low-level steps")
            .y_desc("coverage (fraction of reachable cells seen)")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(perr)?;
        for (i, c) in curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points = c.coverage.iter().enumerate().map(|(k, &v)| (k as u32, v));
            let style = colour.stroke_width(2);
            let drawn = if c.on_change {
                chart.draw_series(DashedLineSeries::new(points, 8, 5, style))
            } else {
                chart.draw_series(LineSeries::new(points, style))
            };
            // One legend element type for both: a dash longer than the sample is a solid line.
            let (dash, gap) = if c.on_change { (8, 5) } else { (40, 1) };
            drawn
                .map_err(perr)?
                .label(c.label.as_str())
                .legend(move |(x, y)| {
                    DashedPathElement::new(
                        vec![(x, y), (x + 28, y)],
                        dash,
                        gap,
                        colour.stroke_width(3),
                    )
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(perr)?;
        Ok(())
    })
}
