//! `frontier-nav plot`: PNG figures. `plot explore` draws mean coverage against low-level steps
//! for several explorers on the same seeds; `plot run RUN_DIR` (training curves) lives in
//! [`crate::plot_run`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use fnav_mapping::Replan;
use plotters::prelude::*;

use crate::explore::{ExploreOpts, explorer_kind, mean_coverage_after, progress, run_episodes};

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
struct ExploreArgs {
    /// Comma-separated explorers; each may end in `:commit` or `:on-change` to override
    /// `--replan` (e.g. `nearest-frontier,nearest-frontier:commit,utility`).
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

/// One curve: its label and mean coverage after 0..=steps steps.
type Curve = (String, Vec<f64>);

fn plot_explore(a: ExploreArgs) -> Result<ExitCode> {
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let (w, h) = (a.size[0], a.size[1]);
    if !(200..=8000).contains(&w) || !(150..=8000).contains(&h) {
        bail!("--size {w} {h}: width must be in 200..=8000 and height in 150..=8000");
    }
    let (layout, env_name) = a.opts.layout()?;
    let mut curves: Vec<Curve> = Vec::new();
    for spec in a
        .explorers
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let (name, replan) = match spec.split_once(':') {
            Some((n, "commit")) => (n, Some(Replan::Commit)),
            Some((n, "on-change")) => (n, Some(Replan::OnChange)),
            Some((_, r)) => bail!("--explorers {spec:?}: replan {r:?} is not commit or on-change"),
            None => (spec, None),
        };
        let mut cfg = a.opts.config(explorer_kind(name)?)?;
        if let Some(r) = replan {
            cfg.replan = r;
        }
        let n = a.opts.episodes;
        let stats = run_episodes(&layout, &cfg, a.opts.seed, n, &progress(n, name))?;
        let curve: Vec<f64> = (0..=a.steps)
            .map(|k| mean_coverage_after(&stats, k))
            .collect();
        let covered = stats.iter().filter(|s| s.covered).count();
        let label = format!("{name} ({})", cfg.replan.name());
        eprintln!(
            "{label}: {covered}/{n} covered, mean coverage after {} steps {:.3}",
            a.steps, curve[a.steps as usize]
        );
        curves.push((label, curve));
    }
    if curves.is_empty() {
        bail!("--explorers names no explorer");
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

/// Draws the curves into an RGB image.
fn draw(curves: &[Curve], title: &str, w: u32, h: u32) -> Result<image::RgbImage> {
    let steps = curves[0].1.len() as u32 - 1;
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
        for (i, (label, curve)) in curves.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    curve.iter().enumerate().map(|(k, &v)| (k as u32, v)),
                    colour.stroke_width(2),
                ))
                .map_err(|x| e(&x))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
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
