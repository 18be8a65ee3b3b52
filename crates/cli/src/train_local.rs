//! `frontier-nav train local`: the local (goal-conditioned navigation) policy on expert
//! submaps with the known-area curriculum (DESIGN.md, "Local policy task"), in up to two
//! phases:
//!
//! 1. imitation, when the config has an `[imitation]` section
//!    ([`fnav_learning::dagger`]): DAgger from the pose-space oracle, the student's own states
//!    labelled with every optimal action, recurrent BPTT on a set cross-entropy plus a value
//!    warm-up;
//! 2. recurrent PPO ([`fnav_learning::ppo`]) from the resulting weights, unless `[loop] ppo =
//!    false`.
//!
//! `[loop] init` starts the network from another run's weights (e.g. a PPO run, then DAgger).
//!
//! `train local --config configs/local_shortest_path.toml --out runs/local-sp-dagger
//! [--resume] [--total-steps N]`. Settings layer as everywhere: built-in defaults, then the
//! TOML file ([`TrainLocalConfig`]), then the flags; `--total-steps` stops the session after
//! that many env steps over both phases (the schedules keep the configured totals). The run
//! directory receives:
//!
//! - `config.toml`: the resolved settings (network shape filled in from the task);
//! - `metrics.jsonl`: one line per update or imitation iteration with CleanRL's names
//!   (imitation: `losses/policy_loss` is the set cross-entropy) plus `charts/phase`
//!   (`imitation` or `ppo`), `charts/total_steps` (env steps over both phases),
//!   `charts/success_rate`, `charts/spl` (training episodes of the update),
//!   `charts/curriculum_stage` (submaps every env has finished), `charts/curriculum_progress`
//!   (0..1), `charts/known_cells` (mean known-area size of the current submaps), `imitation/*`
//!   (oracle mixing, student agreement with the oracle, seconds in rollout and training), and
//!   `val/success_rate`, `val/spl`, `val/mean_return` on the updates that validate;
//! - `last.safetensors`: the whole training state of the current phase, every
//!   `checkpoint_secs` and at the end (`--resume` continues from it, curriculum included, and
//!   moves on to PPO once imitation is done);
//! - `best_policy.safetensors` + `best_policy.toml`: the weights alone (a few MB) with the
//!   best validation score (success rate, then SPL) on held-out submaps (expert seeds
//!   `data.val_seed..`, 90000 by default; training uses `data.train_seed..`, evaluation 100000
//!   and above) and the resolved config they were trained with, both written atomically;
//!   `best.safetensors` is a copy under the old name. Ship these (assets/local_policy.*).
//!
//! Every file carries `policy_config`, `task_config` and `data_config` (JSON) so `eval local`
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
use fnav_learning::dagger::{ImitationConfig, ImitationStats, Imitator, write_policy};
use fnav_learning::metrics::MetricsLog;
use fnav_learning::nets::{ConvLstmPolicy, ConvLstmPolicyConfig};
use fnav_learning::ppo::{PpoConfig, Trainer, UpdateStats, derive_seed, streams};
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
    /// Stop this session after this many env steps, imitation frames and PPO steps together
    /// (the schedules keep the configured totals; `--resume` continues).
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
    /// Run the PPO phase (after the imitation phase when `[imitation]` is set); false stops
    /// after imitation (default: true).
    pub ppo: bool,
    /// Start the network from this checkpoint's weights (a `train local` file of the same
    /// network shape, e.g. a PPO run's best.safetensors) instead of a random draw; ignored on
    /// `--resume` (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init: Option<PathBuf>,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            reward_scale: 0.01,
            eval_every: 10,
            val_tasks: 200,
            checkpoint_secs: 120,
            ppo: true,
            init: None,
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
    /// The DAgger warm start from the pose-space oracle before PPO
    /// ([`fnav_learning::dagger::ImitationConfig`]); absent: PPO alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationConfig>,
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
            imitation: None,
        }
    }
}

impl TrainLocalConfig {
    /// Reads a TOML file; errors name the file.
    pub fn load(path: &Path) -> Result<TrainLocalConfig> {
        let mut c: TrainLocalConfig = crate::util::read_toml(path)?;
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
        if let Some(im) = &self.imitation {
            im.validate().context("[imitation]")?;
        }
        if !self.train.ppo && self.imitation.as_ref().is_none_or(|i| i.total_frames == 0) {
            bail!("[loop] ppo = false needs an [imitation] phase with total_frames > 0");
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

/// The best validation score so far and where it goes: `best.safetensors` (a loadable
/// checkpoint of that moment) and the weights-only export `best_policy.safetensors` with its
/// resolved config `best_policy.toml`, both written atomically.
struct Best {
    score: Option<(f64, f64)>,
    dir: PathBuf,
}

impl Best {
    fn offer(
        &mut self,
        cfg: &TrainLocalConfig,
        v: &EvalSummary,
        policy: &ConvLstmPolicy,
        step: u64,
        update: u64,
        phase: &str,
    ) -> Result<bool> {
        if !better(v, self.score) {
            return Ok(false);
        }
        self.score = Some((v.success_rate, v.spl));
        let mut ex = extras(cfg, Some(v));
        ex.insert("phase".into(), phase.into());
        ex.insert("total_steps".into(), step.to_string());
        let weights = self.dir.join("best_policy.safetensors");
        write_policy(&weights, policy, &cfg.ppo, step, update, &ex)?;
        let toml = toml::to_string_pretty(cfg).context("encoding the resolved config")?;
        crate::util::write_atomic(&self.dir.join("best_policy.toml"), toml.as_bytes())?;
        std::fs::copy(&weights, self.dir.join(".best.safetensors.tmp"))
            .and_then(|_| {
                std::fs::rename(
                    self.dir.join(".best.safetensors.tmp"),
                    self.dir.join("best.safetensors"),
                )
            })
            .with_context(|| format!("writing {}", self.dir.join("best.safetensors").display()))?;
        Ok(true)
    }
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
    if let Some(s) = args.seed {
        cfg.ppo.seed = s;
    }
    cfg.validate()
        .context("settings after the command-line flags")?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let last = out.join("last.safetensors");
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
    let make_env = || {
        LocalVecEnv::new(
            train.clone(),
            cfg.task.clone(),
            &cfg.curriculum,
            cfg.train.reward_scale,
        )
    };
    let policy = cfg
        .net
        .init(&device, derive_seed(cfg.ppo.seed, streams::NETWORK))?;
    let policy = match (&cfg.train.init, args.resume) {
        (Some(p), false) => {
            eprintln!("network initialised from {}", p.display());
            checkpoint::load_policy(p, policy)
                .with_context(|| format!("[loop] init = {}", p.display()))?
        }
        _ => policy,
    };
    let saved_phase = if args.resume {
        checkpoint::read_info(&last)?.extra.get("phase").cloned()
    } else {
        None
    };
    let best_file = out.join("best.safetensors");
    let mut best = Best {
        score: if args.resume && best_file.exists() {
            checkpoint::read_info(&best_file).ok().and_then(|i| {
                Some((
                    i.extra.get("val_success_rate")?.parse().ok()?,
                    i.extra.get("val_spl")?.parse().ok()?,
                ))
            })
        } else {
            None
        },
        dir: out.clone(),
    };
    let mut log = MetricsLog::open(out.join("metrics.jsonl"))?;
    // --total-steps caps this session's env steps over both phases.
    let stop_at = args.total_steps.unwrap_or(u64::MAX);
    let mut session_steps = 0u64;

    // Phase 1: imitation (DAgger from the pose-space oracle).
    let imitation = cfg.imitation.clone().filter(|i| i.total_frames > 0);
    let mut policy = Some(policy);
    let mut imitation_frames = 0u64;
    if let Some(icfg) = &imitation
        && saved_phase.as_deref().is_none_or(|p| p == "imitation")
    {
        let p = policy.take().context("network")?;
        let mut im = if args.resume {
            Imitator::resume(&last, p, make_env()?, device.clone())?
        } else {
            Imitator::new(icfg.clone(), p, make_env()?, device.clone())?
        };
        let mut last_ckpt = Instant::now();
        let mut last_val: Option<EvalSummary> = None;
        let ckpt = |im: &Imitator<ConvLstmPolicy>, v: Option<&EvalSummary>| -> Result<()> {
            im.save(&last, &cfg.ppo, &extras(&cfg, v))?;
            Ok(())
        };
        let start_frames = im.frames();
        let t_phase = Instant::now();
        while !im.finished() && session_steps < stop_at {
            let st = im.iterate()?;
            session_steps = st.frames - start_frames;
            let done = im.env().drain_finished();
            let sum = (!done.is_empty()).then(|| EvalSummary::of(&done));
            let sps = (im.frames() - start_frames) as f64 / t_phase.elapsed().as_secs_f64();
            let mut extra = common_extra(im.env(), sum.as_ref(), t0, im.frames(), "imitation");
            extra.push(("imitation/beta", json!(st.beta)));
            extra.push((
                "imitation/student_agreement",
                opt(Some(st.student_agreement)),
            ));
            extra.push(("imitation/rollout_s", json!(st.rollout_s)));
            extra.push(("imitation/train_s", json!(st.train_s)));
            let validate = cfg.train.eval_every > 0
                && (st.iteration.is_multiple_of(cfg.train.eval_every) || im.finished());
            if validate {
                let v = EvalSummary::of(&greedy_eval(
                    im.policy(),
                    &val,
                    &cfg.task,
                    cfg.train.val_tasks,
                )?);
                push_val(&mut extra, &v);
                best.offer(
                    &cfg,
                    &v,
                    im.policy(),
                    im.frames(),
                    st.iteration,
                    "imitation",
                )?;
                eprintln!(
                    "imitation iter {} frames {}: val success {:.3} spl {:.3} return {:.1} (agreement {:.3}, beta {:.2}, ce {:.3}, {:.0} fps)",
                    st.iteration,
                    st.frames,
                    v.success_rate,
                    v.spl,
                    v.mean_return,
                    st.student_agreement,
                    st.beta,
                    st.policy_loss,
                    sps
                );
                last_val = Some(v);
            }
            log.log(&imitation_record(&st, sps), &extra)?;
            if last_ckpt.elapsed().as_secs() >= cfg.train.checkpoint_secs {
                ckpt(&im, last_val.as_ref())?;
                last_ckpt = Instant::now();
            }
        }
        ckpt(&im, last_val.as_ref())?;
        imitation_frames = im.frames();
        if !im.finished() || !cfg.train.ppo {
            println!(
                "imitation: {} frames ({} iterations) in {:.0} s; best validation success {} spl {}; wrote {}",
                im.frames(),
                im.iterations(),
                t0.elapsed().as_secs_f64(),
                best.score.map_or("-".into(), |b| format!("{:.3}", b.0)),
                best.score.map_or("-".into(), |b| format!("{:.3}", b.1)),
                out.display()
            );
            return Ok(ExitCode::SUCCESS);
        }
        let (p, _) = im.into_parts();
        policy = Some(p);
    } else if let Some(i) = &imitation {
        imitation_frames = i.total_frames;
    }
    if !cfg.train.ppo {
        println!("nothing left to train in {}", out.display());
        return Ok(ExitCode::SUCCESS);
    }

    // Phase 2: recurrent PPO (from the imitated weights when phase 1 ran).
    let p = policy.take().unwrap_or_else(|| unreachable!());
    let mut trainer = if args.resume && saved_phase.as_deref() != Some("imitation") {
        let t = Trainer::resume(&last, p, make_env()?, device.clone())?;
        if let Some(f) = checkpoint::read_info(&last)?
            .extra
            .get("imitation_frames")
            .and_then(|f| f.parse().ok())
        {
            imitation_frames = f;
        }
        t
    } else {
        Trainer::new(cfg.ppo.clone(), p, make_env()?, device.clone())?
    };
    let ppo_extras = |v: Option<&EvalSummary>| {
        let mut e = extras(&cfg, v);
        e.insert("phase".into(), "ppo".into());
        e.insert("imitation_frames".into(), imitation_frames.to_string());
        e
    };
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
    let ppo_start = trainer.global_step();
    let imitation_session = session_steps;
    while !trainer.finished() && session_steps < stop_at {
        let stats = trainer.train_update()?;
        session_steps = imitation_session + (trainer.global_step() - ppo_start);
        let done = trainer.env().drain_finished();
        let sum = (!done.is_empty()).then(|| EvalSummary::of(&done));
        let total = imitation_frames + trainer.global_step();
        let mut extra = common_extra(trainer.env(), sum.as_ref(), t0, total, "ppo");
        let validate = cfg.train.eval_every > 0
            && (stats.update.is_multiple_of(cfg.train.eval_every)
                || trainer.finished()
                || session_steps >= stop_at);
        if validate {
            let v = EvalSummary::of(&greedy_eval(
                trainer.policy(),
                &val,
                &cfg.task,
                cfg.train.val_tasks,
            )?);
            push_val(&mut extra, &v);
            best.offer(&cfg, &v, trainer.policy(), total, stats.update, "ppo")?;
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
            trainer.save_checkpoint(&last, &ppo_extras(last_val.as_ref()))?;
            last_ckpt = Instant::now();
        }
    }
    trainer.save_checkpoint(&last, &ppo_extras(last_val.as_ref()))?;
    if !best_file.exists() {
        let v = last_val.unwrap_or_else(|| EvalSummary::of(&[]));
        best.score = None;
        best.offer(
            &cfg,
            &v,
            trainer.policy(),
            imitation_frames + trainer.global_step(),
            trainer.updates_done(),
            "ppo",
        )?;
    }
    bar.finish_and_clear();
    println!(
        "trained {} steps ({} imitation frames, {} PPO steps in {} updates) in {:.0} s; best validation success {} spl {}; wrote {}",
        imitation_frames + trainer.global_step(),
        imitation_frames,
        trainer.global_step(),
        trainer.updates_done(),
        t0.elapsed().as_secs_f64(),
        best.score.map_or("-".into(), |b| format!("{:.3}", b.0)),
        best.score.map_or("-".into(), |b| format!("{:.3}", b.1)),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The per-update chart values both phases log.
fn common_extra(
    env: &LocalVecEnv,
    sum: Option<&EvalSummary>,
    t0: Instant,
    total_steps: u64,
    phase: &str,
) -> Vec<(&'static str, Value)> {
    vec![
        ("charts/success_rate", opt(sum.map(|s| s.success_rate))),
        ("charts/spl", opt(sum.map(|s| s.spl))),
        ("charts/curriculum_stage", json!(env.curriculum_stage())),
        (
            "charts/curriculum_progress",
            json!(env.curriculum_progress()),
        ),
        ("charts/known_cells", json!(env.mean_known_cells())),
        ("charts/elapsed_s", json!(t0.elapsed().as_secs_f64())),
        ("charts/total_steps", json!(total_steps)),
        ("charts/phase", json!(phase)),
    ]
}

fn push_val(extra: &mut Vec<(&'static str, Value)>, v: &EvalSummary) {
    extra.push(("val/success_rate", json!(v.success_rate)));
    extra.push(("val/spl", json!(v.spl)));
    extra.push(("val/mean_return", json!(v.mean_return)));
}

/// An imitation iteration in the metrics log's update format: `losses/policy_loss` is the set
/// cross-entropy, `losses/value_loss` the warm-up value loss; PPO-only fields are NaN (null).
fn imitation_record(st: &ImitationStats, sps: f64) -> UpdateStats {
    let n = st.episodes.len();
    let mean = |f: &dyn Fn(&(f32, u32)) -> f32| {
        (n > 0).then(|| st.episodes.iter().map(f).sum::<f32>() / n as f32)
    };
    UpdateStats {
        update: st.iteration,
        global_step: st.frames,
        episodic_return: mean(&|e| e.0),
        episodic_length: mean(&|e| e.1 as f32),
        episodes: n,
        sps: sps as f32,
        learning_rate: st.learning_rate,
        value_loss: st.value_loss,
        policy_loss: st.policy_loss,
        entropy: f32::NAN,
        approx_kl: f32::NAN,
        clipfrac: f32::NAN,
        explained_variance: None,
    }
}
