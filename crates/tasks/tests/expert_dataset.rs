//! Whole-dataset tests: determinism (also across thread counts), manifest counts against the
//! data, and the schema against what the shards hold.

use std::path::Path;

use fnav_tasks::expert::{self, ExpertConfig, Manifest, SCHEMA};
use fnav_tasks::npz::NpzReader;

fn config(episodes: u64, shard_size: u64) -> ExpertConfig {
    ExpertConfig {
        episodes,
        shard_size,
        seed: 100,
        ..ExpertConfig::default()
    }
}

fn generate_with(threads: usize, cfg: &ExpertConfig, dir: &Path) -> expert::ExpertSummary {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| expert::generate(cfg, dir, false, &|_| {}))
        .unwrap()
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn same_seed_same_bytes_for_any_thread_count_and_another_seed_differs() {
    let t = tempfile::tempdir().unwrap();
    let cfg = config(12, 5);
    let a = t.path().join("a");
    let b = t.path().join("b");
    let c = t.path().join("c");
    let sa = generate_with(1, &cfg, &a);
    let sb = generate_with(3, &cfg, &b);
    assert_eq!(sa, sb);
    let fa = files(&a);
    assert_eq!(
        fa.iter().map(|f| f.0.as_str()).collect::<Vec<_>>(),
        [
            "manifest.json",
            "shard-00000.npz",
            "shard-00001.npz",
            "shard-00002.npz"
        ],
        "no temp files are left"
    );
    assert_eq!(fa, files(&b), "byte-identical with 1 and 3 threads");
    let other = ExpertConfig { seed: 101, ..cfg };
    generate_with(2, &other, &c);
    assert_ne!(
        files(&c)[1].1,
        fa[1].1,
        "a different seed gives different data"
    );
}

#[test]
fn manifest_counts_and_schema_match_the_shards() {
    let t = tempfile::tempdir().unwrap();
    let cfg = config(7, 4);
    let summary = generate_with(2, &cfg, t.path());
    let m = Manifest::read(t.path()).unwrap();
    assert_eq!(m.config, cfg);
    assert_eq!(m.canvas_side, 40);
    assert_eq!((m.seeds.first, m.seeds.count), (100, 7));
    assert_eq!(m.counts, summary.counts);
    assert_eq!(m.counts.shards, 2);
    assert_eq!(m.schema.len(), SCHEMA.len());
    let c = m.canvas_side;
    let (mut episodes, mut decisions, mut steps, mut clusters, mut covered) = (0, 0, 0, 0, 0);
    let mut bytes = 0;
    for (k, s) in m.shards.iter().enumerate() {
        let path = t.path().join(&s.file);
        bytes += std::fs::metadata(&path).unwrap().len();
        let mut r = NpzReader::open(&path).unwrap();
        let names = r.names();
        assert_eq!(
            names,
            SCHEMA.iter().map(|s| s.0.to_string()).collect::<Vec<_>>()
        );
        let seeds = r.read::<u64>("episode_seed").unwrap().data;
        assert_eq!(seeds[0], 100 + 4 * k as u64, "seed order");
        assert_eq!(s.first_seed, seeds[0]);
        let (e, d, kk, t_) = (
            seeds.len(),
            s.decisions as usize,
            s.clusters as usize,
            s.steps as usize,
        );
        assert_eq!(e as u64, s.episodes);
        // Every array's dtype and shape follow the schema.
        for (name, dtype, shape, _) in SCHEMA {
            let h = r.header(name).unwrap();
            assert_eq!(h.descr, *dtype, "{name}");
            let want: Vec<usize> = shape
                .iter()
                .map(|&s| match s {
                    "E" => e,
                    "E+1" => e + 1,
                    "D" => d,
                    "D+1" => d + 1,
                    "K" => kk,
                    "T" => t_,
                    "C" => c,
                    n => n.parse().unwrap(),
                })
                .collect();
            assert_eq!(h.shape, want, "{name}");
        }
        let dec_off = r.read::<i64>("episode_decision_offset").unwrap().data;
        let step_off = r.read::<i64>("episode_step_offset").unwrap().data;
        let ep_steps = r.read::<i32>("episode_steps").unwrap().data;
        assert_eq!(*dec_off.last().unwrap() as usize, d);
        assert_eq!(*step_off.last().unwrap() as usize, t_);
        for i in 0..e {
            assert_eq!(step_off[i + 1] - step_off[i], ep_steps[i] as i64);
        }
        let cl_off = r.read::<i64>("cluster_offset").unwrap().data;
        assert_eq!(*cl_off.last().unwrap() as usize, kk);
        let chosen = r.read::<i32>("chosen").unwrap().data;
        let target = r.read::<i16>("target").unwrap().data;
        let ctarget = r.read::<i16>("cluster_target").unwrap().data;
        for i in 0..d {
            let row = (cl_off[i] + chosen[i] as i64) as usize;
            assert!(row < cl_off[i + 1] as usize);
            assert_eq!(&ctarget[row * 2..row * 2 + 2], &target[i * 2..i * 2 + 2]);
        }
        let step_dec = r.read::<i32>("step_decision").unwrap().data;
        let dec_ep = r.read::<i32>("decision_episode").unwrap().data;
        for i in 0..e {
            for tt in step_off[i] as usize..step_off[i + 1] as usize {
                assert_eq!(dec_ep[step_dec[tt] as usize] as usize, i);
            }
        }
        let mask = r.read::<u8>("mask").unwrap();
        let known = r.read::<i32>("known_cells").unwrap().data;
        for i in 0..d {
            assert_eq!(mask.row(i).iter().map(|&b| b as i32).sum::<i32>(), known[i]);
        }
        covered += r
            .read::<u8>("episode_covered")
            .unwrap()
            .data
            .iter()
            .map(|&b| b as u64)
            .sum::<u64>();
        episodes += e as u64;
        decisions += d as u64;
        steps += t_ as u64;
        clusters += kk as u64;
        assert_eq!(s.bytes, std::fs::metadata(&path).unwrap().len());
    }
    assert_eq!(m.counts.episodes, episodes);
    assert_eq!(m.counts.decisions, decisions);
    assert_eq!(m.counts.steps, steps);
    assert_eq!(m.counts.clusters, clusters);
    assert_eq!(m.counts.covered, covered);
    assert_eq!(covered, 7, "nearest-frontier covers FourRooms");
    let manifest_len = std::fs::metadata(t.path().join("manifest.json"))
        .unwrap()
        .len();
    assert_eq!(summary.bytes, bytes + manifest_len);
}

#[test]
fn existing_dataset_needs_overwrite() {
    let t = tempfile::tempdir().unwrap();
    let cfg = config(2, 10);
    generate_with(1, &cfg, t.path());
    assert!(expert::generate(&cfg, t.path(), false, &|_| {}).is_err());
    let s = expert::generate(&cfg, t.path(), true, &|_| {}).unwrap();
    assert_eq!(s.counts.episodes, 2);
}
