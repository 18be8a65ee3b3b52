//! `frontier-nav plot run RUN_DIR`: training curves of a run directory's `metrics.jsonl` (the
//! paper's figures 7 and 8): episodic return, validation episodes covered, and the PPO losses
//! (value, policy, entropy, approx KL) against `global_step`, one panel each, in one PNG
//! (default `RUN_DIR/curves.png`).
//!
//! `plot run RUN_DIR --figure 5` draws the paper's figure 5 from a `train local` run: the mean
//! return of the training episodes of each update (thin) and its moving average over 10
//! updates (thick) against env steps (`charts/total_steps`, imitation frames included, or
//! `global_step`), validation mean return on held-out submaps (dots), and the curriculum: a
//! grey tick at every stage (another submap finished by every env) and a shaded band once the
//! curriculum is over (uniform draws); imitation updates are drawn in orange, PPO in blue
//! (default `RUN_DIR/figure5.png`).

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

fn read_rows(dir: &Path) -> Result<Vec<Value>> {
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
    Ok(rows)
}

/// The paper's figure 5 (see the module docs).
fn figure5(dir: &Path, out: Option<&Path>) -> Result<ExitCode> {
    let rows = read_rows(dir)?;
    if rows.iter().all(|r| r["charts/curriculum_stage"].is_null()) {
        bail!(
            "{}: no charts/curriculum_stage: not a train-local run",
            dir.join("metrics.jsonl").display()
        );
    }
    let x_of = |r: &Value| {
        r["charts/total_steps"]
            .as_f64()
            .or_else(|| r["global_step"].as_f64())
    };
    // (x, return, is imitation) per update with a return.
    let pts: Vec<(f64, f64, bool)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                x_of(r)?,
                r["charts/episodic_return"].as_f64()?,
                r["charts/phase"].as_str() == Some("imitation"),
            ))
        })
        .collect();
    let val: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((x_of(r)?, r["val/mean_return"].as_f64()?)))
        .collect();
    let mut stages = Vec::new();
    let mut last_stage = None;
    let mut uniform_from = None;
    for r in &rows {
        let (Some(x), Some(st)) = (x_of(r), r["charts/curriculum_stage"].as_u64()) else {
            continue;
        };
        // Stages count on after the curriculum (every `repeats` episodes of uniform draws);
        // only the curriculum's own are marked.
        if last_stage.is_some_and(|l| st > l) && uniform_from.is_none() {
            stages.push(x);
        }
        last_stage = Some(st);
        if uniform_from.is_none() && r["charts/curriculum_progress"].as_f64() >= Some(1.0) {
            uniform_from = Some(x);
        }
    }
    let smooth: Vec<(f64, f64)> = (0..pts.len())
        .map(|i| {
            let lo = i.saturating_sub(9);
            let w = &pts[lo..=i];
            (
                pts[i].0,
                w.iter().map(|p| p.1).sum::<f64>() / w.len() as f64,
            )
        })
        .collect();
    let max_x = pts.iter().map(|p| p.0).fold(1.0f64, f64::max);
    let (lo, hi) = pts
        .iter()
        .map(|p| p.1)
        .chain(val.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    if !lo.is_finite() {
        bail!("{}: no episode returns logged", dir.display());
    }
    let pad = ((hi - lo) * 0.05).max(1.0);
    let (lo, hi) = (lo - pad, hi + pad);
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string());
    let out = out.map_or_else(|| dir.join("figure5.png"), Path::to_path_buf);
    let (w, h) = (1100u32, 600u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let e = |x: &dyn std::fmt::Display| anyhow!("plotters: {x}");
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{name}: mean episode return during training (local policy)"),
                ("sans-serif", 22),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..max_x, lo..hi)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("env steps")
            .y_desc("mean return")
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|x| format!("{:.0}k", x / 1000.0))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|x| e(&x))?;
        if let Some(u) = uniform_from {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(u, lo), (max_x, hi)],
                    RGBColor(235, 235, 235).filled(),
                )))
                .map_err(|x| e(&x))?
                .label("curriculum done: uniform submaps")
                .legend(|(x, y)| {
                    Rectangle::new(
                        [(x, y - 5), (x + 16, y + 5)],
                        RGBColor(220, 220, 220).filled(),
                    )
                });
        }
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(
                stages
                    .iter()
                    .map(|&x| PathElement::new(vec![(x, lo), (x, lo + (hi - lo) * 0.04)], grey)),
            )
            .map_err(|x| e(&x))?
            .label("curriculum stage (tick)")
            .legend(move |(x, y)| PathElement::new(vec![(x + 8, y - 6), (x + 8, y + 6)], grey));
        let ppo = RGBColor(40, 90, 200);
        let imi = RGBColor(230, 120, 20);
        for (phase, colour, label) in [(false, ppo, "PPO"), (true, imi, "imitation (DAgger)")] {
            let raw: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.2 == phase)
                .map(|p| (p.0, p.1))
                .collect();
            if raw.is_empty() {
                continue;
            }
            let sm: Vec<(f64, f64)> = smooth
                .iter()
                .zip(&pts)
                .filter(|(_, p)| p.2 == phase)
                .map(|(s, _)| *s)
                .collect();
            chart
                .draw_series(LineSeries::new(raw, colour.mix(0.3).stroke_width(1)))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(LineSeries::new(sm, colour.stroke_width(3)))
                .map_err(|x| e(&x))?
                .label(format!("{label}: training episodes (10-update mean)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(3))
                });
        }
        chart
            .draw_series(val.iter().map(|&p| Circle::new(p, 4, BLACK.filled())))
            .map_err(|x| e(&x))?
            .label("validation (held-out submaps, argmax)")
            .legend(|(x, y)| Circle::new((x + 8, y), 4, BLACK.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).context("plot buffer size")?;
    fnav_world::render::save_png(&img, &out)
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "wrote {} ({} updates, {} curriculum stages)",
        out.display(),
        rows.len(),
        stages.len()
    );
    Ok(ExitCode::SUCCESS)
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
