//! `frontier-nav train local`: the local (goal-conditioned navigation) policy with recurrent
//! PPO on expert submaps, with the known-area curriculum (DESIGN.md, "Local policy task").
//!
//! `train local --config configs/local_shortest_path.toml --out runs/local-sp [--resume]
//! [--total-steps N]`. Settings layer as everywhere: built-in defaults, then the TOML file
//! ([`TrainLocalConfig`]), then the flags. The run directory receives:
//!
//! - `config.toml`: the resolved settings (network shape filled in from the task);
//! - `metrics.jsonl`: one line per update with CleanRL's names plus `charts/success_rate`,
//!   `charts/spl` (training episodes of the update), `charts/curriculum_stage` (submaps every
//!   env has finished), `charts/curriculum_progress` (0..1), `charts/known_cells` (mean
//!   known-area size of the current submaps), and `val/success_rate`, `val/spl`,
//!   `val/mean_return` on the updates that validate;
//! - `last.safetensors`: the whole training state, every `checkpoint_secs` and at the end
//!   (`--resume` continues from it, curriculum included);
//! - `best.safetensors`: the state with the best validation score (success rate, then SPL) on
//!   held-out submaps (expert seeds `data.val_seed..`, 90000 by default; training uses
//!   `data.train_seed..`, evaluation 100000 and above).
//!
//! Checkpoints carry `policy_config`, `task_config` and `data_config` (JSON) so `eval local`
//! rebuilds the network and the task from the file alone.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fnav_learning::adapters::local::{LocalVecEnv, evaluate};
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::checkpoint;
use fnav_learning::metrics::MetricsLog;
use fnav_learning::nets::{ConvLstmPolicy, ConvLstmPolicyConfig};
use fnav_learning::ppo::{PpoConfig, Trainer, derive_seed, streams};
use fnav_tasks::expert::ExpertConfig;
use fnav_tasks::local_task::{
    CurriculumConfig, EvalSummary, LocalObservation, LocalOutcome, LocalTaskConfig,
};
use fnav_tasks::{SubmapConfig, SubmapSource};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Arguments of `train local`.
#[derive(clap::Args)]
pub struct Args {
    /// TOML settings (see `TrainLocalConfig`; presets in configs/local_*.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run directory (config.toml, metrics.jsonl, last/best.safetensors).
    #[arg(long)]
    out: PathBuf,
    /// Continue from OUT/last.safetensors.
    #[arg(long)]
    resume: bool,
    /// Stop after this many env steps (overrides ppo.total_timesteps; with --resume it only
    /// stops the session earlier, the learning-rate schedule keeps the saved total).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Master seed (overrides ppo.seed).
    #[arg(long)]
    seed: Option<u64>,
}

/// Where the submaps come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// MiniGrid env id of the expert episodes (default: MiniGrid-FourRooms-v0).
    pub env: String,
    /// First expert seed of the training submaps (default: 0).
    pub train_seed: u64,
    /// Expert episodes of the training submaps; about 15 submaps each in FourRooms
    /// (default: 200).
    pub train_episodes: u64,
    /// First expert seed of the validation submaps, disjoint from training (default: 90000).
    pub val_seed: u64,
    /// Expert episodes of the validation submaps (default: 20).
    pub val_episodes: u64,
    /// Which snapshots become submaps (default: every decision and the final map).
    pub submaps: SubmapConfig,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            env: "MiniGrid-FourRooms-v0".into(),
            train_seed: 0,
            train_episodes: 200,
            val_seed: 90_000,
            val_episodes: 20,
            submaps: SubmapConfig::default(),
        }
    }
}

impl DataConfig {
    /// The submaps of `episodes` expert episodes from `seed`.
    pub fn source(&self, seed: u64, episodes: u64) -> Result<SubmapSource> {
        let expert = ExpertConfig {
            env: self.env.clone(),
            episodes,
            seed,
            ..ExpertConfig::default()
        };
        let s = SubmapSource::generate(&expert, self.submaps.clone())
            .with_context(|| format!("expert submaps of seeds {seed}..{}", seed + episodes))?;
        if s.is_empty() {
            bail!("expert seeds {seed}..{} gave no submaps", seed + episodes);
        }
        Ok(s)
    }
}

/// Training-loop settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopConfig {
    /// Factor on the task's rewards before PPO sees them (+100 becomes +1) (default: 0.01).
    pub reward_scale: f32,
    /// Validate every this many updates, 0 never (default: 10).
    pub eval_every: u64,
    /// Validation episodes (default: 200).
    pub val_tasks: u64,
    /// Write last.safetensors at least this often, seconds (default: 120).
    pub checkpoint_secs: u64,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            reward_scale: 0.01,
            eval_every: 10,
            val_tasks: 200,
            checkpoint_secs: 120,
        }
    }
}

/// Everything `train local` reads from its TOML file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainLocalConfig {
    /// The task: reward, observation (default: shortest-path reward, global view).
    pub task: LocalTaskConfig,
    /// Envs and submap repeats (default: 16 envs, 20 episodes per submap).
    pub curriculum: CurriculumConfig,
    /// Expert data (default: FourRooms, train seeds 0.., validation 90000..).
    pub data: DataConfig,
    /// PPO (default: recurrent, 128 steps per env, 16-step sequences, minibatches of 64
    /// sequences, 2 epochs, no value clipping).
    pub ppo: PpoConfig,
    /// The conv-LSTM; channels, height, width and goal_dim are set from the task (default: 4
    /// convs of 64 2x2 filters with strides [2, 2, 2, 1], LSTM 128).
    pub net: ConvLstmPolicyConfig,
    /// Validation and checkpoint cadence, reward scale.
    #[serde(rename = "loop")]
    pub train: LoopConfig,
}

impl Default for TrainLocalConfig {
    fn default() -> Self {
        TrainLocalConfig {
            task: LocalTaskConfig::default(),
            curriculum: CurriculumConfig::default(),
            data: DataConfig::default(),
            ppo: PpoConfig {
                total_timesteps: 500_000,
                num_steps: 128,
                num_minibatches: 2,
                update_epochs: 2,
                clip_vloss: false,
                seq_len: 16,
                learning_rate: 5e-4,
                ..PpoConfig::default()
            },
            net: ConvLstmPolicyConfig::default(),
            train: LoopConfig::default(),
        }
    }
}

impl TrainLocalConfig {
    /// Reads a TOML file; errors name the file.
    pub fn load(path: &Path) -> Result<TrainLocalConfig> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading config {}", path.display()))?;
        let mut c: TrainLocalConfig =
            toml::from_str(&text).with_context(|| format!("config {}", path.display()))?;
        c.fill_net();
        c.validate()
            .with_context(|| format!("config {}", path.display()))?;
        Ok(c)
    }

    /// Sets the network's input shape from the task (canvas side of the env's layout).
    pub fn fill_net(&mut self) {
        let side = canvas_side(&self.data.env).unwrap_or(40);
        let (c, h, w) = self.task.planes(side);
        self.net.channels = c;
        self.net.height = h;
        self.net.width = w;
        self.net.goal_dim = self.task.goal_dim();
        self.net.num_actions = fnav_tasks::local_task::NUM_ACTIONS;
        if self.task.observation == LocalObservation::View && self.net.strides == [2, 2, 2, 1] {
            // A 7x7 view cannot take three stride-2 layers: stride 1 keeps 7 -> 3.
            self.net.strides = vec![1, 1, 1, 1];
        }
    }

    /// Checks every section.
    pub fn validate(&self) -> Result<()> {
        self.task.validate().context("[task]")?;
        self.curriculum.validate().context("[curriculum]")?;
        self.data.submaps.validate().context("[data.submaps]")?;
        self.ppo.validate().context("[ppo]")?;
        self.ppo
            .validate_for(self.curriculum.num_envs, true)
            .context("[ppo] with [curriculum] num_envs")?;
        self.net.validate().context("[net]")?;
        if self.data.train_episodes == 0 || self.data.val_episodes == 0 {
            bail!("[data] train_episodes and val_episodes must be positive");
        }
        let (a, b) = (self.data.train_seed, self.data.val_seed);
        if a < b + self.data.val_episodes && b < a + self.data.train_episodes {
            bail!("[data] training and validation expert seeds overlap");
        }
        if !(self.train.reward_scale > 0.0 && self.train.reward_scale.is_finite()) {
            bail!("[loop] reward_scale must be positive");
        }
        Ok(())
    }
}

/// `C = 2 * max(W, H) + 2` of an env id's layout (DESIGN.md, "Observed map").
fn canvas_side(env: &str) -> Option<usize> {
    let layout = fnav_world::make(env).ok()?;
    let mut e = fnav_world::Env::new(layout, 7).ok()?;
    e.reset(0);
    let g = e.grid();
    Some(2 * g.width().max(g.height()) + 2)
}

/// Checkpoint extras that let `eval local` rebuild network and task.
fn extras(cfg: &TrainLocalConfig, val: Option<&EvalSummary>) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("policy_config".into(), js(&cfg.net));
    m.insert("task_config".into(), js(&cfg.task));
    m.insert("data_config".into(), js(&cfg.data));
    if let Some(v) = val {
        m.insert("val_success_rate".into(), v.success_rate.to_string());
        m.insert("val_spl".into(), v.spl.to_string());
    }
    m
}

/// JSON of a config section, for checkpoint metadata.
fn js<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// Evaluates `policy` greedily (argmax) on `tasks` episodes of `source`, 16 at a time.
pub fn greedy_eval(
    policy: &ConvLstmPolicy,
    source: &SubmapSource,
    task: &LocalTaskConfig,
    tasks: u64,
) -> Result<Vec<LocalOutcome>> {
    let n = 16usize.min(tasks.max(1) as usize);
    let mut agent = Agent::new(policy, n);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut acted = Acted::default();
    Ok(evaluate(
        source,
        task,
        tasks,
        n,
        |obs, starts, acts| {
            agent.act(
                obs,
                starts,
                None,
                ActMode::Deterministic,
                &mut rng,
                &mut acted,
            );
            acts.extend_from_slice(&acted.discrete);
        },
        |_, _, _| {},
    )?)
}

fn better(a: &EvalSummary, b: Option<(f64, f64)>) -> bool {
    match b {
        None => true,
        Some((s, p)) => a.success_rate > s || (a.success_rate == s && a.spl > p),
    }
}

fn opt(x: Option<f64>) -> Value {
    x.filter(|v| v.is_finite())
        .map_or(Value::Null, |v| json!(v))
}

/// Runs `train local`.
pub fn run(args: Args) -> Result<ExitCode> {
    let mut cfg = match &args.config {
        Some(p) => TrainLocalConfig::load(p)?,
        None => {
            let mut c = TrainLocalConfig::default();
            c.fill_net();
            c
        }
    };
    if let Some(n) = args.total_steps {
        cfg.ppo.total_timesteps = n;
    }
    if let Some(s) = args.seed {
        cfg.ppo.seed = s;
    }
    cfg.validate()
        .context("settings after the command-line flags")?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let last = out.join("last.safetensors");
    let best = out.join("best.safetensors");
    if args.resume && !last.exists() {
        bail!("--resume: {} does not exist", last.display());
    }
    if !args.resume && last.exists() {
        bail!(
            "{} already holds a run (last.safetensors); pass --resume or pick another --out",
            out.display()
        );
    }
    let resolved = toml::to_string_pretty(&cfg).context("encoding the resolved config")?;
    crate::util::write_atomic(&out.join("config.toml"), resolved.as_bytes())?;

    let t0 = Instant::now();
    let train = Arc::new(
        cfg.data
            .source(cfg.data.train_seed, cfg.data.train_episodes)?,
    );
    let val = cfg.data.source(cfg.data.val_seed, cfg.data.val_episodes)?;
    eprintln!(
        "submaps: {} training (expert seeds {}..{}), {} validation (seeds {}..{}), {:.1} s",
        train.len(),
        cfg.data.train_seed,
        cfg.data.train_seed + cfg.data.train_episodes,
        val.len(),
        cfg.data.val_seed,
        cfg.data.val_seed + cfg.data.val_episodes,
        t0.elapsed().as_secs_f64()
    );

    let device = fnav_learning::default_device();
    let env = LocalVecEnv::new(
        train.clone(),
        cfg.task.clone(),
        &cfg.curriculum,
        cfg.train.reward_scale,
    )?;
    let policy = cfg
        .net
        .init(&device, derive_seed(cfg.ppo.seed, streams::NETWORK))?;
    let mut trainer = if args.resume {
        Trainer::resume(&last, policy, env, device.clone())?
    } else {
        Trainer::new(cfg.ppo.clone(), policy, env, device.clone())?
    };
    let mut best_score = if args.resume && best.exists() {
        checkpoint::read_info(&best).ok().and_then(|i| {
            Some((
                i.extra.get("val_success_rate")?.parse().ok()?,
                i.extra.get("val_spl")?.parse().ok()?,
            ))
        })
    } else {
        None
    };
    let mut log = MetricsLog::open(out.join("metrics.jsonl"))?;
    let stop_at = args.total_steps.unwrap_or(trainer.config().total_timesteps);

    let bar = ProgressBar::new(trainer.config().total_timesteps);
    if std::io::stderr().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} steps {per_sec} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.set_position(trainer.global_step());
    let mut last_ckpt = Instant::now();
    let mut last_val: Option<EvalSummary> = None;
    while !trainer.finished() && trainer.global_step() < stop_at {
        let stats = trainer.train_update()?;
        let done = trainer.env().drain_finished();
        let sum = (!done.is_empty()).then(|| EvalSummary::of(&done));
        let mut extra: Vec<(&str, Value)> = vec![
            (
                "charts/success_rate",
                opt(sum.as_ref().map(|s| s.success_rate)),
            ),
            ("charts/spl", opt(sum.as_ref().map(|s| s.spl))),
            (
                "charts/curriculum_stage",
                json!(trainer.env().curriculum_stage()),
            ),
            (
                "charts/curriculum_progress",
                json!(trainer.env().curriculum_progress()),
            ),
            (
                "charts/known_cells",
                json!(trainer.env().mean_known_cells()),
            ),
            ("charts/elapsed_s", json!(t0.elapsed().as_secs_f64())),
        ];
        let validate = cfg.train.eval_every > 0
            && (stats.update.is_multiple_of(cfg.train.eval_every)
                || trainer.finished()
                || trainer.global_step() >= stop_at);
        if validate {
            let v = EvalSummary::of(&greedy_eval(
                trainer.policy(),
                &val,
                &cfg.task,
                cfg.train.val_tasks,
            )?);
            extra.push(("val/success_rate", json!(v.success_rate)));
            extra.push(("val/spl", json!(v.spl)));
            extra.push(("val/mean_return", json!(v.mean_return)));
            if better(&v, best_score) {
                best_score = Some((v.success_rate, v.spl));
                trainer.save_checkpoint(&best, &extras(&cfg, Some(&v)))?;
            }
            eprintln!(
                "update {} step {}: val success {:.3} spl {:.3} return {:.1} (train success {}, stage {}, known {:.0}, {:.0} sps)",
                stats.update,
                stats.global_step,
                v.success_rate,
                v.spl,
                v.mean_return,
                sum.as_ref()
                    .map_or("-".into(), |s| format!("{:.3}", s.success_rate)),
                trainer.env().curriculum_stage(),
                trainer.env().mean_known_cells(),
                stats.sps
            );
            last_val = Some(v);
        }
        log.log(&stats, &extra)?;
        bar.set_position(trainer.global_step());
        bar.set_message(format!(
            "success {}",
            sum.as_ref()
                .map_or("-".into(), |s| format!("{:.2}", s.success_rate))
        ));
        if last_ckpt.elapsed().as_secs() >= cfg.train.checkpoint_secs {
            trainer.save_checkpoint(&last, &extras(&cfg, last_val.as_ref()))?;
            last_ckpt = Instant::now();
        }
    }
    trainer.save_checkpoint(&last, &extras(&cfg, last_val.as_ref()))?;
    if !best.exists() {
        trainer.save_checkpoint(&best, &extras(&cfg, last_val.as_ref()))?;
    }
    bar.finish_and_clear();
    println!(
        "trained {} steps ({} updates) in {:.0} s; best validation success {} spl {}; wrote {}",
        trainer.global_step(),
        trainer.updates_done(),
        t0.elapsed().as_secs_f64(),
        best_score.map_or("-".into(), |b| format!("{:.3}", b.0)),
        best_score.map_or("-".into(), |b| format!("{:.3}", b.1)),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
