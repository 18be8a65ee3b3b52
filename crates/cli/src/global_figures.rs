//! Figures 6 and 9 of the paper from `eval global --plots DIR`: each run is added to
//! `DIR/results.json` and `DIR/hist.json`, and both figures are redrawn from all runs there.

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use fnav_agents::global::ProtocolSummary;
use plotters::prelude::*;
use serde_json::{Value, json};

use crate::figure::perr;

fn label(r: &Value) -> String {
    let p = r["policy"].as_str().unwrap_or("?");
    let p = if Path::new(p).extension().is_some() {
        let path = Path::new(p);
        let parent = path
            .parent()
            .and_then(|d| d.file_name())
            .map(|d| d.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if parent.is_empty() {
            stem
        } else {
            format!("{parent}/{stem}")
        }
    } else {
        p.to_string()
    };
    match p.as_str() {
        "random" | "nearest-frontier" => p,
        _ => format!("{p} ({})", r["mode"].as_str().unwrap_or("?")),
    }
}

fn read_json(path: &Path, empty: Value) -> Result<Value> {
    if !path.exists() {
        return Ok(empty);
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Adds this run to `dir`'s results and histograms and redraws figures 6 and 9.
pub fn write_plots(dir: &Path, result: &Value, hist: &ProtocolSummary) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = label(result);
    let results_path = dir.join("results.json");
    let mut results = read_json(&results_path, json!([]))?;
    let list = results
        .as_array_mut()
        .ok_or_else(|| anyhow!("{}: not a JSON array", results_path.display()))?;
    list.retain(|r| label(r) != name);
    list.push(result.clone());
    crate::util::write_atomic(
        &results_path,
        serde_json::to_string_pretty(&results)?.as_bytes(),
    )?;

    let hist_path = dir.join("hist.json");
    let mut hists = read_json(&hist_path, json!({}))?;
    let map = hists
        .as_object_mut()
        .ok_or_else(|| anyhow!("{}: not a JSON object", hist_path.display()))?;
    let proposals: Vec<u32> = hist.episodes.iter().map(|e| e.proposals).collect();
    let used: Vec<u32> = hist.episodes.iter().map(|e| e.used).collect();
    map.insert(
        name.clone(),
        json!({"proposals": proposals, "used": used, "covered": hist.episodes_covered}),
    );
    crate::util::write_atomic(&hist_path, serde_json::to_string_pretty(&hists)?.as_bytes())?;

    let bars: Vec<(String, f64, f64)> = results
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| {
            (
                label(r),
                r["episodes_covered"].as_f64().unwrap_or(0.0),
                r["mean_reward"].as_f64().unwrap_or(0.0),
            )
        })
        .collect();
    let budget = result["proposals"].as_u64().unwrap_or(0);
    draw_fig6(&dir.join("fig6.png"), &bars, budget)?;
    let series: Vec<(String, Vec<u32>, Vec<u32>)> = hists
        .as_object()
        .into_iter()
        .flatten()
        .map(|(k, v)| {
            let get = |key: &str| -> Vec<u32> {
                v[key]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|x| x.as_u64().map(|x| x as u32))
                    .collect()
            };
            (k.clone(), get("proposals"), get("used"))
        })
        .collect();
    draw_fig9(&dir.join("fig9.png"), &series)?;
    eprintln!(
        "wrote {}, {} and their data",
        dir.join("fig6.png").display(),
        dir.join("fig9.png").display()
    );
    Ok(())
}

/// Figure 6: episodes covered and mean reward per policy, side by side.
fn draw_fig6(path: &Path, bars: &[(String, f64, f64)], budget: u64) -> Result<()> {
    crate::figure::save(path, 1200, 560, |root| {
        let root = root
            .titled(
                &format!("Global policy, {budget} proposals (paper's figure 6)"),
                ("sans-serif", 22),
            )
            .map_err(perr)?;
        let panels = root.split_evenly((1, 2));
        let n = bars.len().max(1);
        let names: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
        // Room for the longest policy name (about 7 px a character at this font size).
        let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as u32;
        let label_area = (longest * 7 + 24).clamp(120, 420);
        for (p, (area, (title, pick))) in panels
            .iter()
            .zip([
                ("episodes covered", 0usize),
                ("mean episode reward (covered episodes)", 1),
            ])
            .enumerate()
        {
            let val = |b: &(String, f64, f64)| if pick == 0 { b.1 } else { b.2 };
            let top = if p == 0 {
                bars.iter().map(val).fold(1.0f64, f64::max) * 1.15
            } else {
                1.1
            };
            // Horizontal bars: policy names on the y axis, first policy on top.
            let row = |k: usize| (n - 1 - k) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(label_area)
                .build_cartesian_2d(0f64..top, -0.5f64..(n as f64 - 0.5))
                .map_err(perr)?;
            let names = names.clone();
            chart
                .configure_mesh()
                .disable_y_mesh()
                // Few, short x labels: plotters' default (about ten, one decimal) runs them
                // together once the counts reach four digits ("800.01000.01200.0").
                .x_labels(5)
                .x_label_formatter(&|x| {
                    if pick == 0 {
                        format!("{x:.0}")
                    } else {
                        format!("{x:.1}")
                    }
                })
                .y_labels(n)
                .y_label_formatter(&|y| {
                    let r = y.round();
                    if (y - r).abs() < 1e-6 && r >= 0.0 && (r as usize) < names.len() {
                        names[names.len() - 1 - r as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(perr)?;
            for (k, b) in bars.iter().enumerate() {
                let colour = Palette99::pick(k).to_rgba();
                let y = row(k);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(0.0, y - 0.35), (val(b), y + 0.35)],
                        colour.filled(),
                    )))
                    .map_err(perr)?;
                let text = if pick == 0 {
                    format!("{}", val(b))
                } else {
                    format!("{:.3}", val(b))
                };
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (val(b) + top * 0.01, y + 0.15),
                        ("sans-serif", 14),
                    )))
                    .map_err(perr)?;
            }
        }
        Ok(())
    })
}

/// Figure 9: histograms of proposals and used proposals per episode, one series per policy.
fn draw_fig9(path: &Path, series: &[(String, Vec<u32>, Vec<u32>)]) -> Result<()> {
    crate::figure::save(path, 1200, 520, |root| {
        let episodes = series.first().map_or(0, |s| s.1.len());
        let root = root
            .titled(
                &format!("Per-episode counts over {episodes} episodes (paper's figure 9)"),
                ("sans-serif", 22),
            )
            .map_err(perr)?;
        let panels = root.split_evenly((1, 2));
        for (area, (title, pick)) in panels.iter().zip([
            ("proposals per episode", 0usize),
            ("used proposals per episode", 1),
        ]) {
            let data = |s: &(String, Vec<u32>, Vec<u32>)| -> Vec<u32> {
                if pick == 0 { s.1.clone() } else { s.2.clone() }
            };
            let max = series.iter().flat_map(&data).max().unwrap_or(1).max(1);
            let bins = 25u32;
            let width = max.div_ceil(bins).max(1);
            let counts: Vec<Vec<u32>> = series
                .iter()
                .map(|s| {
                    let mut c = vec![0u32; bins as usize + 1];
                    for v in data(s) {
                        c[(v / width).min(bins) as usize] += 1;
                    }
                    c
                })
                .collect();
            let top = counts.iter().flatten().copied().max().unwrap_or(1) as f64 * 1.1;
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(50)
                .build_cartesian_2d(0f64..((bins + 1) * width) as f64, 0f64..top.max(1.0))
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_desc(title)
                .y_desc("episodes")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(perr)?;
            let k = series.len().max(1) as f64;
            for (i, (s, c)) in series.iter().zip(&counts).enumerate() {
                let colour = Palette99::pick(i).to_rgba();
                // Side-by-side bars inside each bin so no series hides another.
                let bw = width as f64 / k;
                chart
                    .draw_series(
                        c.iter()
                            .enumerate()
                            .filter(|(_, n)| **n > 0)
                            .map(|(b, &n)| {
                                let x0 = b as f64 * width as f64 + i as f64 * bw;
                                Rectangle::new([(x0, 0.0), (x0 + bw, n as f64)], colour.filled())
                            }),
                    )
                    .map_err(perr)?
                    .label(s.0.as_str())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(perr)?;
        }
        Ok(())
    })
}
