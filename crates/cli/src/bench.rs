//! `frontier-nav bench`: `env` (environment throughput, single-threaded and vectorised),
//! `explore` (covered episodes per second of an explorer over all cores) and `train` (a
//! trainer's training steps per second over a short run, so a regression in a trainer's
//! throughput shows).

use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fnav_agents::explore::registry::{ExplorerOptions, ExplorerSpec, LoadedExplorer};
use fnav_world::{Action, Env, VecEnv};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

/// Arguments of `bench`.
#[derive(clap::Args)]
pub struct Args {
    /// What to measure: `env`, `explore` or `train`.
    what: String,
    /// Trainer of `bench train`: `global` (proposals/s), `local` (env steps/s over its
    /// imitation and PPO phases) or `frontier` (decisions/s over its expert data, imitation
    /// and PPO stages; give it a config with a small `[data]` set).
    #[arg(long, default_value = "global")]
    trainer: String,
    /// Run config of `bench train` (TOML, e.g. configs/global_sparse.toml; default: the
    /// trainer's built-in defaults). Its step total is replaced by `--train-steps`.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Training steps of `bench train`.
    #[arg(long, default_value_t = 65_536)]
    train_steps: u64,
    /// MiniGrid id.
    #[arg(long, default_value = "MiniGrid-FourRooms-v0")]
    env: String,
    /// Steps to time (single-threaded; the vectorised run takes the same number in total).
    #[arg(long, default_value_t = 10_000_000)]
    steps: u64,
    /// Envs in the vectorised run (enough to keep every core busy, few enough to stay in cache).
    #[arg(long, default_value_t = 256)]
    num_envs: usize,
    /// Episodes of `bench explore` (on-change, FourRooms by default; each must be covered).
    #[arg(long, default_value_t = 20_000)]
    episodes: u64,
    /// Explorer of `bench explore`, any `explore --explorer` name with the shipped weights
    /// (`learned-frontier`, `hierarchical`, ...).
    #[arg(long, default_value = "nearest-frontier")]
    explorer: String,
    /// Seed of the first layout and of the action stream.
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Vectorised envs at most (about 1 GiB of worlds; far past the cache-friendly sizes).
const MAX_ENVS: usize = 1 << 18;

/// Runs the benchmark.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.what.as_str() {
        "env" => bench_env(&args),
        "explore" => bench_explore(&args),
        "train" => bench_train(&args),
        other => bail!("unknown benchmark {other:?} (known: env, explore, train)"),
    }
}

fn bench_env(args: &Args) -> Result<ExitCode> {
    if args.steps == 0 || args.num_envs == 0 {
        bail!("--steps and --num-envs must be positive");
    }
    // Each env holds a world and its view buffers (a few KiB): bound the memory before
    // allocating.
    if args.num_envs > MAX_ENVS {
        bail!("--num-envs {} is over {MAX_ENVS}", args.num_envs);
    }
    let layout = fnav_world::make(&args.env)?;
    // Single: one env, one thread, uniform random actions, reset on episode end, observation
    // every step (what MiniGrid's bench.py does).
    let mut env = Env::new(layout.clone(), 7)?;
    let mut obs = vec![0u8; env.view_size() * env.view_size() * 3];
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut seed = args.seed;
    env.reset(seed);
    env.observe(&mut obs);
    let mut checksum = 0u64;
    let t = Instant::now();
    for _ in 0..args.steps {
        let a = Action::ALL[rng.random_range(0..7usize)];
        let out = env.step(a);
        if out.done() {
            seed += 1;
            env.reset(seed);
        }
        env.observe(&mut obs);
        checksum = checksum.wrapping_add(obs[0] as u64 + obs[100] as u64);
    }
    let single = args.steps as f64 / t.elapsed().as_secs_f64();

    let n = args.num_envs;
    let mut venv = VecEnv::new(layout, n, 7, args.seed)?;
    let mut vobs = vec![0u8; n * venv.obs_len()];
    let (mut r, mut te, mut tr) = (vec![0f32; n], vec![false; n], vec![false; n]);
    let mut acts = vec![Action::Left; n];
    venv.reset(&mut vobs)?;
    let iters = args.steps.div_ceil(n as u64);
    let t = Instant::now();
    for _ in 0..iters {
        for a in acts.iter_mut() {
            *a = Action::ALL[rng.random_range(0..7usize)];
        }
        venv.step(&acts, &mut vobs, &mut r, &mut te, &mut tr)?;
        checksum = checksum.wrapping_add(vobs[0] as u64);
    }
    let vec = (iters * n as u64) as f64 / t.elapsed().as_secs_f64();
    let threads = rayon::current_num_threads();
    if args.json {
        println!(
            "{}",
            json!({"env": args.env, "steps": args.steps, "threads": threads,
                   "steps_per_s_single": single.round(), "steps_per_s_vec": vec.round()})
        );
    } else {
        println!(
            "{}: {:.0} steps/s single, {:.0} steps/s vectorised ({n} envs, {threads} threads)",
            args.env, single, vec
        );
    }
    eprintln!("checksum {checksum}");
    Ok(ExitCode::SUCCESS)
}

/// `bench explore`: an explorer (nearest-frontier by default; on-change, DESIGN.md's default)
/// on episodes `seed ..`, parallel over rayon's threads; fails unless every episode is covered.
fn bench_explore(args: &Args) -> Result<ExitCode> {
    if args.episodes == 0 {
        bail!("--episodes must be positive");
    }
    crate::util::check_seeds(args.seed, args.episodes, false)?;
    let layout = fnav_world::make(&args.env).with_context(|| format!("--env {}", args.env))?;
    let cfg = fnav_mapping::ExploreConfig {
        record_curve: false,
        ..fnav_mapping::ExploreConfig::default()
    };
    let explorer = ExplorerSpec::parse(&args.explorer)?.load(&ExplorerOptions::default())?;
    let kind = match &explorer {
        LoadedExplorer::Classical(k) => *k,
        _ => fnav_mapping::ExplorerKind::NearestFrontier,
    };
    let cfg = fnav_mapping::ExploreConfig {
        explorer: kind,
        ..cfg
    };
    // Warm up (thread pool, page faults) on a few episodes outside the timed range's count.
    explorer.run_episodes(&layout, &cfg, args.seed, 200.min(args.episodes), &|| {})?;
    let t = Instant::now();
    let stats = explorer.run_episodes(&layout, &cfg, args.seed, args.episodes, &|| {})?;
    let dt = t.elapsed().as_secs_f64();
    let covered = stats.iter().filter(|s| s.covered).count();
    let steps: u64 = stats.iter().map(|s| s.steps as u64).sum();
    let threads = rayon::current_num_threads();
    let eps = args.episodes as f64 / dt;
    eprintln!(
        "{}: {covered}/{} episodes covered (seeds {}..{}), {:.1} steps mean, {dt:.2} s, \
         {:.0} low-level steps/s",
        args.env,
        args.episodes,
        args.seed,
        args.seed + args.episodes - 1,
        steps as f64 / args.episodes as f64,
        steps as f64 / dt
    );
    if covered as u64 != args.episodes {
        bail!(
            "only {covered} of {} episodes were covered: the explorer is broken",
            args.episodes
        );
    }
    if args.json {
        println!(
            "{}",
            json!({"explorer": explorer.name(), "episodes_per_s": eps.round(), "threads": threads})
        );
    } else {
        println!(
            "{}: {eps:.0} covered {} episodes/s ({threads} threads)",
            args.env,
            explorer.name()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench train`: one short run of a trainer in a scratch folder (removed after), timed as a
/// whole (start-up, rollouts, updates, validation and checkpoints: what a run pays).
fn bench_train(args: &Args) -> Result<ExitCode> {
    if args.train_steps == 0 {
        bail!("--train-steps must be positive");
    }
    let dir = std::env::temp_dir().join(format!(
        "fnav-bench-train-{}-{}",
        std::process::id(),
        args.trainer
    ));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("clearing {}", dir.display()))?;
    }
    let opts = fnav_agents::RunOptions {
        config: args.config.clone(),
        out: dir.clone(),
        resume: false,
        seed: None,
        total_steps: Some(args.train_steps),
    };
    let t = Instant::now();
    let done = match args.trainer.as_str() {
        "global" => fnav_agents::global::train::train(&opts),
        "local" => fnav_agents::local::train::train(&opts),
        "frontier" => fnav_agents::frontier::train::train(&opts, None),
        other => bail!("--trainer {other:?}: bench train times `global`, `local` or `frontier`"),
    };
    let dt = t.elapsed().as_secs_f64();
    // The trainer's own rate in its last phase (`charts/SPS` of the last metrics line: PPO's
    // or imitation's steps per second, without start-up, expert data and validation).
    let phase_rate = std::fs::read_to_string(dir.join("metrics.jsonl"))
        .ok()
        .and_then(|text| {
            let last = text
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())?
                .to_owned();
            serde_json::from_str::<serde_json::Value>(&last).ok()
        })
        .and_then(|v| v["charts/SPS"].as_f64());
    let _ = std::fs::remove_dir_all(&dir);
    done.with_context(|| format!("bench train --trainer {}", args.trainer))?;
    let rate = args.train_steps as f64 / dt;
    let threads = rayon::current_num_threads();
    if args.json {
        println!(
            "{}",
            json!({"trainer": args.trainer, "steps": args.train_steps, "seconds": (dt * 100.0).round() / 100.0,
                   "steps_per_s": rate.round(), "phase_steps_per_s": phase_rate.map(f64::round),
                   "threads": threads})
        );
    } else {
        println!(
            "train {}: {} steps in {dt:.1} s ({rate:.0} steps/s overall, {} in the last phase, \
             {threads} threads)",
            args.trainer,
            args.train_steps,
            phase_rate.map_or("no rate".into(), |r| format!("{r:.0} steps/s"))
        );
    }
    Ok(ExitCode::SUCCESS)
}
