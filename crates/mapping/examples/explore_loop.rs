//! Runs nearest-frontier episodes in a loop (for profilers):
//! `cargo run --release -p fnav-mapping --example explore_loop -- 5000 on-change`.

use fnav_mapping::{EpisodeRunner, ExploreConfig, Replan};

fn main() -> fnav_mapping::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5000);
    let replan = match args.get(2).map(String::as_str) {
        Some("commit") => Replan::Commit,
        _ => Replan::OnChange,
    };
    let cfg = ExploreConfig {
        replan,
        record_curve: false,
        ..ExploreConfig::default()
    };
    let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", cfg)?;
    let t = std::time::Instant::now();
    let mut steps = 0u64;
    let mut covered = 0;
    for s in 0..n {
        let st = r.run(100000 + s % 1000);
        steps += st.steps as u64;
        covered += st.covered as u64;
    }
    let dt = t.elapsed().as_secs_f64();
    println!(
        "{n} episodes, {covered} covered, {:.1} steps/episode, {:.0} episodes/s, {:.2} us/step",
        steps as f64 / n as f64,
        n as f64 / dt,
        dt * 1e6 / steps as f64
    );
    Ok(())
}
