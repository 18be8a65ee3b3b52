//! `frontier-nav plot scaling DIR`: the scaling study's figure (issue 13). `DIR` holds what
//! `scripts/scaling_learned.sh DIR` writes: per map side `N` and explorer `E`, `N.E.json` (the
//! `explore --json` object) and `N.E.time` (GNU time's `%e %M`: wall seconds, peak KiB). Three
//! log-log panels against the map area: wall milliseconds per decision, microseconds per
//! low-level step and peak memory, one line per explorer, each legend entry with the
//! least-squares exponent against the area.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use plotters::prelude::*;

use crate::figure::perr;

/// Arguments of `plot scaling`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory of the scaling runs (`scripts/scaling_learned.sh DIR`).
    dir: PathBuf,
    /// Output PNG (default: DIR/scaling.png).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run: map side, then per-decision ms, per-step us and peak MiB.
#[derive(Clone, Copy, Debug)]
struct Point {
    side: f64,
    values: [f64; 3],
}

const EXPLORERS: [&str; 3] = ["nearest-frontier", "learned-frontier", "hierarchical"];
const PANELS: [&str; 3] = [
    "wall ms per decision",
    "wall us per low-level step",
    "peak memory (MiB)",
];

/// Reads the runs of `explorer` in `dir`, sorted by side; errors name the file.
fn read_runs(dir: &Path, explorer: &str) -> Result<Vec<Point>> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for e in entries {
        let path = e
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let Some(side) = name
            .strip_suffix(&format!(".{explorer}.json"))
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not an explore --json object", path.display()))?;
        let num = |k: &str| {
            v[k].as_f64()
                .with_context(|| format!("{}: no number `{k}`", path.display()))
        };
        let (episodes, steps, decisions) =
            (num("episodes")?, num("steps_mean")?, num("subgoals_mean")?);
        let time = path.with_extension("time");
        let t = std::fs::read_to_string(&time)
            .with_context(|| format!("reading {}", time.display()))?;
        let f: Vec<f64> = t
            .split_whitespace()
            .rev()
            .take(2)
            .map(str::parse)
            .collect::<Result<_, _>>()
            .ok()
            .filter(|f: &Vec<f64>| f.len() == 2)
            .with_context(|| format!("{}: not GNU time's `%e %M`", time.display()))?;
        let (kib, wall) = (f[0], f[1]);
        if episodes < 1.0 || steps <= 0.0 || decisions <= 0.0 || wall <= 0.0 {
            bail!(
                "{}: no episodes, steps or time to divide by",
                path.display()
            );
        }
        out.push(Point {
            side: f64::from(side),
            values: [
                1e3 * wall / (decisions * episodes),
                1e6 * wall / (steps * episodes),
                kib / 1024.0,
            ],
        });
    }
    out.sort_by(|a, b| a.side.total_cmp(&b.side));
    Ok(out)
}

/// Least-squares slope of `ln y` against `ln x`.
fn exponent(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + x.ln() / n, b + y.ln() / n)
    });
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        let dx = x.ln() - mx;
        (a + dx * (y.ln() - my), b + dx * dx)
    });
    if den > 0.0 { num / den } else { f64::NAN }
}

/// Runs `plot scaling`.
pub fn run(args: Args) -> Result<ExitCode> {
    let runs: Vec<(&str, Vec<Point>)> = EXPLORERS
        .iter()
        .map(|&e| Ok((e, read_runs(&args.dir, e)?)))
        .collect::<Result<_>>()?;
    if runs.iter().all(|(_, r)| r.is_empty()) {
        bail!(
            "{}: no scaling runs (N.EXPLORER.json and .time; see scripts/scaling_learned.sh)",
            args.dir.display()
        );
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("scaling.png"));
    crate::figure::save(&out, 1650, 560, |root| {
        let root = root
            .titled(
                "cost against map area (procedural floorplans, explore on 2 threads)",
                ("sans-serif", 22),
            )
            .map_err(perr)?;
        for (k, area) in root.split_evenly((1, 3)).iter().enumerate() {
            // x: log2 of the side, labelled as the map size (the slopes in the legend are
            // against the area).
            let series: Vec<(&str, Vec<(f64, f64)>)> = runs
                .iter()
                .map(|(e, r)| (*e, r.iter().map(|p| (p.side.log2(), p.values[k])).collect()))
                .collect();
            let all = series.iter().flat_map(|(_, s)| s.iter());
            let (x0, x1, y0, y1) = all.fold(
                (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64),
                |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(PANELS[k], ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(x0 - 0.3..x1 + 0.3, (y0 / 1.5..y1 * 1.5).log_scale())
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_desc("map size (log scale)")
                .x_labels(((x1 - x0).round() as usize + 1).max(2))
                .x_label_formatter(&|x| {
                    let s = 2f64.powf(x.round());
                    format!("{s:.0}x{s:.0}")
                })
                .y_label_formatter(&|y| {
                    if *y >= 10.0 {
                        format!("{y:.0}")
                    } else if *y >= 1.0 {
                        format!("{y:.1}")
                    } else {
                        format!("{y:.3}")
                    }
                })
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(perr)?;
            for (j, (e, pts)) in series
                .iter()
                .enumerate()
                .filter(|(_, (_, p))| !p.is_empty())
            {
                let colour = Palette99::pick(j).to_rgba();
                let by_area: Vec<(f64, f64)> =
                    pts.iter().map(|&(x, y)| (4f64.powf(x), y)).collect();
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                    .map_err(perr)?
                    .label(format!("{e} (area^{:.2})", exponent(&by_area)))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(perr)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(perr)?;
        }
        Ok(())
    })?;
    for (e, r) in &runs {
        if r.len() > 1 {
            let pts: Vec<(f64, f64)> = r.iter().map(|p| (p.side * p.side, p.values[0])).collect();
            println!(
                "{e}: {} sizes, ms per decision ~ area^{:.2}",
                r.len(),
                exponent(&pts)
            );
        }
    }
    eprintln!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponent_of_a_power_law_is_its_power() {
        let pts: Vec<(f64, f64)> = [32.0f64, 64.0, 128.0, 512.0]
            .iter()
            .map(|&s| (s * s, 3.0 * (s * s).powf(0.7)))
            .collect();
        assert!((exponent(&pts) - 0.7).abs() < 1e-9);
        assert!(exponent(&pts[..1]).is_nan());
    }
}
