//! `frontier-nav train global`: PPO on the global frontier-proposal task (DESIGN.md, "Global
//! policy task"), the paper's MLP actor and critic.
//!
//! A run directory holds `config.toml` (the resolved config: defaults, then the TOML file, then
//! `--seed` / `--total-steps`), `metrics.jsonl` (one line per update, CleanRL's names plus the
//! task's `charts/*` and the validation's `eval/*`), `last.safetensors` (every
//! `checkpoint.every_updates` updates and at the end) and `best.safetensors` (the best
//! validation result so far on validation seeds 90000-99999 under the paper's protocol with a
//! smaller proposal budget, in the modes `eval.mode` names; ranked by the fewest episodes
//! covered in any of those modes, then the total, then mean reward: see [`Validation::score`]),
//! and at the end
//! `best_policy.safetensors` (the best network alone, for `eval global` and assets/). PPO timesteps
//! are proposals. `--resume` continues from `last.safetensors` with the saved `config.toml`
//! (a larger `--total-steps` extends a run); episodes restart from a derived seed
//! (the env does not save its state).
//!
//! With `net.log_std_final`, the Gaussian's log-std is a schedule rather than a parameter
//! (see [`NetConfig::log_std_final`]); `perf/*` in the metrics says where the time went
//! (inference, env steps, updates, validation; cumulative seconds of the session).

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fnav_learning::adapters::global::{
    Budget, Choice, GlobalVecEnv, ProtocolSummary, VALIDATION_SEED, evaluate, export_policy,
    resume_with_total,
};
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::burn::module::Param;
use fnav_learning::burn::tensor::Tensor;
use fnav_learning::env::ActionSpace;
use fnav_learning::metrics::MetricsLog;
use fnav_learning::nets::{MlpPolicy, MlpPolicyConfig};
use fnav_learning::ppo::{PpoConfig, Trainer, UpdateStats, derive_seed, streams};
use fnav_learning::{checkpoint, default_device};
use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Arguments of `train global`.
#[derive(clap::Args)]
pub struct Args {
    /// Run config (TOML; e.g. configs/global_sparse.toml). Without it, the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run directory (created; must not hold a run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its last.safetensors and config.toml.
    #[arg(long)]
    resume: bool,
    /// Proposals to train for in total (overrides ppo.total_timesteps; may extend a resumed run).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Master seed (overrides ppo.seed; not allowed with --resume).
    #[arg(long)]
    seed: Option<u64>,
}

/// How a learned policy acts during evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The Gaussian mean.
    Deterministic,
    /// A draw from the policy's Gaussian (seeded).
    Sampled,
}

impl Mode {
    /// The agent's mode.
    pub fn act_mode(self) -> ActMode {
        match self {
            Mode::Deterministic => ActMode::Deterministic,
            Mode::Sampled => ActMode::Sample,
        }
    }

    /// The name printed in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Deterministic => "deterministic",
            Mode::Sampled => "sampled",
        }
    }
}

/// Network settings: the paper's MLP, separate actor and critic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Hidden layer widths of actor and critic (default: [64, 64]).
    pub hidden: Vec<usize>,
    /// Initial log standard deviation of the Gaussian head (default: 0.0).
    pub init_log_std: f32,
    /// When set, the Gaussian's state-independent log-std is not learned: it is annealed
    /// linearly from `init_log_std` at the first update to this value at the last. Why: a
    /// learned log-std stays wide on this task, and the mean of a wide policy is a poor policy
    /// (DESIGN.md: a deterministic polar policy repeats its wasted proposals to the cap).
    /// With the spread annealed away, the sampled actions converge on the mean, so the returns
    /// PPO optimises become those of the mean action, the deterministic mode's (default: none,
    /// learned).
    pub log_std_final: Option<f32>,
    /// Fraction of the run over which `log_std_final` is reached; the log-std then stays
    /// there, so the narrow policy still trains while the learning rate is high (default: 1,
    /// the whole run).
    pub log_std_anneal_frac: f32,
    /// Log-std added per consecutive stalled proposal, read from the observation's streak
    /// (needs `task.waste_streak`; counts up to 32), capped at `streak_log_std_max`. `ln 2`
    /// (0.693) doubles the spread with every repeat. Why: a deterministic policy fails by
    /// repeating a stalled proposal, and a narrow policy cannot find a way out there; a wide one
    /// can, and PPO then moves the *mean* of such states off the loop. The mean ignores the
    /// spread, so the deterministic mode is the policy's mean as always. Measured: worse in
    /// both modes at ln 2 and 0.35 (README) (default: 0, off).
    pub streak_log_std: f32,
    /// Cap of the streak-widened log-std (default: 0, a standard deviation of 1).
    pub streak_log_std_max: f32,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            hidden: vec![64, 64],
            init_log_std: 0.0,
            log_std_final: None,
            log_std_anneal_frac: 1.0,
            streak_log_std: 0.0,
            streak_log_std_max: 0.0,
        }
    }
}

impl NetConfig {
    /// The MLP config for observations of `obs_dim` values and the polar action; with
    /// `streak_log_std`, the log-std reads the streak's saturating value `min(k, 32) / 32`, the
    /// observation's last value when the task has `waste_streak`.
    pub fn mlp(&self, obs_dim: usize) -> MlpPolicyConfig {
        let streak = self.streak_log_std != 0.0;
        MlpPolicyConfig {
            obs_dim,
            action_space: ActionSpace::Continuous { dim: 2 },
            hidden: self.hidden.clone(),
            init_log_std: self.init_log_std,
            log_std_input: streak.then(|| obs_dim.saturating_sub(1)),
            log_std_gain: 32.0 * self.streak_log_std,
            log_std_max: self.streak_log_std_max,
        }
    }

    /// The scheduled log-std for update `update` (0-based) of `num_updates`, if annealed.
    pub fn scheduled_log_std(&self, update: u64, num_updates: u64) -> Option<f32> {
        self.log_std_final.map(|end| {
            let frac = if num_updates > 1 {
                (update.min(num_updates - 1) as f64 / (num_updates - 1) as f64) as f32
            } else {
                1.0
            };
            let frac = (frac / self.log_std_anneal_frac).min(1.0);
            self.init_log_std + (end - self.init_log_std) * frac
        })
    }
}

/// Sets the Gaussian's log-std of `policy` to `value` in every dimension, as a constant
/// (no gradient, so Adam and the gradient-norm clipping never see it).
fn set_log_std(policy: &mut MlpPolicy, value: f32) {
    if let Some(p) = &mut policy.log_std {
        let t = p.val();
        let fixed = Tensor::<1>::full([t.dims()[0]], value, &t.device());
        *p = Param::from_tensor(fixed).set_require_grad(false);
    }
}

/// Which modes validation runs; best.safetensors ranks by [`Validation::score`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValidationMode {
    /// Seeded draws from the policy.
    Sampled,
    /// The Gaussian mean.
    Deterministic,
    /// Both, so the kept checkpoint is good in both modes (DESIGN.md reports both).
    Both,
}

impl ValidationMode {
    fn modes(self) -> &'static [Mode] {
        match self {
            ValidationMode::Sampled => &[Mode::Sampled],
            ValidationMode::Deterministic => &[Mode::Deterministic],
            ValidationMode::Both => &[Mode::Sampled, Mode::Deterministic],
        }
    }
}

/// Periodic validation for `best.safetensors` (never on evaluation seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate every this many updates, and after the last one (default: 10).
    pub every_updates: u64,
    /// First validation seed; seeds must stay in 90000..100000 (default: 90000).
    pub seed: u64,
    /// Proposal budget of the paper's protocol, per mode (default: 2000).
    pub proposals: u64,
    /// How the policy acts (default: sampled).
    pub mode: ValidationMode,
    /// Episodes run in lock step for batched inference (default: 8).
    pub parallel: usize,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            every_updates: 10,
            seed: VALIDATION_SEED,
            proposals: 2000,
            mode: ValidationMode::Sampled,
            parallel: 8,
        }
    }
}

/// One validation: the protocol's summary per mode run.
#[derive(Clone, Debug)]
pub struct Validation {
    /// `(mode, summary)` for each mode of [`ValidationMode`].
    pub results: Vec<(Mode, ProtocolSummary)>,
}

impl Validation {
    /// The ranking key, larger is better: the fewest episodes covered by any mode (a policy
    /// must be good in every mode validated), then the total covered, then the summed mean
    /// rewards.
    pub fn score(&self) -> (usize, usize, f64) {
        let covered = self.results.iter().map(|(_, s)| s.episodes_covered);
        (
            covered.clone().min().unwrap_or(0),
            covered.sum(),
            self.results.iter().map(|(_, s)| s.mean_reward).sum(),
        )
    }

    /// The JSON kept in checkpoints (`best_validation`) and logged.
    fn to_json(&self, update: u64) -> Value {
        let (min, total, reward) = self.score();
        let mut v = json!({ "update": update, "score": [min, total, reward] });
        for (mode, s) in &self.results {
            v[mode.name()] = json!({
                "episodes_covered": s.episodes_covered,
                "mean_reward": s.mean_reward,
                "proposals": s.proposals,
                "proposals_per_episode_mean": s.proposals_per_episode_mean,
            });
        }
        v
    }
}

/// The score of a `best_validation` JSON: `score` when present, else the single-mode fields
/// that runs before multi-mode validation wrote.
fn score_of(v: &Value) -> (usize, usize, f64) {
    if let Some(a) = v["score"].as_array() {
        let n = |i: usize| a.get(i).and_then(Value::as_u64).unwrap_or(0) as usize;
        return (n(0), n(1), a.get(2).and_then(Value::as_f64).unwrap_or(0.0));
    }
    let c = v["episodes_covered"].as_u64().unwrap_or(0) as usize;
    (c, c, v["mean_reward"].as_f64().unwrap_or(0.0))
}

/// Checkpointing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CheckpointConfig {
    /// Write last.safetensors every this many updates, and after the last one (default: 10).
    pub every_updates: u64,
}

impl Default for CheckpointConfig {
    fn default() -> Self {
        CheckpointConfig { every_updates: 10 }
    }
}

/// A `train global` run: everything that decides what is trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalTrainConfig {
    /// Environments stepped together (default: 8).
    pub num_envs: usize,
    /// The task (reward, frame, r_max, ...).
    pub task: GlobalConfig,
    /// PPO (timesteps are proposals).
    pub ppo: PpoConfig,
    /// The network.
    pub net: NetConfig,
    /// Validation for best.safetensors.
    pub eval: ValidationConfig,
    /// Checkpoints.
    pub checkpoint: CheckpointConfig,
}

impl Default for GlobalTrainConfig {
    fn default() -> Self {
        GlobalTrainConfig {
            num_envs: 8,
            task: GlobalConfig::default(),
            ppo: PpoConfig {
                num_steps: 256,
                learning_rate: 3e-4,
                ent_coef: 0.0,
                ..PpoConfig::default()
            },
            net: NetConfig::default(),
            eval: ValidationConfig::default(),
            checkpoint: CheckpointConfig::default(),
        }
    }
}

impl GlobalTrainConfig {
    /// Checks every section; the message names the field.
    pub fn validate(&self) -> Result<()> {
        if self.num_envs == 0 || self.num_envs > 1024 {
            bail!("num_envs must be in 1..=1024, got {}", self.num_envs);
        }
        self.task.validate().context("[task]")?;
        self.ppo
            .validate_for(self.num_envs, false)
            .context("[ppo]")?;
        self.net.mlp(1).validate().context("[net]")?;
        if !(self.net.log_std_anneal_frac > 0.0 && self.net.log_std_anneal_frac <= 1.0) {
            bail!(
                "[net] log_std_anneal_frac must lie in (0, 1], got {}",
                self.net.log_std_anneal_frac
            );
        }
        if self.net.streak_log_std != 0.0 && !self.task.waste_streak {
            bail!("[net] streak_log_std reads the streak: it needs [task] waste_streak = true");
        }
        let e = &self.eval;
        if e.every_updates == 0 || self.checkpoint.every_updates == 0 {
            bail!("eval.every_updates and checkpoint.every_updates must be at least 1");
        }
        if e.proposals == 0 || e.parallel == 0 {
            bail!("eval.proposals and eval.parallel must be at least 1");
        }
        if e.seed < VALIDATION_SEED || e.seed + e.proposals > 100_000 {
            bail!(
                "eval: validation seeds {}..{} must lie in 90000..100000 (evaluation seeds are \
                 100000 and above, training seeds below 90000)",
                e.seed,
                e.seed + e.proposals
            );
        }
        Ok(())
    }

    /// Reads and validates a TOML file; errors name the file.
    pub fn load(path: &Path) -> Result<Self> {
        let cfg: GlobalTrainConfig = crate::util::read_toml(path)?;
        cfg.validate()
            .with_context(|| format!("config {}", path.display()))?;
        Ok(cfg)
    }
}

/// Checkpoint extras: what `eval global` needs to rebuild the network and the task.
fn extras(
    cfg: &GlobalTrainConfig,
    obs_dim: usize,
    best: Option<&Value>,
) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert(
        "policy_config".into(),
        serde_json::to_string(&cfg.net.mlp(obs_dim)).expect("serialisable"),
    );
    m.insert(
        "task_config".into(),
        serde_json::to_string(&cfg.task).expect("serialisable"),
    );
    m.insert("task".into(), "global".into());
    if let Some(b) = best {
        m.insert("best_validation".into(), b.to_string());
    }
    m
}

/// Runs the protocol on `policy` with the agent (used for validation and by `eval global`).
pub fn evaluate_policy(
    policy: &MlpPolicy,
    task: &GlobalConfig,
    seed: u64,
    budget: Budget,
    parallel: usize,
    mode: Mode,
    rng_seed: u64,
) -> Result<ProtocolSummary> {
    let mut agent = Agent::new(policy, parallel);
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut acted = Acted::default();
    let summary = evaluate(task, seed, budget, parallel, |obs, starts, out| {
        agent.act(obs, starts, None, mode.act_mode(), &mut rng, &mut acted);
        for (k, c) in out.iter_mut().enumerate() {
            *c = Choice::Polar(acted.continuous[2 * k], acted.continuous[2 * k + 1]);
        }
    })?;
    Ok(summary)
}

/// Validates `policy` in every mode of `cfg.eval` (seeds from `cfg.eval.seed`, never
/// evaluation seeds).
pub fn validate_policy(policy: &MlpPolicy, cfg: &GlobalTrainConfig) -> Result<Validation> {
    let mut results = Vec::new();
    for &mode in cfg.eval.mode.modes() {
        let s = evaluate_policy(
            policy,
            &cfg.task,
            cfg.eval.seed,
            Budget::Proposals(cfg.eval.proposals),
            cfg.eval.parallel,
            mode,
            derive_seed(cfg.ppo.seed, 11),
        )?;
        results.push((mode, s));
    }
    Ok(Validation { results })
}

/// Runs `train global`.
pub fn run(args: Args) -> Result<ExitCode> {
    let out = &args.out;
    let config_path = out.join("config.toml");
    let last = out.join("last.safetensors");
    let best_path = out.join("best.safetensors");

    // Resolve the config and check everything before writing anything.
    let mut cfg = if args.resume {
        if args.seed.is_some() {
            bail!(
                "--seed cannot change a resumed run (its seed is in {})",
                config_path.display()
            );
        }
        if args.config.is_some() {
            eprintln!(
                "note: --resume uses {}; --config is ignored",
                config_path.display()
            );
        }
        GlobalTrainConfig::load(&config_path)?
    } else {
        match &args.config {
            Some(p) => GlobalTrainConfig::load(p)?,
            None => GlobalTrainConfig::default(),
        }
    };
    if let Some(s) = args.seed {
        cfg.ppo.seed = s;
    }
    if let Some(t) = args.total_steps {
        cfg.ppo.total_timesteps = t;
    }
    cfg.validate().context("after the command-line overrides")?;
    if !args.resume && (config_path.exists() || last.exists()) {
        bail!(
            "{} already holds a run; pass --resume to continue it or choose another --out",
            out.display()
        );
    }

    let device = default_device();
    let env = GlobalVecEnv::new(&cfg.task, cfg.num_envs)?;
    let obs_dim = GlobalTask::new(cfg.task.clone())?.obs_layout().len();
    let net = cfg.net.mlp(obs_dim);
    let template = net.init(&device, derive_seed(cfg.ppo.seed, streams::NETWORK))?;
    // The best validation so far: its score and its JSON.
    let mut best: Option<((usize, usize, f64), Value)> = None;
    let mut trainer = if args.resume {
        let info = checkpoint::read_info(&last)?;
        if let Some(b) = info.extra.get("best_validation") {
            let v: Value = serde_json::from_str(b)
                .with_context(|| format!("{}: best_validation", last.display()))?;
            best = Some((score_of(&v), v));
        }
        let t = resume_with_total(
            &last,
            cfg.ppo.total_timesteps,
            template,
            env,
            device.clone(),
        )?;
        eprintln!(
            "resumed {} at update {}, global_step {}",
            last.display(),
            t.updates_done(),
            t.global_step()
        );
        t
    } else {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        Trainer::new(cfg.ppo.clone(), template, env, device.clone())?
    };
    let toml_text = toml::to_string_pretty(&cfg).context("encoding the resolved config")?;
    crate::util::write_atomic(&config_path, toml_text.as_bytes())?;
    let mut log = MetricsLog::open(out.join("metrics.jsonl"))?;

    let total = trainer.num_updates() * cfg.ppo.batch_size(cfg.num_envs) as u64;
    let tty = std::io::stderr().is_terminal();
    let bar = if tty {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} proposals {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_position(trainer.global_step());

    let started = Instant::now();
    let (mut ended0, mut covered0, mut steps0) = (0u64, 0u64, 0u64);
    let steps_start = trainer.env().low_level_steps;
    let mut last_return: Option<f32> = None;
    let mut validation_seconds = 0.0f64;
    while !trainer.finished() {
        let scheduled = cfg
            .net
            .scheduled_log_std(trainer.updates_done(), trainer.num_updates());
        if let Some(ls) = scheduled {
            set_log_std(trainer.policy_mut(), ls);
        }
        let stats: UpdateStats = trainer.train_update()?;
        let u = stats.update;
        let env = trainer.env();
        let (ended, covered) = (env.episodes_ended - ended0, env.episodes_covered - covered0);
        let steps = env.low_level_steps - steps0;
        (ended0, covered0, steps0) = (
            env.episodes_ended,
            env.episodes_covered,
            env.low_level_steps,
        );
        let elapsed = started.elapsed().as_secs_f64().max(1e-9);
        let tm = trainer.timings();
        let mut extra: Vec<(String, Value)> = vec![
            // Cumulative seconds of this session: where the training time goes.
            ("perf/inference_seconds".into(), json!(tm.inference)),
            ("perf/env_seconds".into(), json!(tm.env)),
            ("perf/update_seconds".into(), json!(tm.update)),
            ("perf/validation_seconds".into(), json!(validation_seconds)),
            ("charts/episodes_covered".into(), json!(covered)),
            ("charts/episodes_ended".into(), json!(ended)),
            ("charts/low_level_steps".into(), json!(steps)),
            (
                "charts/low_level_SPS".into(),
                json!(((env.low_level_steps - steps_start) as f64 / elapsed) as f32),
            ),
        ];
        if let Some(ls) = scheduled {
            extra.push(("charts/log_std".into(), json!(ls)));
        }
        if stats.episodic_return.is_some() {
            last_return = stats.episodic_return;
        }
        let finishing = trainer.finished();
        if u.is_multiple_of(cfg.eval.every_updates) || finishing {
            let t0 = Instant::now();
            let val = validate_policy(trainer.policy(), &cfg)?;
            for (mode, s) in &val.results {
                // The first mode keeps the old `eval/*` names; others are prefixed by mode.
                let key = |k: &str| {
                    if *mode == val.results[0].0 {
                        format!("eval/{k}")
                    } else {
                        format!("eval/{}/{k}", mode.name())
                    }
                };
                extra.push((key("episodes_covered"), json!(s.episodes_covered)));
                extra.push((key("mean_reward"), json!(s.mean_reward)));
                extra.push((
                    key("proposals_per_episode_mean"),
                    json!(s.proposals_per_episode_mean),
                ));
            }
            extra.push(("eval/seconds".into(), json!(t0.elapsed().as_secs_f64())));
            validation_seconds += t0.elapsed().as_secs_f64();
            let score = val.score();
            let is_best = best.as_ref().is_none_or(|(b, _)| score > *b);
            let v = val.to_json(u);
            if is_best {
                trainer.save_checkpoint(&best_path, &extras(&cfg, obs_dim, Some(&v)))?;
                best = Some((score, v.clone()));
            }
            let per_mode: Vec<String> = val
                .results
                .iter()
                .map(|(m, s)| {
                    format!(
                        "{} {} covered, mean reward {:.3}",
                        m.name(),
                        s.episodes_covered,
                        s.mean_reward
                    )
                })
                .collect();
            let msg = format!(
                "update {u}: validation {}{}",
                per_mode.join("; "),
                if is_best { " (best)" } else { "" }
            );
            if tty {
                bar.println(msg);
            } else {
                eprintln!("{msg}");
            }
        }
        let fields: Vec<(&str, Value)> =
            extra.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        log.log(&stats, &fields)?;
        if u.is_multiple_of(cfg.checkpoint.every_updates) || finishing {
            let b = best.as_ref().map(|(_, v)| v);
            trainer.save_checkpoint(&last, &extras(&cfg, obs_dim, b))?;
        }
        bar.set_position(stats.global_step);
        let msg = format!(
            "| {:.0} SPS | return {} | {covered}/{ended} covered",
            stats.sps,
            last_return.map_or("-".into(), |r| format!("{r:.3}"))
        );
        bar.set_message(msg.clone());
        if !tty && (u.is_multiple_of(10) || finishing) {
            eprintln!("update {u} step {} {msg}", stats.global_step);
        }
    }
    bar.finish_and_clear();
    if !best_path.exists() {
        trainer.save_checkpoint(&best_path, &extras(&cfg, obs_dim, None))?;
    }
    // The best network alone (no optimiser or trainer state): small enough to ship in assets/.
    export_policy(&best_path, &out.join("best_policy.safetensors"))?;
    eprintln!(
        "done: {} proposals in {:.0} s; {}",
        trainer.global_step(),
        started.elapsed().as_secs_f64(),
        best.map_or("no validation".into(), |(_, v)| format!(
            "best validation {v}"
        ))
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_unknown_keys_fail() {
        GlobalTrainConfig::default().validate().unwrap();
        assert!(toml::from_str::<GlobalTrainConfig>("[ppo]\nlerning_rate = 1.0\n").is_err());
        let c: GlobalTrainConfig =
            toml::from_str("num_envs = 4\n[task]\nreward = \"dense\"\n").unwrap();
        assert_eq!(c.num_envs, 4);
        let bad = GlobalTrainConfig {
            eval: ValidationConfig {
                seed: 100_000,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("validation seeds")
        );
    }

    #[test]
    fn validation_ranks_by_the_worse_mode_and_reads_old_records() {
        let summary = |covered: usize, reward: f64| ProtocolSummary {
            proposals: 100,
            episodes_covered: covered,
            mean_reward: reward,
            proposals_per_episode_mean: 0.0,
            used_per_episode_mean: 0.0,
            steps_per_episode_mean: 0.0,
            episodes: Vec::new(),
        };
        let v = |s: usize, d: usize| Validation {
            results: vec![
                (Mode::Sampled, summary(s, 0.9)),
                (Mode::Deterministic, summary(d, 0.95)),
            ],
        };
        // 40 sampled / 5 deterministic beats 90 / 1: the worse mode decides first.
        assert!(v(40, 5).score() > v(90, 1).score());
        assert!(v(40, 5).score() > v(30, 5).score());
        assert_eq!(score_of(&v(40, 5).to_json(3)), v(40, 5).score());
        let old = json!({"episodes_covered": 12, "mean_reward": 0.8, "update": 5});
        assert_eq!(score_of(&old), (12, 12, 0.8));
    }

    #[test]
    fn the_log_std_schedule_reaches_its_end_at_the_anneal_fraction_and_stays() {
        let net = |frac: f32| NetConfig {
            init_log_std: 0.0,
            log_std_final: Some(-3.0),
            log_std_anneal_frac: frac,
            ..Default::default()
        };
        // 11 updates: update u is u/10 of the way.
        for u in 0..11u64 {
            let whole = net(1.0).scheduled_log_std(u, 11).unwrap();
            assert!(
                (whole - (-0.3 * u as f32)).abs() < 1e-6,
                "update {u}: {whole}"
            );
            let half = net(0.5).scheduled_log_std(u, 11).unwrap();
            let want = -3.0 * (u as f32 / 5.0).min(1.0);
            assert!((half - want).abs() < 1e-6, "update {u}: {half} vs {want}");
        }
        assert_eq!(NetConfig::default().scheduled_log_std(3, 11), None);
        let bad = GlobalTrainConfig {
            net: net(0.0),
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("log_std_anneal_frac")
        );
    }

    /// Every shipped `configs/` file loads and validates with the loader its command uses.
    #[test]
    fn every_shipped_config_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let loaded = if name.starts_with("global_") {
                GlobalTrainConfig::load(&path).map(|_| ())
            } else if name.starts_with("local_") {
                crate::train_local::TrainLocalConfig::load(&path).map(|_| ())
            } else if name.starts_with("frontier") {
                crate::train_frontier::FrontierTrainConfig::load(&path).map(|_| ())
            } else {
                panic!("{name}: no loader for this config")
            };
            loaded.unwrap_or_else(|e| panic!("{name}: {e:#}"));
            seen += 1;
        }
        assert!(seen >= 10, "only {seen} configs in {}", dir.display());
    }
}
