//! `frontier-nav plot run RUN_DIR --figure 5`: the paper's figure 5 from a `train local` run:
//! the mean return of the training episodes of each update (thin) and its moving average over
//! 10 updates (thick) against env steps (`charts/total_steps`, imitation frames included, or
//! `global_step`), validation mean return on held-out submaps (dots), and the curriculum: a
//! grey tick at every stage (another submap finished by every env) and a shaded band once the
//! curriculum is over (uniform draws); imitation updates are drawn in orange, PPO in blue
//! (default `RUN_DIR/figure5.png`). The title says what was trained ([`RunTitle`]).

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Result, bail};
use plotters::prelude::*;
use serde_json::Value;

use super::axis_labels::step_label;
use super::run_dir::{RunTitle, read_rows};
use crate::figure::perr;

/// The paper's figure 5 (see the module docs) of the run in `dir`, to `out` (default
/// `dir/figure5.png`).
pub(super) fn figure5(dir: &Path, out: Option<&Path>) -> Result<ExitCode> {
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
    let title = RunTitle::read(dir).figure5();
    let out = out.map_or_else(|| dir.join("figure5.png"), Path::to_path_buf);
    crate::figure::save(&out, 1100, 600, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..max_x, lo..hi)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("env steps")
            .y_desc("mean return")
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|x| step_label(*x, max_x))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        if let Some(u) = uniform_from {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(u, lo), (max_x, hi)],
                    RGBColor(235, 235, 235).filled(),
                )))
                .map_err(perr)?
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
            .map_err(perr)?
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
                .map_err(perr)?;
            chart
                .draw_series(LineSeries::new(sm, colour.stroke_width(3)))
                .map_err(perr)?
                .label(format!("{label}: training episodes (10-update mean)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(3))
                });
        }
        chart
            .draw_series(val.iter().map(|&p| Circle::new(p, 4, BLACK.filled())))
            .map_err(perr)?
            .label("validation (held-out submaps, argmax)")
            .legend(|(x, y)| Circle::new((x + 8, y), 4, BLACK.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        Ok(())
    })?;
    eprintln!(
        "wrote {} ({} updates, {} curriculum stages)",
        out.display(),
        rows.len(),
        stages.len()
    );
    Ok(ExitCode::SUCCESS)
}
