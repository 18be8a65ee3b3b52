//! Prints the explorer table (every explorer, both replan modes) on a seed range:
//! `cargo run --release -p fnav-mapping --example explore_table -- 100000 200`.

use fnav_mapping::{EpisodeRunner, ExploreConfig, ExploreSummary, ExplorerKind, Replan};

fn main() -> fnav_mapping::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(100000);
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let env = args.get(3).map_or("MiniGrid-FourRooms-v0", |s| s.as_str());
    println!("| explorer | replan | covered | steps mean | median | p90 | subgoals |");
    println!("|---|---|---|---|---|---|---|");
    let mut variants = vec![];
    for kind in ExplorerKind::ALL {
        for replan in [Replan::Commit, Replan::OnChange] {
            if kind == ExplorerKind::Utility {
                for lambda in [0.1, 0.3, 1.0] {
                    variants.push((kind, replan, lambda));
                }
            } else if kind != ExplorerKind::RandomWalk || replan == Replan::OnChange {
                variants.push((kind, replan, 0.3));
            }
        }
    }
    for (kind, replan, lambda) in variants {
        let cfg = ExploreConfig {
            explorer: kind,
            replan,
            lambda,
            record_curve: false,
            ..ExploreConfig::default()
        };
        let mut r = EpisodeRunner::new(env, cfg)?;
        let t = std::time::Instant::now();
        let stats: Vec<_> = (seed..seed + n).map(|s| r.run(s)).collect();
        let dt = t.elapsed().as_secs_f64();
        let s = ExploreSummary::from_stats(&stats);
        let name = if kind == ExplorerKind::Utility {
            format!("utility (lambda {lambda})")
        } else {
            kind.name().to_string()
        };
        println!(
            "| {name} | {} | {} |  <!-- {:.0} episodes/s -->",
            replan.name(),
            s.table_cells(),
            n as f64 / dt
        );
    }
    Ok(())
}
