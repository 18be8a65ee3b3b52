//! The hand-written acting kernels (`fnav-infer`) against the burn networks they stand for:
//! random weights of several shapes, the logits at every call (and the LSTM state over whole
//! sequences) agree to float rounding; the kernels' shortcuts (background skipping, reuse
//! between calls) are exact, bit for bit; and the learned-frontier explorer built on the kernel
//! picks reachable clusters. `scripts/explore_ab.sh` compares whole explore runs against the
//! burn forward (identical JSON on six families).

use fnav_agents::frontier::LearnedFrontier;
use fnav_agents::frontier::learned::scorer;
use fnav_agents::kernels::{conv_lstm_kernel, params_of};
use fnav_infer::{Changes, FrontierInference, MASKED_LOGIT};
use fnav_learning::burn::tensor::{Tensor, TensorData};
use fnav_learning::nets::{ConvLstmPolicyConfig, FrontierPolicy, FrontierPolicyConfig};
use fnav_learning::policy::{DistParams, Policy};
use fnav_mapping::{EpisodeRunner, ExploreConfig, Frontiers, Replan};
use fnav_world::make;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The constants the burn-free crate repeats are the learning crate's.
#[test]
fn the_kernels_constants_are_the_networks() {
    assert_eq!(
        fnav_infer::MASKED_LOGIT,
        fnav_learning::distributions::MASKED_LOGIT
    );
    assert_eq!(
        fnav_infer::FRONTIER_FORMAT,
        fnav_learning::nets::frontier_net::FORMAT
    );
    assert_eq!(
        fnav_infer::CHECKPOINT_FORMAT,
        fnav_learning::checkpoint::FORMAT
    );
}

/// The shipped policy loaded without burn (`FrontierInference::load`, the Python package's
/// path) scores like the one loaded through burn.
#[test]
fn the_burn_free_loader_reads_the_shipped_policy() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/frontier_policy.safetensors");
    let dev = fnav_learning::default_device();
    let net = FrontierPolicy::load(&path, &dev).unwrap();
    let (mut direct, k) =
        FrontierInference::load(&path, &fnav_tasks::frontier_task::UNSEEN_PLANES).unwrap();
    assert_eq!(k, net.config().max_candidates);
    let mut bridged = FrontierInference::from_params(
        &params_of(&net),
        &[],
        &fnav_tasks::frontier_task::UNSEEN_PLANES,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (planes, cands) = inputs(&mut rng, 4, 40, 32, 16, 7);
    let (a, b) = (&mut Vec::new(), &mut Vec::new());
    direct.logits(&planes, 40, &cands, a);
    bridged.logits(&planes, 40, &cands, b);
    assert_eq!(a, b);
    // A file of another kind is refused, naming it.
    let other = path.with_file_name("local_any.safetensors");
    let e = FrontierInference::load(&other, &[0.0, 0.0, 1.0, 0.0])
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("local_any.safetensors") && e.contains("not a frontier-policy file"),
        "{e}"
    );
}

/// Random one-hot map planes (mostly background, like a canvas early in an episode) and
/// candidate rows, `real` of them marked real.
fn inputs(
    rng: &mut ChaCha8Rng,
    c: usize,
    side: usize,
    k: usize,
    f: usize,
    real: usize,
) -> (Vec<f32>, Vec<f32>) {
    let n = side * side;
    let mut planes = vec![0.0; c * n];
    for i in 0..n {
        let ch = if rng.random::<f32>() < 0.6 {
            2 % c
        } else {
            rng.random_range(0..c)
        };
        planes[ch * n + i] = 1.0;
    }
    let mut cands = vec![0.0; k * f];
    for r in 0..real.min(k) {
        cands[r * f] = 1.0;
        for j in 1..f {
            cands[r * f + j] = if rng.random::<f32>() < 0.3 {
                0.0
            } else {
                rng.random_range(-1.5..1.5)
            };
        }
    }
    (planes, cands)
}

fn burn_logits_and_value(
    net: &FrontierPolicy,
    planes: &[f32],
    side: usize,
    cands: &[f32],
    k: usize,
) -> (Vec<f32>, f32) {
    let c = net.config().map_channels;
    let f = net.config().cand_features;
    let dev = fnav_learning::default_device();
    let map = Tensor::<4>::from_data(TensorData::new(planes.to_vec(), [1, c, side, side]), &dev);
    let rows = Tensor::<3>::from_data(TensorData::new(cands.to_vec(), [1, k, f]), &dev);
    let (logits, value) = net.logits_and_value(map, rows);
    (
        logits.into_data().try_to_vec::<f32>().unwrap(),
        value.into_data().try_to_vec::<f32>().unwrap()[0],
    )
}

/// Differential test against the burn network: random weights (several shapes, ignored
/// features included), odd and even sides (padding), few and many real candidates. The
/// logits and the critic's value agree to float rounding. The real-row counts change from
/// call to call, so a value that read a stale row of the last call would fail.
#[test]
fn the_kernel_computes_the_networks_logits() {
    let dev = fnav_learning::default_device();
    let shapes = [
        FrontierPolicyConfig::default(),
        FrontierPolicyConfig {
            conv_channels: vec![8, 12],
            hidden: 24,
            ignore_features: vec![1, 4],
            ..FrontierPolicyConfig::default()
        },
        FrontierPolicyConfig {
            conv_channels: vec![16, 32, 32, 16],
            hidden: 32,
            ..FrontierPolicyConfig::default()
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut checked = 0;
    for (s, cfg) in shapes.iter().enumerate() {
        let net: FrontierPolicy = cfg.init(&dev, 40 + s as u64).unwrap();
        let mut bg = vec![0.0; cfg.map_channels];
        bg[2] = 1.0;
        let mut kernel =
            FrontierInference::from_params(&params_of(&net), &net.config().ignore_features, &bg)
                .unwrap();
        let mut out = Vec::new();
        for (side, k, real) in [
            (40, 32, 5),
            (33, 32, 32),
            (7, 4, 1),
            (1, 3, 2),
            (64, 16, 0),
            (18, 32, 12),
        ] {
            let (planes, cands) =
                inputs(&mut rng, cfg.map_channels, side, k, cfg.cand_features, real);
            let (want, want_value) = burn_logits_and_value(&net, &planes, side, &cands, k);
            let value = kernel
                .logits_and_value_with(&planes, side, Changes::Compare, &cands, &mut out)
                .expect("the network has a critic");
            assert!(
                (value - want_value).abs() <= 1e-5 * (1.0 + want_value.abs()),
                "shape {s}, side {side}: value {value} vs {want_value}"
            );
            assert_eq!(out.len(), k);
            for (j, (&a, &b)) in out.iter().zip(&want).enumerate() {
                let tol = 1e-5 * (1.0 + b.abs());
                assert!(
                    (a - b).abs() <= tol,
                    "shape {s}, side {side}, row {j}: {a} vs {b}"
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 18);
}

/// The background shortcut changes nothing: the same logits, bit for bit, with a
/// background that never occurs (every cell computed) as with the common one.
#[test]
fn the_background_shortcut_is_exact() {
    let dev = fnav_learning::default_device();
    let net = FrontierPolicyConfig::default().init(&dev, 5).unwrap();
    let mut fast =
        FrontierInference::from_params(&params_of(&net), &[], &[0.0, 0.0, 1.0, 0.0]).unwrap();
    let mut slow =
        FrontierInference::from_params(&params_of(&net), &[], &[0.5, 0.5, 0.5, 0.5]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (a, b) = (&mut Vec::new(), &mut Vec::new());
    for side in [40, 41, 12] {
        let (planes, cands) = inputs(&mut rng, 4, side, 32, 16, 9);
        fast.logits(&planes, side, &cands, a);
        slow.logits(&planes, side, &cands, b);
        assert_eq!(a, b, "side {side}");
    }
}

/// Reuse between calls changes nothing: a kernel fed a sequence of slowly changing maps
/// (a few cells and the agent each step, a new episode now and then, another side) gives,
/// bit for bit, the logits of a kernel built afresh for each input, whether it finds the
/// changed cells itself (`logits`) or is told them (`Changes::Listed`, with `Changes::All` on
/// a new map and a comparing call now and then in between).
#[test]
fn reuse_between_calls_is_exact() {
    let dev = fnav_learning::default_device();
    let net = FrontierPolicyConfig::default().init(&dev, 8).unwrap();
    let bg = [0.0, 0.0, 1.0, 0.0];
    let fresh_kernel = || {
        FrontierInference::from_params(&params_of(&net), &net.config().ignore_features, &bg)
            .unwrap()
    };
    let (mut reused, mut told) = (fresh_kernel(), fresh_kernel());
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (a, b, t) = (&mut Vec::new(), &mut Vec::new(), &mut Vec::new());
    let mut side = 40;
    let (mut planes, mut cands) = inputs(&mut rng, 4, side, 32, 16, 6);
    let mut changed: Vec<u32> = Vec::new();
    let (mut scored, mut listed) = (0, 0);
    for step in 0..90 {
        let mut whole = step == 0;
        changed.clear();
        if step % 20 == 19 {
            side = if side == 40 { 27 } else { 40 };
            (planes, cands) = inputs(&mut rng, 4, side, 32, 16, 6);
            whole = true;
        } else if step % 7 == 6 {
            (planes, cands) = inputs(&mut rng, 4, side, 32, 16, 3);
            whole = true;
        } else {
            let n = side * side;
            for _ in 0..rng.random_range(0..6) {
                let i = rng.random_range(0..n);
                for ch in 0..4 {
                    planes[ch * n + i] = 0.0;
                }
                planes[rng.random_range(0..3) * n + i] = 1.0;
                changed.push(i as u32);
                if rng.random::<f32>() < 0.3 {
                    changed.push(i as u32); // repeats are allowed
                }
            }
        }
        reused.logits(&planes, side, &cands, a);
        fresh_kernel().logits(&planes, side, &cands, b);
        let changes = if whole {
            Changes::All
        } else if step % 10 == 3 {
            Changes::Compare
        } else {
            listed += 1;
            Changes::Listed(&changed)
        };
        told.logits_with(&planes, side, changes, &cands, t);
        assert_eq!(a, b, "step {step}");
        assert_eq!(t, b, "step {step}, told {changes:?}");
        scored += a
            .iter()
            .zip(b.iter())
            .filter(|(x, _)| **x != MASKED_LOGIT)
            .count();
    }
    assert!(scored > 100 && listed > 50, "{scored} {listed}");
}

/// Differential test against the burn network over whole sequences: random weights of
/// several shapes (the shipped local_any shape, the paper's strides, a stride-1 stack),
/// sparse random observations, episode starts in the middle. Logits agree to rounding at
/// every step, the LSTM state carried by both.
#[test]
fn the_kernel_steps_like_the_network() {
    let dev = fnav_learning::default_device();
    let shapes = [
        ConvLstmPolicyConfig {
            channels: 5,
            height: 16,
            width: 16,
            goal_dim: 7,
            filters: 32,
            strides: vec![2, 2, 1],
            ..ConvLstmPolicyConfig::default()
        },
        ConvLstmPolicyConfig {
            channels: 4,
            height: 12,
            width: 10,
            goal_dim: 0,
            filters: 8,
            strides: vec![2, 2, 1],
            lstm_hidden: 16,
            ..ConvLstmPolicyConfig::default()
        },
        ConvLstmPolicyConfig {
            channels: 3,
            height: 7,
            width: 9,
            goal_dim: 2,
            filters: 6,
            kernel: 3,
            strides: vec![1, 3],
            lstm_hidden: 10,
            num_actions: 4,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (s, cfg) in shapes.iter().enumerate() {
        let net = cfg.init(&dev, 70 + s as u64).unwrap();
        let mut kernel = conv_lstm_kernel(&net).unwrap();
        assert_eq!(kernel.obs_dim(), net.obs_dim());
        let mut state = None;
        let mut logits = Vec::new();
        for t in 0..12 {
            let obs: Vec<f32> = (0..net.obs_dim())
                .map(|_| {
                    if rng.random::<f32>() < 0.7 {
                        0.0
                    } else {
                        rng.random_range(-1.0..1.0)
                    }
                })
                .collect();
            let start = t == 0 || t == 7;
            let o = Tensor::<3>::from_data(TensorData::new(obs.clone(), [1, 1, obs.len()]), &dev);
            let st =
                Tensor::<2>::from_data(TensorData::new(vec![start as u8 as f32], [1, 1]), &dev);
            let out = net.forward(o, st, state.take());
            state = out.state;
            let want = match out.dist {
                DistParams::Categorical { logits } => {
                    logits.into_data().try_to_vec::<f32>().unwrap()
                }
                _ => unreachable!(),
            };
            kernel.step(&obs, start, &mut logits);
            assert_eq!(logits.len(), cfg.num_actions);
            for (a, b) in logits.iter().zip(&want) {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "shape {s} step {t}: {logits:?} vs {want:?}"
                );
            }
        }
    }
}

/// An untrained network (any weights): the masked argmax only ever picks a reachable
/// cluster, the episode ends within the budget, and the runner's decision loop works.
#[test]
fn picks_are_reachable_clusters_and_episodes_end_in_budget() {
    let dev = fnav_learning::default_device();
    let net = FrontierPolicyConfig::default().init(&dev, 3).unwrap();
    let mut scorer = scorer(&net).unwrap();
    let mut exec = fnav_mapping::Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
    let mut fr = Frontiers::new();
    let mut pl = fnav_mapping::PosePlanner::new();
    for seed in [100_000u64, 100_005] {
        exec.reset(seed);
        let mut plan = Vec::new();
        for _ in 0..6 {
            fr.update(exec.map(), &mut pl);
            let ranked = scorer.rank(exec.map(), &fr).to_vec();
            let reachable = fr.clusters().iter().filter(|c| c.reach.is_some()).count();
            assert_eq!(ranked.len(), reachable.min(32));
            assert!(ranked.windows(2).all(|w| w[0].0 >= w[1].0));
            for &(_, k) in &ranked {
                assert!(fr.clusters()[k].reach.is_some(), "cluster {k} is reachable");
            }
            let Some(&(_, k)) = ranked.first() else { break };
            let reach = fr.clusters()[k].reach.unwrap();
            assert!(pl.path(reach, &mut plan));
            exec.follow(&plan, |_, _| fnav_mapping::Control::Continue);
        }
    }
    let cfg = ExploreConfig {
        replan: Replan::Commit,
        max_steps: 600,
        ..ExploreConfig::default()
    };
    let mut r = EpisodeRunner::with_explorer(
        make("MiniGrid-FourRooms-v0").unwrap(),
        cfg,
        Box::new(LearnedFrontier::new(scorer)),
    )
    .unwrap();
    let s = r.run(100_001);
    assert!(s.steps <= 600 && s.decisions > 0, "{s:?}");
    assert!(s.covered || s.steps == 600 || s.stuck);
}

/// The burn-free action choice is `fnav-learning`'s: on random logits (ties, huge and tiny
/// values included), `sampling::argmax` is `categorical_argmax` and `sampling::sample`
/// draws what `sample_categorical` draws from the same stream.
#[test]
fn the_burn_free_action_choice_is_the_learning_crates() {
    use fnav_learning::distributions::{categorical_argmax, sample_categorical};
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for case in 0..5000 {
        let n = 1 + case % 5;
        let logits: Vec<f32> = (0..n)
            .map(|_| match rng.random_range(0..6) {
                0 => 0.0,
                1 => 1e6 * rng.random::<f32>(),
                2 => -80.0 * rng.random::<f32>(),
                _ => rng.random_range(-4.0..4.0),
            })
            .collect();
        assert_eq!(
            fnav_infer::sampling::argmax(&logits) as u32,
            categorical_argmax(&logits, None).0,
            "{logits:?}"
        );
        let seed = rng.random::<u64>();
        let (mut a, mut b) = (
            ChaCha8Rng::seed_from_u64(seed),
            ChaCha8Rng::seed_from_u64(seed),
        );
        for _ in 0..4 {
            assert_eq!(
                fnav_infer::sampling::sample(&logits, &mut a) as u32,
                sample_categorical(&logits, None, &mut b).0,
                "{logits:?}"
            );
        }
    }
}

/// The burn-free local-policy loader builds the driver burn's loader builds: on both shipped
/// local policies the hierarchical explorer's episodes are identical, and files of the wrong
/// kind are refused naming the file.
#[test]
fn the_burn_free_local_loader_drives_like_burns() {
    use fnav_agents::explore::{HierarchicalConfig, HierarchicalExplorer, NearestFrontierProposer};
    use fnav_agents::local::load_driver;
    use fnav_infer::LocalDriver;
    use fnav_mapping::RunEpisode;
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    for (file, env) in [
        ("local_policy.safetensors", "MiniGrid-FourRooms-v0"),
        ("local_any.safetensors", "FrontierNav-Floorplan-32x32-v0"),
    ] {
        let path = assets.join(file);
        let burn = load_driver(&path, &fnav_learning::default_device()).unwrap();
        let free = LocalDriver::load(&path).unwrap();
        let run = |d: LocalDriver| {
            let mut h = HierarchicalExplorer::new(
                make(env).unwrap(),
                HierarchicalConfig::default(),
                d,
                Box::new(NearestFrontierProposer),
            )
            .unwrap();
            (100_000u64..100_003).map(|s| h.run(s)).collect::<Vec<_>>()
        };
        let (a, b) = (run(burn), run(free));
        assert!(a.iter().all(|s| s.steps > 10), "{a:?}");
        assert_eq!(a, b, "{file}");
    }
    let e = LocalDriver::load(&assets.join("frontier_policy.safetensors"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("frontier_policy.safetensors") && e.contains("not a `train local`"),
        "{e}"
    );
}

/// The polar proposer's MLP kernel computes the burn network's Gaussian: on the observations
/// of real hierarchical episodes (both shipped polar policies, the dense one with its streak
/// input) the means agree to float rounding and the log-stds exactly; the burn-free loader
/// reads the same settings, and refuses a file of another kind naming it. (Before the burn
/// proposer was replaced, whole episodes of both were compared and were identical.)
#[test]
fn the_polar_kernel_computes_the_networks_gaussian() {
    use fnav_agents::global::load_polar_policy;
    use fnav_infer::{MlpInference, PolarProposer as FreePolar};
    use fnav_learning::policy::DistParams;
    use fnav_tasks::global_task::GlobalTask;
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let dev = fnav_learning::default_device();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut checked = 0;
    for file in [
        "global_sparse.safetensors",
        "global_dense_agent.safetensors",
    ] {
        let path = assets.join(file);
        let (net, cfg) = load_polar_policy(&path, &dev).unwrap();
        let mut kernel =
            MlpInference::from_params(&params_of(&net), net.obs_dim, net.log_std_input).unwrap();
        let mut task = GlobalTask::new(cfg.clone()).unwrap();
        let mut obs = vec![0.0; task.obs_layout().len()];
        let (mut mean, mut log_std) = (Vec::new(), Vec::new());
        for seed in 100_000u64..100_004 {
            task.reset(seed);
            for _ in 0..40 {
                task.write_obs(&mut obs);
                let t =
                    Tensor::<3>::from_data(TensorData::new(obs.clone(), [1, 1, obs.len()]), &dev);
                let out = net.forward(t, Tensor::zeros([1, 1], &dev), None);
                let DistParams::Gaussian {
                    mean: m,
                    log_std: l,
                } = out.dist
                else {
                    panic!("gaussian head")
                };
                let (m, l) = (
                    m.into_data().try_to_vec::<f32>().unwrap(),
                    l.into_data().try_to_vec::<f32>().unwrap(),
                );
                kernel.forward(&obs, &mut mean, &mut log_std);
                for (a, b) in mean.iter().zip(&m) {
                    assert!(
                        (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                        "{file}: {a} vs {b}"
                    );
                }
                assert_eq!(log_std, l, "{file}");
                checked += 1;
                let out = task.step_polar(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if out.covered {
                    break;
                }
            }
        }
        let loaded = FreePolar::load(&path).unwrap();
        assert_eq!(loaded.config(), &cfg, "{file}");
    }
    assert!(checked > 200, "{checked}");
    let e = FreePolar::load(&assets.join("local_any.safetensors"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("local_any.safetensors") && e.contains("train local"),
        "{e}"
    );
}

/// `train frontier`'s kernel rollouts (`FrontierHostForward`) give the batch what the
/// network's own forward gives it, the trainer's burn route: logits and values of several
/// envs to float rounding, over consecutive calls (each env's kernel keeps its embedding, so
/// the second call recomputes only changed cells), and the same bits on 1 and 2 threads.
#[test]
fn kernel_rollouts_compute_the_networks_batch() {
    use fnav_agents::kernels::FrontierHostForward;
    use fnav_learning::agent::HostForward;
    let dev = fnav_learning::default_device();
    let cfg = FrontierPolicyConfig {
        side: 13,
        max_candidates: 6,
        conv_channels: vec![8, 8],
        hidden: 16,
        ..FrontierPolicyConfig::default()
    };
    let net: FrontierPolicy = cfg.init(&dev, 5).unwrap();
    let (n, dim) = (3, net.obs_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut obs = Vec::new();
    for real in [2, 6, 0] {
        let (p, c) = inputs(&mut rng, 4, 13, 6, cfg.cand_features, real);
        obs.extend(p.into_iter().chain(c));
    }
    let mut host = FrontierHostForward::new();
    host.load(&net).unwrap();
    for round in 0..2 {
        if round == 1 {
            // One env's map changes in one cell (unseen -> free), another gets new rows.
            let n2 = 13 * 13;
            let at = (0..n2).find(|&i| obs[dim + 2 * n2 + i] == 1.0).unwrap();
            obs[dim + 2 * n2 + at] = 0.0;
            obs[dim + at] = 1.0;
            let (_, c) = inputs(&mut rng, 4, 13, 6, cfg.cand_features, 4);
            obs[4 * n2..dim].copy_from_slice(&c);
        }
        let run = |threads: usize, host: &mut FrontierHostForward| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (mut l, mut v) = (Vec::new(), Vec::new());
            pool.install(|| host.forward(&obs, n, &mut l, &mut v));
            (l, v)
        };
        let (logits, values) = run(2, &mut host);
        let mut fresh = FrontierHostForward::new();
        fresh.load(&net).unwrap();
        let (l1, v1) = run(1, &mut fresh);
        let bits = |x: &[f32]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&logits), bits(&l1), "round {round}: thread count");
        assert_eq!(bits(&values), bits(&v1), "round {round}: thread count");
        let out = net.forward(
            Tensor::from_data(TensorData::new(obs.clone(), [n, 1, dim]), &dev),
            Tensor::zeros([n, 1], &dev),
            None,
        );
        let DistParams::Categorical { logits: want } = out.dist else {
            panic!("categorical head")
        };
        let want = want.into_data().try_to_vec::<f32>().unwrap();
        let want_v = out.value.into_data().try_to_vec::<f32>().unwrap();
        assert_eq!((logits.len(), values.len()), (want.len(), want_v.len()));
        for (a, b) in logits.iter().zip(&want).chain(values.iter().zip(&want_v)) {
            assert!(
                (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                "round {round}: {a} vs {b}"
            );
        }
    }
}
