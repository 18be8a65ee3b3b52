//! The learned-frontier decision: the shipped policy's logits through burn (the network's own
//! forward at batch 1) against the hand-written acting kernel (`FrontierInference`), on the
//! maps of real FourRooms decisions in episode order (so the kernel's reuse between calls is
//! what an explorer gets), plus whole learned-frontier episodes. Each bench checks that the two
//! agree on every decision's best candidate before it times anything.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fnav_agents::kernels::params_of;
use fnav_infer::FrontierInference;
use fnav_learning::burn::tensor::{Tensor, TensorData};
use fnav_learning::nets::FrontierPolicy;
use fnav_mapping::{EpisodeRunner, ExploreConfig, Frontiers, PosePlanner};
use fnav_tasks::frontier_task::{
    CAND_FEATURES, MAP_CHANNELS, RowWriter, UNSEEN_PLANES, write_candidates, write_map_planes,
};

/// Map planes and candidate rows of every decision of nearest-frontier episodes from seed
/// 100000 (a stand-in for the learned explorer's own maps).
fn decisions(k: usize) -> Vec<(usize, Vec<f32>, Vec<f32>)> {
    let mut out = Vec::new();
    let mut planner = PosePlanner::new();
    let mut fr = Frontiers::new();
    let mut rows = RowWriter::default();
    for seed in 100_000..100_010 {
        for steps in (4..80).step_by(4) {
            let cfg = ExploreConfig {
                max_steps: steps,
                ..ExploreConfig::default()
            };
            let mut r = EpisodeRunner::new("MiniGrid-FourRooms-v0", cfg).unwrap();
            r.run(seed);
            let map = r.executor().map();
            fr.update(map, &mut planner);
            let (mut feats, mut mask, mut index) =
                (vec![0.0; k * CAND_FEATURES], vec![false; k], Vec::new());
            if write_candidates(map, &fr, k, &mut feats, &mut mask, &mut index, &mut rows) == 0 {
                continue;
            }
            let s = map.side();
            let mut planes = vec![0.0; MAP_CHANNELS * s * s];
            write_map_planes(map, &mut planes);
            out.push((s, planes, feats));
        }
    }
    out
}

fn argmax(v: &[f32]) -> usize {
    (0..v.len()).fold(0, |b, j| if v[j] > v[b] { j } else { b })
}

fn logits(c: &mut Criterion) {
    let root =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/frontier_policy.safetensors");
    let dev = fnav_learning::default_device();
    let net = FrontierPolicy::load(&root, &dev).unwrap();
    let k = net.config().max_candidates;
    let states = decisions(k);
    let burn = |s: usize, planes: &[f32], feats: &[f32]| -> Vec<f32> {
        let map = Tensor::<4>::from_data(
            TensorData::new(planes.to_vec(), [1, MAP_CHANNELS, s, s]),
            &dev,
        );
        let rows =
            Tensor::<3>::from_data(TensorData::new(feats.to_vec(), [1, k, CAND_FEATURES]), &dev);
        net.logits_any(map, rows)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap()
    };
    let mut kernel = FrontierInference::from_params(&params_of(&net), &[], &UNSEEN_PLANES).unwrap();
    let mut out = Vec::new();
    for (s, planes, feats) in &states {
        kernel.logits(planes, *s, feats, &mut out);
        assert_eq!(
            argmax(&out),
            argmax(&burn(*s, planes, feats)),
            "the two disagree"
        );
    }
    let mut g = c.benchmark_group("frontier-logits");
    g.throughput(Throughput::Elements(states.len() as u64));
    g.bench_function("burn", |b| {
        b.iter(|| {
            for (s, planes, feats) in &states {
                black_box(burn(*s, planes, feats));
            }
        })
    });
    g.bench_function("kernel", |b| {
        b.iter(|| {
            for (s, planes, feats) in &states {
                kernel.logits(planes, *s, feats, &mut out);
                black_box(&out);
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("learned-frontier");
    g.throughput(Throughput::Elements(1));
    let mut r = EpisodeRunner::with_explorer(
        fnav_world::make("MiniGrid-FourRooms-v0").unwrap(),
        ExploreConfig::default(),
        Box::new(fnav_agents::frontier::learned::load_learned_frontier(&root, &dev).unwrap()),
    )
    .unwrap();
    let mut seed = 100_000u64;
    g.bench_function("episode", |b| {
        b.iter(|| {
            let s = r.run(seed);
            assert!(s.covered, "seed {seed} not covered");
            seed = 100_000 + (seed + 1 - 100_000) % 1000;
            black_box(s.steps)
        })
    });
    g.finish();
}

criterion_group!(benches, logits);
criterion_main!(benches);
