//! Exploration throughput: nearest-frontier episodes on FourRooms, single thread, both replan
//! modes, plus the pieces of one decision. Each bench also checks its answer (every episode
//! covered), so a fast wrong explorer cannot pass for a fast one.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fnav_mapping::{EpisodeRunner, ExploreConfig, Frontiers, PosePlanner, Replan};
use std::hint::black_box;

fn episodes(c: &mut Criterion) {
    let mut g = c.benchmark_group("explore");
    g.throughput(Throughput::Elements(1));
    for replan in [Replan::OnChange, Replan::Commit] {
        let cfg = ExploreConfig {
            replan,
            record_curve: false,
            ..ExploreConfig::default()
        };
        let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", cfg).unwrap();
        let mut seed = 100000u64;
        g.bench_function(format!("nearest-frontier/{}/episode", replan.name()), |b| {
            b.iter(|| {
                let s = r.run(seed);
                assert!(s.covered, "seed {seed} not covered");
                seed = 100000 + (seed + 1 - 100000) % 1000;
                black_box(s.steps)
            })
        });
    }
    g.finish();
}

fn decision(c: &mut Criterion) {
    // The map after a few steps of seed 100000: one frontier update (search + clusters).
    let cfg = ExploreConfig {
        max_steps: 20,
        ..ExploreConfig::default()
    };
    let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", cfg).unwrap();
    r.run(100000);
    let map = r.executor().map().clone();
    let mut planner = PosePlanner::new();
    let mut fr = Frontiers::new();
    c.bench_function("decision/pose-search", |b| {
        b.iter(|| {
            planner.search(map.plan_grid(), map.agent());
            black_box(planner.visited())
        })
    });
    c.bench_function("decision/frontier-update", |b| {
        b.iter(|| {
            fr.update(&map, &mut planner);
            assert!(!fr.is_empty());
            black_box(fr.clusters().len())
        })
    });
}

criterion_group!(benches, episodes, decision);
criterion_main!(benches);
