//! `frontier-nav train frontier`: the frontier-selection global policy (DESIGN.md,
//! "Frontier-selection global policy"), trained in two stages.
//!
//! 1. **Imitation** of the nearest-frontier expert's choices: decisions from a `generate
//!    expert` directory (`--expert DIR`, or `[data]`'s, generated first when it has no
//!    manifest), behaviour cloning with [`fnav_learning::imitation`]; held-out top-1 agreement
//!    per epoch in `imitation.jsonl`; `imitation_last.safetensors` after every epoch and
//!    `imitation.safetensors` (the weights) at the end.
//! 2. **PPO fine-tuning** from the imitation weights on [`FrontierVecEnv`], whose return is
//!    minus the low-level steps to coverage (normalised): `metrics.jsonl` (CleanRL's names plus
//!    `charts/*` and the validation's `eval/*`), `last.safetensors` every
//!    `checkpoint.every_updates` updates and at the end.
//!
//! `best.safetensors` (the weights alone, with the task config in its metadata) is the best
//! policy on the validation seeds (`eval.seed ..`, inside 90000-99999, never an evaluation
//! seed): lowest mean low-level steps over the validation episodes, an uncovered episode
//! counting its whole budget. The imitation policy is validated first, so fine-tuning only
//! replaces it when it is better. `--resume` continues from whatever stage the run directory
//! reached, with its saved `config.toml`.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fnav_learning::adapters::frontier::{FrontierVecEnv, evaluate_explore, explore_summary};
use fnav_learning::adapters::global::resume_with_total;
use fnav_learning::default_device;
use fnav_learning::imitation::{Imitation, ImitationConfig};
use fnav_learning::metrics::MetricsLog;
use fnav_learning::nets::{FrontierPolicy, FrontierPolicyConfig};
use fnav_learning::ppo::{PpoConfig, Trainer, derive_seed, streams};
use fnav_mapping::{ExploreConfig, Replan};
use fnav_tasks::expert::{self, ExpertConfig};
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, ImitationSet};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

// The PPO stage checkpoints like `train global`.
use crate::train_global::CheckpointConfig;

/// Arguments of `train frontier`.
#[derive(clap::Args)]
pub struct Args {
    /// Run config (TOML; e.g. configs/frontier.toml). Without it, the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run directory (created; must not hold a run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from the stage and checkpoint it reached.
    #[arg(long)]
    resume: bool,
    /// Expert data directory (`generate expert` output); overrides `[data] dir`.
    #[arg(long)]
    expert: Option<PathBuf>,
}

/// Network settings; the canvas side and the candidate rows come from the task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Output channels of each 2x2 stride-2 conv layer (default: [16, 32, 32]).
    pub conv_channels: Vec<usize>,
    /// Width of the map embedding, candidate MLP and critic (default: 64).
    pub hidden: usize,
}

impl Default for NetConfig {
    fn default() -> Self {
        let d = FrontierPolicyConfig::default();
        NetConfig {
            conv_channels: d.conv_channels,
            hidden: d.hidden,
        }
    }
}

/// Where the expert data comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// Expert directory; relative paths are relative to the run directory (default: "expert").
    pub dir: PathBuf,
    /// Episodes to generate when `dir` has no manifest (default: 2000).
    pub episodes: u64,
    /// First env seed of the generated episodes; they must stay below 90000 (default: 0).
    pub seed: u64,
    /// Replan rule of the expert when generating (default: commit, the task's).
    pub replan: Replan,
    /// Read at most this many decisions, 0 for all (default: 0).
    pub max_decisions: usize,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            dir: PathBuf::from("expert"),
            episodes: 2000,
            seed: 0,
            replan: Replan::Commit,
            max_decisions: 0,
        }
    }
}

/// Periodic validation for `best.safetensors`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate every this many PPO updates, and after the last one (default: 10).
    pub every_updates: u64,
    /// First validation seed; seeds must stay in 90000..100000 (default: 90000).
    pub seed: u64,
    /// Validation episodes, one per seed (default: 200).
    pub episodes: u64,
    /// Episodes run in lock step for batched inference (default: 25).
    pub parallel: usize,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            every_updates: 10,
            seed: 90_000,
            episodes: 200,
            parallel: 25,
        }
    }
}

/// A `train frontier` run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontierTrainConfig {
    /// Environments stepped together in PPO (default: 16).
    pub num_envs: usize,
    /// The frontier-selection task (env, candidates, replan, budget, reward scale).
    pub task: FrontierTaskConfig,
    /// The network.
    pub net: NetConfig,
    /// Expert data for stage 1.
    pub data: DataConfig,
    /// Stage 1: behaviour cloning (epochs = 0 skips it).
    pub imitation: ImitationConfig,
    /// Stage 2: PPO (timesteps are decisions).
    pub ppo: PpoConfig,
    /// Skip PPO fine-tuning entirely (default: false).
    pub skip_ppo: bool,
    /// Validation for best.safetensors.
    pub eval: ValidationConfig,
    /// Checkpoints.
    pub checkpoint: CheckpointConfig,
}

impl Default for FrontierTrainConfig {
    fn default() -> Self {
        FrontierTrainConfig {
            num_envs: 16,
            task: FrontierTaskConfig::default(),
            net: NetConfig::default(),
            data: DataConfig::default(),
            imitation: ImitationConfig::default(),
            ppo: PpoConfig {
                total_timesteps: 100_000,
                learning_rate: 1e-4,
                num_steps: 32,
                num_minibatches: 4,
                update_epochs: 4,
                gamma: 1.0,
                gae_lambda: 0.95,
                clip_coef: 0.1,
                ent_coef: 0.001,
                ..PpoConfig::default()
            },
            skip_ppo: false,
            eval: ValidationConfig::default(),
            checkpoint: CheckpointConfig::default(),
        }
    }
}

impl FrontierTrainConfig {
    /// The network config for observations of this task.
    pub fn net_config(&self, side: usize) -> FrontierPolicyConfig {
        FrontierPolicyConfig {
            side,
            max_candidates: self.task.max_candidates,
            conv_channels: self.net.conv_channels.clone(),
            hidden: self.net.hidden,
            ..FrontierPolicyConfig::default()
        }
    }

    /// Checks every section; the message names the field.
    pub fn validate(&self) -> Result<()> {
        if self.num_envs == 0 || self.num_envs > 1024 {
            bail!("num_envs must be in 1..=1024, got {}", self.num_envs);
        }
        self.task.validate().context("[task]")?;
        self.net_config(40).validate().context("[net]")?;
        if self.imitation.epochs > 0 {
            self.imitation.validate().context("[imitation]")?;
        }
        self.ppo
            .validate_for(self.num_envs, false)
            .context("[ppo]")?;
        let d = &self.data;
        if d.episodes == 0 || d.seed.saturating_add(d.episodes) > 90_000 {
            bail!(
                "[data]: generated seeds {}..{} must lie below 90000 (validation seeds are \
                 90000-99999, evaluation seeds 100000 and above)",
                d.seed,
                d.seed.saturating_add(d.episodes)
            );
        }
        let e = &self.eval;
        if e.every_updates == 0 || self.checkpoint.every_updates == 0 {
            bail!("eval.every_updates and checkpoint.every_updates must be at least 1");
        }
        if e.episodes == 0 || e.parallel == 0 {
            bail!("eval.episodes and eval.parallel must be at least 1");
        }
        if e.seed < 90_000 || e.seed.saturating_add(e.episodes) > 100_000 {
            bail!(
                "eval: validation seeds {}..{} must lie in 90000..100000 (evaluation seeds are \
                 100000 and above, training seeds below 90000)",
                e.seed,
                e.seed.saturating_add(e.episodes)
            );
        }
        Ok(())
    }

    /// Reads and validates a TOML file; errors name the file.
    pub fn load(path: &Path) -> Result<Self> {
        let cfg: FrontierTrainConfig = crate::util::read_toml(path)?;
        cfg.validate()
            .with_context(|| format!("config {}", path.display()))?;
        Ok(cfg)
    }
}

/// A validation result: mean low-level steps over all episodes (uncovered ones count their
/// steps, at least the budget), covered count.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Validation {
    steps_mean: f64,
    covered: usize,
    episodes: usize,
}

fn validate_policy(policy: &FrontierPolicy, cfg: &FrontierTrainConfig) -> Result<Validation> {
    let e = &cfg.eval;
    let eps = evaluate_explore(policy, &cfg.task, e.seed..e.seed + e.episodes, e.parallel)?;
    let s = explore_summary(&eps);
    let steps_mean = eps.iter().map(|x| x.steps as f64).sum::<f64>() / eps.len().max(1) as f64;
    Ok(Validation {
        steps_mean,
        covered: s.covered,
        episodes: s.episodes,
    })
}

/// The metadata of a saved policy: task config, how and when it was made.
fn extras(
    cfg: &FrontierTrainConfig,
    net: &FrontierPolicyConfig,
    stage: &str,
    v: Option<&Validation>,
) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert(
        "task_config".into(),
        serde_json::to_string(&cfg.task).expect("serialisable"),
    );
    m.insert("task".into(), "frontier".into());
    m.insert("stage".into(), stage.into());
    m.insert(
        "policy_config".into(),
        serde_json::to_string(net).expect("serialisable"),
    );
    if let Some(v) = v {
        m.insert(
            "validation".into(),
            serde_json::to_string(v).expect("serialisable"),
        );
    }
    m
}

fn append_jsonl(path: &Path, v: &Value) -> Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    writeln!(f, "{v}").with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn bar(len: u64, unit: &str) -> indicatif::ProgressBar {
    let b = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(len)
    } else {
        indicatif::ProgressBar::hidden()
    };
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}}"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    b
}

fn say(b: &indicatif::ProgressBar, msg: String) {
    if std::io::stderr().is_terminal() {
        b.println(msg);
    } else {
        eprintln!("{msg}");
    }
}

/// The expert data directory: generated from `[data]` when it has no manifest yet.
fn expert_dir(cfg: &FrontierTrainConfig, out: &Path, flag: Option<&Path>) -> Result<PathBuf> {
    if let Some(d) = flag {
        if !d.join(expert::MANIFEST_FILE).exists() {
            bail!(
                "--expert {}: no {} there (run `frontier-nav generate expert` first)",
                d.display(),
                expert::MANIFEST_FILE
            );
        }
        return Ok(d.to_path_buf());
    }
    let dir = if cfg.data.dir.is_absolute() {
        cfg.data.dir.clone()
    } else {
        out.join(&cfg.data.dir)
    };
    if dir.join(expert::MANIFEST_FILE).exists() {
        return Ok(dir);
    }
    let ecfg = ExpertConfig {
        env: cfg.task.env.clone(),
        episodes: cfg.data.episodes,
        seed: cfg.data.seed,
        explore: ExploreConfig {
            replan: cfg.data.replan,
            max_steps: cfg.task.max_steps,
            coverage_threshold: cfg.task.coverage_threshold,
            view_size: cfg.task.view_size,
            record_curve: false,
            ..ExploreConfig::default()
        },
        ..ExpertConfig::default()
    };
    eprintln!(
        "generating {} expert episodes (seeds {}..{}) into {}",
        ecfg.episodes,
        ecfg.seed,
        ecfg.seed + ecfg.episodes,
        dir.display()
    );
    let t0 = Instant::now();
    let s = expert::generate(&ecfg, &dir, true, &|_| {})
        .with_context(|| format!("generating expert data into {}", dir.display()))?;
    eprintln!(
        "expert data: {} episodes, {} decisions, {:.1} s",
        s.counts.episodes,
        s.counts.decisions,
        t0.elapsed().as_secs_f64()
    );
    Ok(dir)
}

/// Runs `train frontier`.
pub fn run(args: Args) -> Result<ExitCode> {
    let out = &args.out;
    let config_path = out.join("config.toml");
    let imit_last = out.join("imitation_last.safetensors");
    let imit_final = out.join("imitation.safetensors");
    let last = out.join("last.safetensors");
    let best_path = out.join("best.safetensors");
    let best_json = out.join("best.json");

    let cfg = if args.resume {
        if args.config.is_some() {
            eprintln!(
                "note: --resume uses {}; --config is ignored",
                config_path.display()
            );
        }
        FrontierTrainConfig::load(&config_path)?
    } else {
        match &args.config {
            Some(p) => FrontierTrainConfig::load(p)?,
            None => FrontierTrainConfig::default(),
        }
    };
    if !args.resume && config_path.exists() {
        bail!(
            "{} already holds a run; pass --resume to continue it or choose another --out",
            out.display()
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let toml_text = toml::to_string_pretty(&cfg).context("encoding the resolved config")?;
    crate::util::write_atomic(&config_path, toml_text.as_bytes())?;

    let device = default_device();
    let side = FrontierTask::new(cfg.task.clone())?.layout().side;
    let net_cfg = cfg.net_config(side);
    let started = Instant::now();

    // The best validated policy so far (kept in best.json so a resumed run knows it).
    let mut best: Option<Validation> = std::fs::read_to_string(&best_json)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let offer = |policy: &FrontierPolicy,
                 stage: &str,
                 v: Validation,
                 best: &mut Option<Validation>|
     -> Result<bool> {
        let better = best.is_none_or(|b| v.steps_mean < b.steps_mean);
        if better {
            policy.save(&best_path, &extras(&cfg, &net_cfg, stage, Some(&v)))?;
            crate::util::write_atomic(&best_json, serde_json::to_string(&v)?.as_bytes())?;
            *best = Some(v);
        }
        Ok(better)
    };

    // Stage 1: imitation.
    let policy = if imit_final.exists() {
        eprintln!(
            "imitation: done before ({}), loading it",
            imit_final.display()
        );
        FrontierPolicy::load(&imit_final, &device)?
    } else if cfg.imitation.epochs == 0 {
        net_cfg.init(&device, derive_seed(cfg.imitation.seed, streams::NETWORK))?
    } else {
        let dir = expert_dir(&cfg, out, args.expert.as_deref())?;
        let t0 = Instant::now();
        let max = (cfg.data.max_decisions > 0).then_some(cfg.data.max_decisions);
        let data = ImitationSet::load(&dir, cfg.task.max_candidates, max)
            .with_context(|| format!("expert data {}", dir.display()))?;
        if data.layout.side != side {
            bail!(
                "expert data {}: canvas side {} but the task ({}) has {}",
                dir.display(),
                data.layout.side,
                cfg.task.env,
                side
            );
        }
        let mut run = if args.resume && imit_last.exists() {
            let r = Imitation::resume(&imit_last, cfg.imitation.clone(), &data, device.clone())?;
            eprintln!("imitation: resumed at epoch {}", r.epochs_done());
            r
        } else {
            let fresh = net_cfg.init(&device, derive_seed(cfg.imitation.seed, streams::NETWORK))?;
            Imitation::new(cfg.imitation.clone(), fresh, &data, device.clone())?
        };
        let (n_train, n_held) = run.split_sizes();
        eprintln!(
            "imitation: {} decisions ({} train, {} held out by episode), loaded in {:.1} s",
            data.len,
            n_train,
            n_held,
            t0.elapsed().as_secs_f64()
        );
        let per_epoch = run.batches_per_epoch() as u64;
        let b = bar(per_epoch * cfg.imitation.epochs as u64, "batches");
        b.set_position(per_epoch * run.epochs_done() as u64);
        while !run.finished() {
            let base = per_epoch * run.epochs_done() as u64;
            let st = run.train_epoch(&data, |k| b.set_position(base + k as u64))?;
            append_jsonl(
                &out.join("imitation.jsonl"),
                &json!({
                    "epoch": st.epoch,
                    "train/loss": st.train_loss,
                    "held_out/top1": st.held_out.top1,
                    "held_out/uniform": st.held_out.uniform,
                    "held_out/loss": st.held_out.loss,
                    "held_out/decisions": st.held_out.decisions,
                    "seconds": st.seconds,
                }),
            )?;
            say(
                &b,
                format!(
                    "imitation epoch {}: loss {:.4}, held-out top-1 {:.4} (uniform choice {:.4}) \
                     on {} decisions, {:.0} s",
                    st.epoch,
                    st.train_loss,
                    st.held_out.top1,
                    st.held_out.uniform,
                    st.held_out.decisions,
                    st.seconds
                ),
            );
            run.save_checkpoint(&imit_last, &extras(&cfg, &net_cfg, "imitation", None))?;
        }
        b.finish_and_clear();
        let a = run.held_out_agreement(&data);
        let mut ex = extras(&cfg, &net_cfg, "imitation", None);
        ex.insert("held_out_agreement".into(), serde_json::to_string(&a)?);
        run.policy().save(&imit_final, &ex)?;
        run.policy().clone()
    };
    if best.is_none() {
        let v = validate_policy(&policy, &cfg)?;
        let _ = offer(&policy, "imitation", v, &mut best)?;
        eprintln!(
            "validation of the imitation policy: mean {:.1} steps, {}/{} covered",
            v.steps_mean, v.covered, v.episodes
        );
    }

    // Stage 2: PPO fine-tuning.
    if cfg.skip_ppo {
        eprintln!("skip_ppo: done in {:.0} s", started.elapsed().as_secs_f64());
        return Ok(ExitCode::SUCCESS);
    }
    let env = FrontierVecEnv::new(&cfg.task, cfg.num_envs)?;
    let mut trainer = if args.resume && last.exists() {
        let t = resume_with_total(&last, cfg.ppo.total_timesteps, policy, env, device.clone())?;
        eprintln!(
            "ppo: resumed {} at update {}, global_step {}",
            last.display(),
            t.updates_done(),
            t.global_step()
        );
        t
    } else {
        Trainer::new(cfg.ppo.clone(), policy, env, device.clone())?
    };
    let mut log = MetricsLog::open(out.join("metrics.jsonl"))?;
    let total = trainer.num_updates() * cfg.ppo.batch_size(cfg.num_envs) as u64;
    let b = bar(total, "decisions");
    b.set_position(trainer.global_step());
    let (mut ended0, mut covered0, mut csteps0) = (0u64, 0u64, 0u64);
    while !trainer.finished() {
        let stats = trainer.train_update()?;
        let u = stats.update;
        let env = trainer.env();
        let (ended, covered) = (env.episodes_ended - ended0, env.episodes_covered - covered0);
        let csteps = env.covered_steps - csteps0;
        (ended0, covered0, csteps0) = (env.episodes_ended, env.episodes_covered, env.covered_steps);
        let mut extra: Vec<(&str, Value)> = vec![
            ("charts/episodes_ended", json!(ended)),
            ("charts/episodes_covered", json!(covered)),
            (
                "charts/covered_steps_mean",
                if covered > 0 {
                    json!(csteps as f64 / covered as f64)
                } else {
                    Value::Null
                },
            ),
        ];
        let finishing = trainer.finished();
        if u.is_multiple_of(cfg.eval.every_updates) || finishing {
            let t0 = Instant::now();
            let v = validate_policy(trainer.policy(), &cfg)?;
            let is_best = offer(trainer.policy(), "ppo", v, &mut best)?;
            extra.push(("eval/steps_mean", json!(v.steps_mean)));
            extra.push(("eval/covered", json!(v.covered)));
            extra.push(("eval/seconds", json!(t0.elapsed().as_secs_f64())));
            say(
                &b,
                format!(
                    "update {u}: validation mean {:.1} steps, {}/{} covered{}",
                    v.steps_mean,
                    v.covered,
                    v.episodes,
                    if is_best { " (best)" } else { "" }
                ),
            );
        }
        log.log(&stats, &extra)?;
        if u.is_multiple_of(cfg.checkpoint.every_updates) || finishing {
            trainer.save_checkpoint(&last, &extras(&cfg, &net_cfg, "ppo", None))?;
        }
        b.set_position(stats.global_step);
        let msg = format!(
            "| {:.0} SPS | return {} | {covered}/{ended} covered",
            stats.sps,
            stats
                .episodic_return
                .map_or("-".into(), |r| format!("{r:.3}"))
        );
        b.set_message(msg.clone());
        if !std::io::stderr().is_terminal() && (u.is_multiple_of(10) || finishing) {
            eprintln!("update {u} step {} {msg}", stats.global_step);
        }
    }
    b.finish_and_clear();
    eprintln!(
        "done in {:.0} s; best validation {}",
        started.elapsed().as_secs_f64(),
        best.map_or("-".into(), |v| format!(
            "mean {:.1} steps, {}/{} covered",
            v.steps_mean, v.covered, v.episodes
        ))
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        FrontierTrainConfig::default().validate().unwrap();
        assert!(toml::from_str::<FrontierTrainConfig>("[imitation]\nepochz = 1\n").is_err());
        let bad = FrontierTrainConfig {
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
        let bad = FrontierTrainConfig {
            data: DataConfig {
                seed: 89_999,
                episodes: 2,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("below 90000")
        );
    }
}
