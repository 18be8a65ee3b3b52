//! PPO learns the paper's global proposal task: a short run of the shipped config (dense reward,
//! agent frame) proposes better than uniformly random polar actions, with the random baseline
//! measured here on the same validation seeds and budget (issue 12: the CLI checks are smoke
//! tests, which a random policy passes).
//!
//! The run is capped by proposals, not seconds, so a slow machine trains as much. Measured
//! when it was written (2 threads): learned 52, random 30 episodes covered in 4000 proposals
//! on validation seeds from 90000; about 60 s.

use std::path::Path;

use fnav_agents::RunConfig;
use fnav_agents::global::eval::GlobalProposer;
use fnav_agents::global::{Budget, GlobalTrainConfig, Mode};
use fnav_agents::run::RunOptions;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[test]
fn a_short_global_run_beats_random_proposals() {
    let dir = tempfile::tempdir().unwrap();
    let shipped =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/global_dense_agent.toml");
    let mut cfg = GlobalTrainConfig::load(&shipped).unwrap();
    // The first 256k proposals (125 updates) of the shipped run: its log-std schedule (0 to -3
    // over 1M proposals) and learning rate up to that point, not the whole schedule squeezed
    // into the short run (which narrows the policy before it is any good: 3 covered).
    cfg.ppo.total_timesteps = 256_000;
    cfg.ppo.anneal_lr = false;
    cfg.net.log_std_final = Some(-3.0 * 256_000.0 / 1_000_000.0);
    cfg.net.log_std_anneal_frac = 1.0;
    cfg.eval.every_updates = 1000;
    cfg.eval.proposals = 1000;
    let config = dir.path().join("short.toml");
    std::fs::write(&config, toml::to_string(&cfg).unwrap()).unwrap();
    let out = dir.path().join("run");
    fnav_agents::global::train::train(&RunOptions {
        config: Some(config),
        out: out.clone(),
        resume: false,
        seed: None,
        total_steps: None,
    })
    .unwrap();

    let device = fnav_learning::default_device();
    let budget = Budget::Proposals(4000);
    let covered = |spec: &str| {
        let (p, task, _) =
            GlobalProposer::load(spec, &cfg, Mode::Sampled, 90_000, &device).unwrap();
        p.run(&task, 90_000, budget, 8, Mode::Sampled)
            .unwrap()
            .episodes_covered
    };
    let random = covered("random");
    let learned = covered(out.join("best_policy.safetensors").to_str().unwrap());
    eprintln!("learned {learned}, random {random} episodes covered in 4000 proposals");
    assert!(
        random >= 10,
        "the random baseline covers {random}: the protocol is broken"
    );
    assert!(
        learned as f64 >= 1.3 * random as f64 && learned >= random + 8,
        "learned {learned} vs random {random} episodes covered in 4000 proposals"
    );
}
