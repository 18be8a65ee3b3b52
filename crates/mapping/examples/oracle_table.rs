//! Nearest-frontier against the full-knowledge oracle, both replan modes, on a seed range of
//! each env: `cargo run --release -p fnav-mapping --example oracle_table -- 100000 1000 [ENV...]`
//! (default envs: FourRooms, Floorplan 32x32 and 64x64, Maze 31x31). Prints a markdown table.

use fnav_mapping::{EpisodeRunner, ExploreConfig, ExploreSummary, ExplorerKind, Replan};

fn main() -> fnav_mapping::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100000);
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut envs: Vec<&str> = args[3.min(args.len())..]
        .iter()
        .map(|s| s.as_str())
        .collect();
    if envs.is_empty() {
        envs = vec![
            "MiniGrid-FourRooms-v0",
            "FrontierNav-Floorplan-32x32-v0",
            "FrontierNav-Floorplan-64x64-v0",
            "FrontierNav-Maze-31x31-v0",
        ];
    }
    println!(
        "| env | replan | explorer | covered | steps mean | median | p90 | sub-goals | ms/episode | NF/oracle (mean) | NF/oracle (per-episode mean) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for env in envs {
        for replan in [Replan::Commit, Replan::OnChange] {
            let mut rows = vec![];
            for kind in [ExplorerKind::NearestFrontier, ExplorerKind::Oracle] {
                let cfg = ExploreConfig {
                    explorer: kind,
                    replan,
                    record_curve: false,
                    max_steps: 100_000,
                    ..ExploreConfig::default()
                };
                let mut r = EpisodeRunner::new(env, cfg)?;
                let t = std::time::Instant::now();
                let stats: Vec<_> = (seed..seed + n).map(|s| r.run(s)).collect();
                let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
                rows.push((kind, ExploreSummary::from_stats(&stats), stats, ms));
            }
            let nf = &rows[0];
            let or = &rows[1];
            let ratio = nf.1.steps_mean / or.1.steps_mean;
            let per: Vec<f64> =
                nf.2.iter()
                    .zip(&or.2)
                    .filter(|(a, b)| a.covered && b.covered && b.steps > 0)
                    .map(|(a, b)| a.steps as f64 / b.steps as f64)
                    .collect();
            let per_mean = per.iter().sum::<f64>() / per.len().max(1) as f64;
            for (kind, s, _, ms) in &rows {
                let is_oracle = *kind == ExplorerKind::Oracle;
                println!(
                    "| {env} | {} | {} | {} | {:.3} | {} | {} |",
                    replan.name(),
                    kind.name(),
                    s.table_cells(),
                    ms,
                    if is_oracle {
                        format!("{ratio:.3}")
                    } else {
                        String::new()
                    },
                    if is_oracle {
                        format!("{per_mean:.3}")
                    } else {
                        String::new()
                    },
                );
            }
        }
    }
    Ok(())
}
