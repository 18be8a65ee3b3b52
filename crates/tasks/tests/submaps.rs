//! Submap source tests: tasks are valid and their optimal count matches a brute-force BFS over
//! poses; curriculum order; shards and on-the-fly generation give the same submaps.

use std::collections::VecDeque;

use fnav_mapping::PosePlanner;
use fnav_tasks::expert::{self, ExpertConfig};
use fnav_tasks::submap::{NavTask, Submap};
use fnav_tasks::submap_source::{SubmapConfig, SubmapSource};
use fnav_world::{Dir, Pos};

/// Brute force: BFS over (x, y, heading) with left, right, forward (unit costs) until any pose
/// on the goal cell.
fn brute_force(s: &Submap, t: &NavTask) -> Option<u32> {
    let side = s.side() as i32;
    let id = |p: Pos, d: Dir| ((p.x * side + p.y) * 4 + d as i32) as usize;
    let mut dist = vec![u32::MAX; (side * side * 4) as usize];
    let mut q = VecDeque::new();
    dist[id(t.start.pos, t.start.dir)] = 0;
    q.push_back((t.start.pos, t.start.dir));
    while let Some((p, d)) = q.pop_front() {
        let c = dist[id(p, d)];
        if p == t.goal {
            return Some(c);
        }
        let f = p + d.vec();
        let mut next = vec![(p, d.left()), (p, d.right())];
        if s.is_traversable(f) {
            next.push((f, d));
        }
        for (np, nd) in next {
            if dist[id(np, nd)] == u32::MAX {
                dist[id(np, nd)] = c + 1;
                q.push_back((np, nd));
            }
        }
    }
    None
}

fn expert(episodes: u64) -> ExpertConfig {
    ExpertConfig {
        episodes,
        seed: 200,
        shard_size: 3,
        ..ExpertConfig::default()
    }
}

#[test]
fn tasks_are_valid_and_optimal_matches_brute_force() {
    let src = SubmapSource::generate(&expert(4), SubmapConfig::default()).unwrap();
    assert!(src.len() > 20);
    let mut pl = PosePlanner::new();
    for i in 0..src.len() {
        let s = src.get(i);
        for rep in 0..3 {
            let t = src.task(i, rep, &mut pl);
            assert_eq!(t, src.task(i, rep, &mut pl), "seeded");
            for p in [t.start.pos, t.goal] {
                assert!(s.is_known(p) && s.is_traversable(p), "{p:?}");
            }
            assert_ne!(t.start.pos, t.goal);
            assert!(s.connected(t.start.pos, t.goal));
            assert_eq!(Some(t.optimal), brute_force(s, &t), "submap {i} task {rep}");
            assert_eq!(t.budget(), 2 * t.optimal + 10);
        }
    }
}

#[test]
fn curriculum_is_ordered_by_known_area_and_shards_match_generation() {
    let t = tempfile::tempdir().unwrap();
    let cfg = expert(5);
    expert::generate(&cfg, t.path(), false, &|_| {}).unwrap();
    let sc = SubmapConfig {
        decision_stride: 2,
        ..SubmapConfig::default()
    };
    let from_disk = SubmapSource::from_shards(t.path(), sc.clone()).unwrap();
    let on_the_fly = SubmapSource::generate(&cfg, sc.clone()).unwrap();
    assert_eq!(from_disk.submaps(), on_the_fly.submaps());
    let sizes: Vec<u32> = from_disk
        .submaps()
        .iter()
        .map(|s| s.known_cells())
        .collect();
    assert!(sizes.windows(2).all(|w| w[0] <= w[1]), "{sizes:?}");
    assert!(sizes[0] < *sizes.last().unwrap());
    let finals = from_disk
        .submaps()
        .iter()
        .filter(|s| s.origin().decision.is_none())
        .count();
    assert_eq!(finals, 5);
    assert!(
        from_disk
            .submaps()
            .iter()
            .all(|s| s.origin().decision.is_none_or(|k| k % 2 == 0))
    );
    // Size ranges select contiguous stages.
    let mid = sizes[sizes.len() / 2];
    let r = from_disk.size_range(0, mid);
    assert!(r.end > 0 && sizes[..r.end].iter().all(|&k| k <= mid));
    // A cap keeps the first submaps in seed order.
    let capped = SubmapSource::from_shards(
        t.path(),
        SubmapConfig {
            max_submaps: 3,
            ..sc
        },
    )
    .unwrap();
    assert_eq!(capped.len(), 3);
    assert!(capped.submaps().iter().all(|s| s.origin().seed == 200));
}
