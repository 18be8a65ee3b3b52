//! The frontier-selection task against its oracles: the episode runner with nearest-frontier
//! (always picking candidate 0 must reproduce it step for step), the expert shards (the
//! imitation set must hold exactly the live observations and the expert's choices), and brute
//! force for the candidate order and truncation.

use std::path::Path;

use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeRunner, EpisodeStats, ExploreConfig, ExplorerKind,
    Replan,
};
use fnav_tasks::expert::{self, ExpertConfig};
use fnav_tasks::frontier_task::{
    CAND_FEATURES, FrontierTask, FrontierTaskConfig, ImitationSet, RowLayout,
};
use fnav_tasks::npz::NpzReader;
use fnav_world::Pos;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ENV: &str = "MiniGrid-FourRooms-v0";

#[derive(Default)]
struct Decisions(Vec<(u32, Pos)>);

impl EpisodeObserver for Decisions {
    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        self.0.push((rec.step, rec.target));
    }
}

fn task(replan: Replan, max_candidates: usize) -> FrontierTask {
    task_with(replan, max_candidates, RowLayout::default())
}

fn task_with(replan: Replan, max_candidates: usize, rows: RowLayout) -> FrontierTask {
    FrontierTask::new(FrontierTaskConfig {
        replan,
        max_candidates,
        tour_features: rows.tour,
        candidate_view: rows.view,
        coarse_view: rows.coarse,
        ..FrontierTaskConfig::default()
    })
    .unwrap()
}

fn obs_buffers(t: &FrontierTask) -> (Vec<f32>, Vec<bool>) {
    let l = t.layout();
    (vec![0.0; l.obs_dim()], vec![false; l.max_candidates])
}

#[test]
fn picking_candidate_zero_is_nearest_frontier_step_for_step() {
    for replan in [Replan::OnChange, Replan::Commit] {
        let cfg = ExploreConfig {
            explorer: ExplorerKind::NearestFrontier,
            replan,
            record_curve: false,
            ..ExploreConfig::default()
        };
        let mut runner = EpisodeRunner::new(ENV, cfg).unwrap();
        let mut t = task(replan, 32);
        let mut stats = EpisodeStats::default();
        let mut total_steps = 0u64;
        for seed in 100000..100050 {
            let mut seen = Decisions::default();
            runner.run_with(seed, &mut stats, &mut seen);
            t.reset(seed);
            let mut mine = Vec::new();
            let mut rewards = 0.0f64;
            while !t.done() {
                let c = t.frontiers().clusters()[t.cluster_index()[0]];
                mine.push((t.steps(), c.target.unwrap()));
                let s = t.step(0).unwrap();
                rewards += s.reward as f64;
                assert_eq!(s.covered, t.covered());
            }
            let what = format!("{replan:?} seed {seed}");
            assert_eq!(mine, seen.0, "{what}: decisions (step, target)");
            assert_eq!(t.steps(), stats.steps, "{what}");
            assert_eq!(t.decisions(), stats.decisions, "{what}");
            assert_eq!(t.covered(), stats.covered, "{what}");
            assert_eq!(t.stuck(), stats.stuck, "{what}");
            assert_eq!(t.executor().coverage().fraction(), stats.coverage, "{what}");
            assert_eq!(
                t.executor().map().cells(),
                runner.executor().map().cells(),
                "{what}: final map"
            );
            assert!(
                (rewards + stats.steps as f64 / 100.0).abs() < 1e-3,
                "{what}"
            );
            total_steps += stats.steps as u64;
        }
        assert!(total_steps > 50 * 50, "episodes are not trivial");
    }
}

/// The brute-force candidate list: reachable clusters sorted by nearest-frontier's key.
fn brute_candidates(t: &FrontierTask) -> Vec<usize> {
    let cl = t.frontiers().clusters();
    let mut v: Vec<usize> = (0..cl.len())
        .filter(|&k| cl[k].target.is_some() && cl[k].reach.is_some())
        .collect();
    v.sort_by_key(|&k| {
        let t = cl[k].target.unwrap();
        (cl[k].reach_cost, (t.x, t.y))
    });
    v
}

#[test]
fn candidates_are_cheapest_first_truncated_and_padding_is_zero_and_masked() {
    let mut full = task(Replan::Commit, 32);
    let mut small = task(Replan::Commit, 2);
    let (mut obs, mut mask) = obs_buffers(&full);
    let (mut obs2, mut mask2) = obs_buffers(&small);
    let map_len = full.layout().map_len();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut truncated, mut padded) = (0, 0);
    for seed in 100000..100010 {
        full.reset(seed);
        small.reset(seed);
        while !full.done() {
            let n = full.write_obs(&mut obs, &mut mask);
            let n2 = small.write_obs(&mut obs2, &mut mask2);
            let brute = brute_candidates(&full);
            assert_eq!(full.cluster_index(), &brute[..]);
            assert_eq!(n, brute.len());
            assert_eq!(small.cluster_index(), &brute[..brute.len().min(2)]);
            assert_eq!(n2, brute.len().min(2));
            truncated += (brute.len() > 2) as u32;
            padded += (n < 32) as u32;
            for k in 0..32 {
                let row = &obs[map_len + k * CAND_FEATURES..map_len + (k + 1) * CAND_FEATURES];
                assert_eq!(mask[k], k < n);
                if k < n {
                    assert_eq!(row[0], 1.0);
                    assert_eq!(row[1], (k == 0) as u32 as f32);
                    let c = full.frontiers().clusters()[brute[k]];
                    assert_eq!(row[3], c.reach_cost as f32 / 32.0);
                    assert_eq!(row[9], c.size as f32 / 16.0);
                } else {
                    assert!(row.iter().all(|&v| v == 0.0), "row {k} of {n}");
                }
            }
            // The kept rows are the same features as the full list's first rows.
            assert_eq!(
                &obs2[map_len..map_len + n2 * CAND_FEATURES],
                &obs[map_len..map_len + n2 * CAND_FEATURES]
            );
            assert!(
                obs2[map_len + n2 * CAND_FEATURES..]
                    .iter()
                    .all(|&v| v == 0.0)
            );
            assert_eq!(&mask2[..], &mask[..2]);
            // Same pick in both (a prefix index), so they stay in lockstep.
            let k = rng.random_range(0..n2);
            let a = full.step(k).unwrap();
            let b = small.step(k).unwrap();
            assert_eq!(a, b);
        }
        assert!(small.done());
    }
    assert!(truncated > 10 && padded > 10, "{truncated} {padded}");
}

#[test]
fn step_out_of_range_or_after_the_end_is_an_error() {
    let mut t = task(Replan::Commit, 32);
    t.reset(100003);
    let (mut obs, mut mask) = obs_buffers(&t);
    let n = t.write_obs(&mut obs, &mut mask);
    assert!(n >= 1);
    let before = (t.steps(), t.decisions(), obs.clone());
    let e = t.step(n).unwrap_err().to_string();
    assert!(e.contains("does not exist"), "{e}");
    assert!(t.step(32).is_err() && t.step(usize::MAX).is_err());
    t.write_obs(&mut obs, &mut mask);
    assert_eq!((t.steps(), t.decisions(), obs.clone()), before, "unchanged");
    while !t.done() {
        t.step(0).unwrap();
    }
    assert_eq!(t.write_obs(&mut obs, &mut mask), 0);
    assert!(mask.iter().all(|&m| !m));
    assert!(t.step(0).is_err());
}

/// Runs an episode with seeded random picks, hashing every observation and step.
fn trajectory(t: &mut FrontierTask, seed: u64, pick_seed: u64) -> (u64, u32) {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let (mut obs, mut mask) = obs_buffers(t);
    let mut rng = ChaCha8Rng::seed_from_u64(pick_seed);
    t.reset(seed);
    while !t.done() {
        let n = t.write_obs(&mut obs, &mut mask);
        obs.iter().for_each(|v| v.to_bits().hash(&mut h));
        mask.hash(&mut h);
        let s = t.step(rng.random_range(0..n)).unwrap();
        (s.steps, s.reward.to_bits(), s.covered, s.truncated).hash(&mut h);
    }
    (h.finish(), t.steps())
}

#[test]
fn same_seed_same_trajectory_other_seed_another() {
    let mut a = task(Replan::OnChange, 32);
    let mut b = task(Replan::OnChange, 32);
    let x = trajectory(&mut a, 100020, 1);
    // `b` first runs another episode: reuse of buffers must not matter.
    trajectory(&mut b, 100021, 5);
    assert_eq!(trajectory(&mut b, 100020, 1), x);
    assert_ne!(trajectory(&mut b, 100021, 1).0, x.0);
    assert_ne!(trajectory(&mut b, 100020, 2).0, x.0);
}

fn generate(dir: &Path, explorer: ExplorerKind, episodes: u64) -> ExpertConfig {
    let cfg = ExpertConfig {
        episodes,
        seed: 300,
        shard_size: 3,
        explore: ExploreConfig {
            explorer,
            record_curve: false,
            ..ExploreConfig::default()
        },
        ..ExpertConfig::default()
    };
    expert::generate(&cfg, dir, false, &|_| {}).unwrap();
    cfg
}

/// Every decision's chosen target, read straight from the shards.
fn shard_targets(dir: &Path) -> Vec<Pos> {
    let m = fnav_tasks::Manifest::read(dir).unwrap();
    let mut out = Vec::new();
    for s in &m.shards {
        let mut r = NpzReader::open(&dir.join(&s.file)).unwrap();
        let t = r.read::<i16>("target").unwrap().data;
        out.extend(t.chunks(2).map(|c| Pos::new(c[0] as i32, c[1] as i32)));
    }
    out
}

#[test]
fn imitation_set_holds_the_live_observations_and_the_expert_choices() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("expert");
    let cfg = generate(&dir, ExplorerKind::NearestFrontier, 7);
    let targets = shard_targets(&dir);
    // Every row layout (16, 20, 258, 262, 500 and 504 a row): the set's rows come from the shards'
    // snapshots, the live ones from the task, through one writer.
    for (max_candidates, rows) in RowLayout::ALL.into_iter().flat_map(|l| [(32, l), (3, l)]) {
        let set = ImitationSet::load(&dir, max_candidates, None, rows).unwrap();
        assert_eq!(set.len, targets.len());
        assert_eq!(set.dropped(), 0);
        let mut t = task_with(Replan::OnChange, max_candidates, rows);
        assert_eq!(set.layout, t.layout());
        let (mut live, mut live_mask) = obs_buffers(&t);
        let (mut obs, mut mask) = obs_buffers(&t);
        let mut i = 0;
        for seed in cfg.seed..cfg.seed + cfg.episodes {
            t.reset(seed);
            while !t.done() {
                let n = t.write_obs(&mut live, &mut live_mask);
                set.write_obs(i, &mut obs, &mut mask);
                assert_eq!(set.episode(i), seed);
                assert_eq!(set.count(i), n);
                assert!(
                    obs.iter()
                        .zip(&live)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "decision {i} (seed {seed}): observation differs"
                );
                assert_eq!(mask, live_mask, "decision {i}");
                // The label's cluster holds the target the expert recorded.
                let k = set.label(i) as usize;
                let c = t.frontiers().clusters()[t.cluster_index()[k]];
                assert_eq!(c.target, Some(targets[i]), "decision {i}");
                t.step(k).unwrap();
                i += 1;
            }
        }
        assert_eq!(i, set.len);
        let cut = ImitationSet::load(&dir, max_candidates, Some(5), rows).unwrap();
        assert_eq!(cut.len, 5);
        cut.write_obs(4, &mut obs, &mut mask);
        set.write_obs(4, &mut live, &mut live_mask);
        assert_eq!(obs, live);
    }
}

/// `RowLayout::is_prefix_of` against what the tasks write: on the same states (lockstep
/// episodes, a varied pick), layout `a`'s rows are the first `a.width()` values of layout
/// `b`'s at every decision exactly when `a.is_prefix_of(b)`.
#[test]
fn row_prefixes_are_what_the_tasks_write() {
    let mut prefixes = 0;
    for a in RowLayout::ALL {
        for b in RowLayout::ALL {
            let (mut ta, mut tb) = (
                task_with(Replan::OnChange, 8, a),
                task_with(Replan::OnChange, 8, b),
            );
            let ((mut oa, mut ma), (mut ob, mut mb)) = (obs_buffers(&ta), obs_buffers(&tb));
            let (la, lb) = (ta.layout(), tb.layout());
            // A wider layout is never a prefix (nothing to compare).
            let mut always = la.cand_features <= lb.cand_features;
            let seeds: &[u64] = if always { &[100000, 100001] } else { &[] };
            for &seed in seeds {
                ta.reset(seed);
                tb.reset(seed);
                let mut pick = 0;
                while !ta.done() {
                    let n = ta.write_obs(&mut oa, &mut ma);
                    assert_eq!(tb.write_obs(&mut ob, &mut mb), n);
                    always &= (0..n).all(|k| {
                        let ra = &oa[la.map_len() + k * la.cand_features..][..la.cand_features];
                        let rb = &ob[lb.map_len() + k * lb.cand_features..][..la.cand_features];
                        ra == rb
                    });
                    pick += 1;
                    ta.step(pick % n).unwrap();
                    tb.step(pick % n).unwrap();
                }
            }
            assert_eq!(a.is_prefix_of(b), always, "{a:?} in {b:?}");
            prefixes += always as usize;
        }
    }
    // Each layout in itself, the 16 features in the five others, the tour features in the
    // two wider ones with them, the view in the coarse one, the tour and view in the widest.
    assert_eq!(prefixes, 6 + 5 + 2 + 1 + 1);
}

#[test]
fn imitation_of_another_expert_drops_choices_beyond_the_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("random");
    generate(&dir, ExplorerKind::RandomFrontier, 4);
    let targets = shard_targets(&dir);
    let all = ImitationSet::load(&dir, 64, None, RowLayout::default()).unwrap();
    assert_eq!((all.len, all.dropped()), (targets.len(), 0));
    assert!(
        (0..all.len).any(|i| all.label(i) > 0),
        "random picks are not all the nearest"
    );
    let one = ImitationSet::load(&dir, 1, None, RowLayout::default()).unwrap();
    assert!(one.dropped() > 0);
    assert_eq!(one.len + one.dropped(), targets.len());
    assert!((0..one.len).all(|i| one.label(i) == 0 && one.count(i) == 1));
}

#[test]
fn bad_directories_give_errors_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let e = ImitationSet::load(tmp.path(), 32, None, RowLayout::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("manifest.json"), "{e}");
    let dir = tmp.path().join("d");
    generate(&dir, ExplorerKind::NearestFrontier, 2);
    assert!(ImitationSet::load(&dir, 0, None, RowLayout::default()).is_err());
    // A manifest whose canvas side disagrees with its world size.
    let mpath = dir.join("manifest.json");
    let text = std::fs::read_to_string(&mpath).unwrap();
    std::fs::write(
        &mpath,
        text.replace("\"canvas_side\": 40", "\"canvas_side\": 30"),
    )
    .unwrap();
    let e = ImitationSet::load(&dir, 32, None, RowLayout::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("manifest.json") && e.contains("canvas_side 30"),
        "{e}"
    );
    // A manifest, consistent in itself, whose canvas side disagrees with the shards.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["world_size"] = serde_json::json!([14, 14]);
    v["canvas_side"] = serde_json::json!(30);
    std::fs::write(&mpath, v.to_string()).unwrap();
    let e = ImitationSet::load(&dir, 32, None, RowLayout::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard-00000.npz") && e.contains("cells"), "{e}");
    std::fs::write(&mpath, &text).unwrap();
    // A truncated shard.
    let shard = dir.join("shard-00000.npz");
    let bytes = std::fs::read(&shard).unwrap();
    std::fs::write(&shard, &bytes[..bytes.len() / 2]).unwrap();
    let e = ImitationSet::load(&dir, 32, None, RowLayout::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard-00000.npz"), "{e}");
    // A missing shard.
    std::fs::remove_file(&shard).unwrap();
    let e = ImitationSet::load(&dir, 32, None, RowLayout::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard-00000.npz"), "{e}");
}
