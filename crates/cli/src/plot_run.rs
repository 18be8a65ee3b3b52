//! `frontier-nav plot run RUN_DIR`: training curves of a run directory's `metrics.jsonl` (the
//! paper's figures 7 and 8): episodic return, validation episodes covered, and the PPO losses
//! (value, policy, entropy, approx KL) against `global_step`, one panel each, in one PNG
//! (default `RUN_DIR/curves.png`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use plotters::prelude::*;
use serde_json::Value;

/// Arguments of `plot run`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directory holding metrics.jsonl.
    dir: PathBuf,
    /// Output PNG (default: DIR/curves.png).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `plot run` from its arguments.
pub fn run(args: Args) -> Result<ExitCode> {
    plot_run(&args.dir, args.out.as_deref())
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
pub fn plot_run(dir: &Path, out: Option<&Path>) -> Result<ExitCode> {
    let metrics = dir.join("metrics.jsonl");
    let text = std::fs::read_to_string(&metrics)
        .with_context(|| format!("reading {}", metrics.display()))?;
    let mut rows: Vec<Value> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(line)
            .with_context(|| format!("{} line {}", metrics.display(), i + 1))?;
        rows.push(v);
    }
    if rows.is_empty() {
        bail!("{} has no updates yet", metrics.display());
    }
    let series: Vec<Vec<(f64, f64)>> = PANELS
        .iter()
        .map(|(_, key)| {
            rows.iter()
                .filter_map(|r| Some((r["global_step"].as_f64()?, r[*key].as_f64()?)))
                .filter(|(_, y)| y.is_finite())
                .collect()
        })
        .collect();
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string());
    let out = out.map_or_else(|| dir.join("curves.png"), Path::to_path_buf);
    let (w, h) = (1500u32, 860u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let e = |x: &dyn std::fmt::Display| anyhow!("plotters: {x}");
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled(
                &format!("{name}: training curves over proposals (global_step)"),
                ("sans-serif", 24),
            )
            .map_err(|x| e(&x))?;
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
                .y_label_area_size(64)
                .build_cartesian_2d(0f64..max_x, lo..hi)
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(6)
                .x_label_formatter(&|x| format!("{:.0}k", x / 1000.0))
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|x| e(&x))?;
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(|x| e(&x))?;
            if k == 1 {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(|x| e(&x))?;
            }
        }
        root.present().map_err(|x| e(&x))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).context("plot buffer size")?;
    fnav_world::render::save_png(&img, &out)
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!("wrote {} ({} updates)", out.display(), rows.len());
    Ok(ExitCode::SUCCESS)
}
