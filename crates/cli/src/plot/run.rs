//! `frontier-nav plot run RUN_DIR`: training curves of a run directory's `metrics.jsonl` (the
//! paper's figures 7 and 8): episodic return, validation episodes covered, and the PPO losses
//! (value, policy, entropy, approx KL) against `global_step`, one panel each, in one PNG
//! (default `RUN_DIR/curves.png`), titled by what the run trained ([`RunTitle`]). With
//! `--figure 5`, the paper's figure 5 of a `train local` run ([`super::figure5`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use plotters::prelude::*;

use super::axis_labels::{step_label, value_label};
use super::figure5::figure5;
use super::run_dir::{RunTitle, read_rows};
use crate::figure::perr;

/// Arguments of `plot run`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directory holding metrics.jsonl.
    dir: PathBuf,
    /// Output PNG (default: DIR/curves.png, or DIR/figure5.png with `--figure 5`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// 5: the paper's figure 5 for a `train local` run (return, curriculum stages).
    #[arg(long)]
    figure: Option<u32>,
}

/// Runs `plot run` from its arguments.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.figure {
        None => plot_run(&args.dir, args.out.as_deref()),
        Some(5) => figure5(&args.dir, args.out.as_deref()),
        Some(n) => bail!("--figure {n}: plot run draws figure 5 (or the curves without it)"),
    }
}

/// The panels: title and metric key.
const PANELS: [(&str, &str); 6] = [
    ("episodic return", "charts/episodic_return"),
    ("validation episodes covered", "eval/episodes_covered"),
    ("value loss", "losses/value_loss"),
    ("policy loss", "losses/policy_loss"),
    ("entropy", "losses/entropy"),
    ("approx KL", "losses/approx_kl"),
];

/// Draws `dir/metrics.jsonl` to `out` (default `dir/curves.png`).
fn plot_run(dir: &Path, out: Option<&Path>) -> Result<ExitCode> {
    let rows = read_rows(dir)?;
    let series: Vec<Vec<(f64, f64)>> = PANELS
        .iter()
        .map(|(_, key)| {
            rows.iter()
                .filter_map(|r| Some((r["global_step"].as_f64()?, r[*key].as_f64()?)))
                .filter(|(_, y)| y.is_finite())
                .collect()
        })
        .collect();
    let title = RunTitle::read(dir).curves();
    let out = out.map_or_else(|| dir.join("curves.png"), Path::to_path_buf);
    crate::figure::save(&out, 1500, 860, |root| {
        let root = root.titled(&title, ("sans-serif", 24)).map_err(perr)?;
        let max_x = rows
            .iter()
            .filter_map(|r| r["global_step"].as_f64())
            .fold(1.0f64, f64::max);
        for (k, (area, pts)) in root.split_evenly((2, 3)).iter().zip(&series).enumerate() {
            let (title, _) = PANELS[k];
            let (lo, hi) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.1), b.max(p.1))
                });
            let (lo, hi) = if pts.is_empty() {
                (0.0, 1.0)
            } else if hi - lo < 1e-9 {
                (lo - 0.5, hi + 0.5)
            } else {
                let pad = (hi - lo) * 0.05;
                (lo - pad, hi + pad)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(
                    if pts.is_empty() {
                        format!("{title} (no data)")
                    } else {
                        title.to_string()
                    },
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(72)
                .build_cartesian_2d(0f64..max_x, lo..hi)
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(6)
                .x_label_formatter(&|x| step_label(*x, max_x))
                .y_label_formatter(&|y| value_label(*y, lo, hi, 6))
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(perr)?;
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(perr)?;
            // Validation points are sparse, and a lone point draws no line.
            if k == 1 || pts.len() == 1 {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(perr)?;
            }
        }
        Ok(())
    })?;
    eprintln!("wrote {} ({} updates)", out.display(), rows.len());
    Ok(ExitCode::SUCCESS)
}
