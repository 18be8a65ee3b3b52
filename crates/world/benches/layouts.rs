//! Criterion benches for the procedural families: one `generate` (seeding included) per
//! iteration, at the sizes the registry documents up to 512x512. Each checks its answer after
//! timing: the last layout's free cells are one component and the agent starts on one.

use std::collections::VecDeque;

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use fnav_world::np_rng::NpRandom;
use fnav_world::{Grid, Object, Pos, make};

/// Number of 4-connected components of the non-wall cells (closed doors passable).
fn free_components(g: &Grid) -> usize {
    let (w, h) = (g.width(), g.height());
    let free = |i: usize| g.cells()[i].object != Object::Wall;
    let mut seen = vec![false; w * h];
    let mut queue = VecDeque::new();
    let mut n = 0;
    for s in 0..w * h {
        if seen[s] || !free(s) {
            continue;
        }
        n += 1;
        seen[s] = true;
        queue.push_back(s);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % w, i / w);
            for j in [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ]
            .into_iter()
            .flatten()
            {
                if !seen[j] && free(j) {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
    }
    n
}

fn bench_generate(c: &mut Criterion) {
    let mut group = c.benchmark_group("generate");
    for id in [
        "FrontierNav-Floorplan-64x64-v0",
        "FrontierNav-Floorplan-128x128-v0",
        "FrontierNav-Floorplan-512x512-v0",
        "FrontierNav-Maze-63x63-v0",
        "FrontierNav-Maze-511x511-v0",
        "FrontierNav-BraidMaze-511x511-v0",
        "FrontierNav-MultiRoom-N8-S10-v0",
        "FrontierNav-MultiRoom-N32-S10-v0",
    ] {
        let layout = make(id).unwrap();
        let (w, h) = layout.size();
        let mut grid = Grid::new(w, h).unwrap();
        let mut seed = 100_000u64;
        let mut pose = (Pos::new(0, 0), fnav_world::Dir::Right);
        group.bench_function(BenchmarkId::from_parameter(id), |b| {
            b.iter(|| {
                seed += 1;
                pose = layout.generate(&mut NpRandom::from_seed(black_box(seed)), &mut grid);
            })
        });
        assert_eq!(free_components(&grid), 1, "{id} seed {seed}");
        assert!(grid.get(pose.0).can_overlap(), "{id} seed {seed}");
    }
    group.finish();
}

criterion_group!(benches, bench_generate);
criterion_main!(benches);
