//! `frontier-nav plot`: PNG figures. `plot explore` draws mean coverage against low-level steps
//! for several explorers on the same seeds, classical and learned (issue 6), through the same
//! loaders and episode runners as `explore` (so a curve is what `explore` would measure); `plot
//! run RUN_DIR` (training curves) lives in [`crate::plot_run`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use fnav_mapping::{ExploreSummary, ExplorerKind, Replan};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use fnav_agents::default_asset;
use fnav_agents::explore::registry::{ExplorerOptions, ExplorerSpec, LoadedExplorer};

use crate::explore_opts::{ExploreOpts, GlobalKindArg, mean_coverage_after, progress, run_episodes};

/// Arguments of `plot`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Mean coverage (fraction of reachable cells seen) versus low-level steps, one curve per
    /// explorer, all on the same seeds.
    Explore(ExploreArgs),
    /// Training curves of a run directory (`plot run RUN_DIR`, in plot_run.rs).
    Run(crate::plot_run::Args),
}

#[derive(clap::Args)]
#[command(after_help = EXPLORERS_HELP)]
struct ExploreArgs {
    /// Comma-separated explorers, each `NAME[/GLOBAL][:REPLAN]` (see below), e.g.
    /// `nearest-frontier:commit,utility,learned-frontier,hierarchical/polar-sparse:commit`.
    #[arg(long, default_value = "nearest-frontier,utility,random-frontier")]
    explorers: String,
    #[command(flatten)]
    opts: ExploreOpts,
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

/// Runs `plot`.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.what {
        What::Explore(a) => plot_explore(a),
        What::Run(a) => crate::plot_run::run(a),
    }
}

const EXPLORERS_HELP: &str = "\
--explorers entries are NAME[/GLOBAL][:REPLAN]:
  NAME    nearest-frontier, utility, random-frontier, random-walk (classical), learned-frontier
          (the frontier-selection policy, sub-goals executed by the pose planner) or hierarchical
          (a global policy proposes, the local policy assets/local_policy.safetensors drives).
  GLOBAL  hierarchical only, its global policy: frontier (default,
          assets/frontier_policy.safetensors), polar-sparse (assets/global_sparse.safetensors),
          polar-dense (assets/global_dense_agent.safetensors; polar policies are sampled, seeded
          per episode) or nearest-frontier (the classical proposer).
  REPLAN  commit or on-change, overriding --replan for that entry.
Every entry runs the same episodes (seeds SEED..SEED+EPISODES-1) with the same weights and rules
as `explore --explorer NAME` (learned-frontier and hierarchical load their default assets).
On-change curves are dashed. Each legend entry gives the episodes covered and their mean steps
(over covered episodes, as `explore`); stderr adds the median and p90 per entry.";

/// One parsed `--explorers` entry (syntax in [`EXPLORERS_HELP`]).
#[derive(Clone, Debug, PartialEq)]
struct Entry {
    /// `explore --explorer` name.
    name: String,
    /// hierarchical's `--global` (a path or `nearest-frontier`) and its kind; `None` for the
    /// default.
    global: Option<(String, GlobalKindArg)>,
    /// The GLOBAL part as written (for the label).
    global_name: Option<String>,
    /// REPLAN override.
    replan: Option<Replan>,
}

/// The global policies `hierarchical/GLOBAL` names: (name, asset file or `None` for the
/// classical proposer, kind).
const GLOBALS: [(&str, Option<&str>, GlobalKindArg); 4] = [
    (
        "frontier",
        Some("frontier_policy.safetensors"),
        GlobalKindArg::Frontier,
    ),
    (
        "polar-sparse",
        Some("global_sparse.safetensors"),
        GlobalKindArg::Polar,
    ),
    (
        "polar-dense",
        Some("global_dense_agent.safetensors"),
        GlobalKindArg::Polar,
    ),
    ("nearest-frontier", None, GlobalKindArg::Auto),
];

/// Parses one `--explorers` entry; errors quote it and say what is allowed.
fn parse_entry(spec: &str) -> Result<Entry> {
    let bad = |m: String| anyhow!("--explorers {spec:?}: {m} (see `plot explore --help`)");
    let (rest, replan) = match spec.rsplit_once(':') {
        Some((n, "commit")) => (n, Some(Replan::Commit)),
        Some((n, "on-change")) => (n, Some(Replan::OnChange)),
        Some((_, r)) => return Err(bad(format!("replan {r:?} is not commit or on-change"))),
        None => (spec, None),
    };
    let (name, global) = match rest.split_once('/') {
        Some((n, g)) => (n, Some(g)),
        None => (rest, None),
    };
    let learned = matches!(name, "learned-frontier" | "hierarchical");
    if !learned {
        ExplorerKind::from_name(name).map_err(|_| {
            bad(format!(
                "explorer {name:?} is unknown: known are {}, learned-frontier, hierarchical",
                ExplorerKind::ALL.map(ExplorerKind::name).join(", ")
            ))
        })?;
    }
    let resolved = match global {
        None => None,
        Some(g) if name != "hierarchical" => {
            return Err(bad(format!(
                "/{g}: only hierarchical takes a global policy"
            )));
        }
        Some(g) => {
            let Some(&(_, file, kind)) = GLOBALS.iter().find(|(n, ..)| *n == g) else {
                return Err(bad(format!(
                    "global policy {g:?} is unknown: known are {}",
                    GLOBALS.map(|(n, ..)| n).join(", ")
                )));
            };
            let path = file.map_or("nearest-frontier".to_string(), |f| {
                default_asset(f).display().to_string()
            });
            Some((path, kind))
        }
    };
    Ok(Entry {
        name: name.to_string(),
        global: resolved,
        global_name: global.map(str::to_string),
        replan,
    })
}

/// One curve: its label, mean coverage after 0..=steps steps, and whether it used on-change
/// (drawn dashed).
struct Curve {
    label: String,
    coverage: Vec<f64>,
    on_change: bool,
}

fn plot_explore(a: ExploreArgs) -> Result<ExitCode> {
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let (w, h) = (a.size[0], a.size[1]);
    if !(200..=8000).contains(&w) || !(150..=8000).contains(&h) {
        bail!("--size {w} {h}: width must be in 200..=8000 and height in 150..=8000");
    }
    let (layout, env_name) = a.opts.layout()?;
    let n = a.opts.episodes;
    if a.opts.seed.checked_add(n).is_none() {
        bail!("--seed {} + --episodes {n} overflows", a.opts.seed);
    }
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
            None => (None, GlobalKindArg::Auto),
        };
        let learned = ExplorerSpec::parse(&e.name)?
            .load(&ExplorerOptions {
                global: global.map(str::to_string),
                global_kind: kind.into(),
                local: None,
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
        let stats = run_episodes(learned, &layout, cfg, a.opts.seed, n, &pb)?;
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
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let e = |e: &dyn std::fmt::Display| anyhow!("plotters: {e}");
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0u32..steps, 0f64..1.0)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("low-level steps")
            .y_desc("coverage (fraction of reachable cells seen)")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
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
                .map_err(|x| e(&x))?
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
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    image::RgbImage::from_raw(w, h, buf).context("plot buffer size")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_parse_and_bad_ones_name_the_problem() {
        let e = parse_entry("hierarchical/polar-dense:commit").unwrap();
        assert_eq!(
            (e.name.as_str(), e.global_name.as_deref(), e.replan),
            ("hierarchical", Some("polar-dense"), Some(Replan::Commit))
        );
        let (path, kind) = e.global.unwrap();
        assert!(path.ends_with("global_dense_agent.safetensors") && kind == GlobalKindArg::Polar);
        let e = parse_entry("nearest-frontier:on-change").unwrap();
        assert_eq!((e.global, e.replan), (None, Some(Replan::OnChange)));
        let e = parse_entry("hierarchical/nearest-frontier").unwrap();
        assert_eq!(e.global.unwrap().0, "nearest-frontier");
        for (spec, want) in [
            ("nearest-frontie", "unknown"),
            ("utility:sometimes", "commit or on-change"),
            ("learned-frontier/polar-sparse", "only hierarchical"),
            ("hierarchical/polar", "known are frontier, polar-sparse"),
        ] {
            let m = format!("{:#}", parse_entry(spec).unwrap_err());
            assert!(m.contains(spec) && m.contains(want), "{spec}: {m}");
        }
    }
}
