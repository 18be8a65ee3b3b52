//! `train frontier`: the frontier-selection global policy (DESIGN.md,
//! "Frontier-selection global policy"), trained in two stages.
//!
//! 1. **Imitation** of the nearest-frontier expert's choices: decisions from a `generate
//!    expert` directory (`--expert DIR`, or `[data]`'s, generated first when it has no
//!    manifest), behaviour cloning with [`super::imitation`]; held-out top-1 agreement
//!    per epoch in `imitation.jsonl`; `imitation_last.safetensors` after every epoch and
//!    `imitation.safetensors` (the weights) at the end.
//! 2. **PPO fine-tuning** from the imitation weights on [`FrontierVecEnv`](super::eval::FrontierVecEnv), whose return is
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

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fnav_learning::default_device;
use fnav_learning::nets::{FrontierPolicy, FrontierPolicyConfig};
use fnav_learning::ppo::{Trainer, derive_seed, resume_with_total, streams};
use fnav_mapping::ExploreConfig;
use fnav_tasks::expert::{self, ExpertConfig};
use fnav_tasks::frontier_task::{FrontierTask, ImitationSet, RowLayout};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::config::FrontierTrainConfig;
use super::eval::{evaluate_explore, explore_summary, frontier_env};
use super::imitation::Imitation;
use super::meta::FrontierMeta;
use crate::error::ResultExt;
use crate::run::{RunConfig, RunOptions, TrainingRun, write_atomic};
use crate::{Result, bail};

/// A validation result: mean low-level steps over all episodes (uncovered ones count their
/// steps, at least the budget), covered count.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// Mean low-level steps over all episodes.
    pub steps_mean: f64,
    /// Covered episodes.
    pub covered: usize,
    /// Episodes run.
    pub episodes: usize,
}

/// Validates `policy` on `cfg.eval`'s seeds (never evaluation seeds).
pub fn validate_policy(policy: &FrontierPolicy, cfg: &FrontierTrainConfig) -> Result<Validation> {
    let e = &cfg.eval;
    let eps = evaluate_explore(policy, &cfg.task, e.seed, e.episodes, e.parallel)?;
    let s = explore_summary(&eps);
    let steps_mean = eps.iter().map(|x| x.steps as f64).sum::<f64>() / eps.len().max(1) as f64;
    Ok(Validation {
        steps_mean,
        covered: s.covered,
        episodes: s.episodes,
    })
}

/// The metadata of a saved policy of this run.
fn meta(
    cfg: &FrontierTrainConfig,
    net: &FrontierPolicyConfig,
    stage: &str,
    v: Option<&Validation>,
) -> FrontierMeta {
    FrontierMeta {
        task: cfg.task.clone(),
        policy: net.clone(),
        stage: stage.into(),
        validation: v.map(|v| serde_json::to_string(v).expect("serialisable")),
        held_out_agreement: None,
    }
}

/// `x` with `digits` decimals, or `-` when it is not a number.
fn finite_or_dash(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "-".into()
    }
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

/// `--expert DIR` must hold a `generate expert` dataset.
fn check_expert_flag(d: &Path) -> Result<()> {
    if !d.join(expert::MANIFEST_FILE).exists() {
        bail!(
            "--expert {}: no {} there (run `frontier-nav generate expert` first)",
            d.display(),
            expert::MANIFEST_FILE
        );
    }
    Ok(())
}

/// The expert data directory: generated from `[data]` when it has no manifest yet.
fn expert_dir(cfg: &FrontierTrainConfig, out: &Path, flag: Option<&Path>) -> Result<PathBuf> {
    if let Some(d) = flag {
        // Checked by `check_expert_flag` before the run folder was written.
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
    // Data is generated only inside the run folder: an absolute `[data] dir` must already hold
    // a dataset, so a typo never creates folders elsewhere on disk (issue 16).
    if cfg.data.dir.is_absolute() {
        bail!(
            "[data] dir = {}: no {} there; an absolute dir must hold expert data already \
             (`frontier-nav generate expert`), data is generated only inside the run folder \
             (a relative dir)",
            dir.display(),
            expert::MANIFEST_FILE
        );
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

/// Runs `train frontier` (see the module docs); `expert` is an existing expert directory to
/// imitate instead of `[data]`'s; `opts.total_steps` replaces the PPO stage's decisions.
pub fn train(opts: &RunOptions, expert: Option<&Path>) -> Result<()> {
    let (training, mut cfg) = TrainingRun::open::<FrontierTrainConfig>(opts, &["config.toml"])?;
    // The PPO stage's decisions (what `bench train --trainer frontier` shortens).
    if let Some(t) = opts.total_steps {
        cfg.ppo.total_timesteps = t;
        cfg.validate().context("after the total-steps override")?;
    }
    let out = training.dir().to_path_buf();
    let out = &out;
    let imit_last = out.join("imitation_last.safetensors");
    let imit_final = out.join("imitation.safetensors");
    let last = training.last();
    let best_path = training.best();
    let best_json = out.join("best.json");
    // A bad --expert fails before the run folder is written, so the retry is not refused.
    if let Some(d) = expert {
        check_expert_flag(d)?;
    }
    // So is a missing `init` file (relative paths are the working directory's).
    if let Some(p) = &cfg.init
        && !training.resuming()
        && !p.is_file()
    {
        bail!("init = {:?}: no such file", p.display().to_string());
    }
    training.create_dir()?;
    training.save_config(&cfg)?;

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
            policy.save(&best_path, &meta(&cfg, &net_cfg, stage, Some(&v)).extras())?;
            write_atomic(&best_json, serde_json::to_string(&v)?.as_bytes())?;
            *best = Some(v);
        }
        Ok(better)
    };

    // Stage 1: imitation.
    let policy = if let Some(init) = &cfg.init {
        let mut p = FrontierPolicy::load(init, &device)?;
        let (got, want) = (p.config().clone(), &net_cfg);
        // Rows that begin with the policy's own (a feature block appended, as the coarse view
        // after the candidate view) start from it with zero weights for the new columns.
        let widens = got.cand_features < want.cand_features
            && matches!(
                (RowLayout::of_width(got.cand_features), RowLayout::of_width(want.cand_features)),
                (Some(a), Some(b)) if a.is_prefix_of(b)
            );
        if got.conv_channels != want.conv_channels
            || got.hidden != want.hidden
            || (got.cand_features != want.cand_features && !widens)
        {
            bail!(
                "init {}: its network (conv {:?}, hidden {}, {} features a candidate) is not \
                 the config's (conv {:?}, hidden {}, {})",
                init.display(),
                got.conv_channels,
                got.hidden,
                got.cand_features,
                want.conv_channels,
                want.hidden,
                want.cand_features
            );
        }
        if widens {
            eprintln!(
                "init {}: rows widened from {} to {} features (the new columns start at zero \
                 weight)",
                init.display(),
                got.cand_features,
                want.cand_features
            );
            p = p.with_wider_rows(want.cand_features)?;
        }
        // The weights read any canvas and any number of candidates (the candidate MLP is
        // shared over rows); the flat observation is this task's.
        p.config.side = side;
        p.config.max_candidates = want.max_candidates;
        let next = if cfg.improve.iterations > 0 {
            "the improvement stage"
        } else if cfg.skip_ppo {
            "nothing (no improvement iterations, skip_ppo)"
        } else {
            "PPO"
        };
        eprintln!("imitation: skipped, {next} starts from {}", init.display());
        p
    } else if imit_final.exists() {
        eprintln!(
            "imitation: done before ({}), loading it",
            imit_final.display()
        );
        FrontierPolicy::load(&imit_final, &device)?
    } else if cfg.imitation.epochs == 0 {
        net_cfg.init(&device, derive_seed(cfg.imitation.seed, streams::NETWORK))?
    } else {
        let dir = expert_dir(&cfg, out, expert)?;
        let t0 = Instant::now();
        let max = (cfg.data.max_decisions > 0).then_some(cfg.data.max_decisions);
        let data = ImitationSet::load(&dir, cfg.task.max_candidates, max, cfg.task.row_layout())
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
        let mut run = if training.resuming() && imit_last.exists() {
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
        let b = training.progress(
            per_epoch * cfg.imitation.epochs as u64,
            per_epoch * run.epochs_done() as u64,
            "{elapsed_precise} [{bar:30}] {pos}/{len} batches {msg}",
        );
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
            training.say(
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
            run.save_checkpoint(
                &imit_last,
                &meta(&cfg, &net_cfg, "imitation", None).extras(),
            )?;
        }
        b.finish_and_clear();
        let a = run.held_out_agreement(&data);
        let mut m = meta(&cfg, &net_cfg, "imitation", None);
        m.held_out_agreement = Some(serde_json::to_string(&a)?);
        run.policy().save(&imit_final, &m.extras())?;
        run.policy().clone()
    };
    // Stage 1b: policy improvement on the mixture.
    let (policy, stage) = if cfg.improve.iterations > 0 {
        let p = super::improve::run(
            &cfg.improve,
            &cfg.task,
            policy,
            out,
            training.resuming(),
            &device,
            |st| {
                let line = serde_json::to_value(st)?;
                append_jsonl(&out.join("improve.jsonl"), &line)?;
                let v: Vec<String> = st
                    .validation
                    .iter()
                    .map(|(e, m, nf)| format!("{e} {:.3}", m / nf))
                    .collect();
                eprintln!(
                    "improve iteration {}: {:?} labelled, loss {:.4}, kept epoch {} (held-out \
                     excess over nearest-frontier {}), best-pick {} \
                     (excess {} steps; nearest-frontier {:.3}, {:.2}), validation x nearest-frontier: {} (mean {:.4}), \
                     {:.0}/{:.0}/{:.0} s",
                    st.iteration,
                    st.collected,
                    st.train_loss,
                    st.kept_epoch,
                    st.held_out_excess
                        .map_or("-".into(), |x| format!("{x:+.2} steps")),
                    // NaN where no decision of this iteration was measured.
                    finite_or_dash(st.fresh_best_pick, 3),
                    finite_or_dash(st.fresh_excess, 2),
                    st.expert_best_pick,
                    st.expert_excess,
                    v.join(", "),
                    st.score,
                    st.seconds[0],
                    st.seconds[1],
                    st.seconds[2]
                );
                Ok(())
            },
        )?;
        (p, "improve")
    } else {
        (policy, "imitation")
    };
    if best.is_none() {
        let v = validate_policy(&policy, &cfg)?;
        let _ = offer(&policy, stage, v, &mut best)?;
        eprintln!(
            "validation of the {stage} policy: mean {:.1} steps, {}/{} covered",
            v.steps_mean, v.covered, v.episodes
        );
    }

    // Stage 2: PPO fine-tuning.
    if cfg.skip_ppo {
        eprintln!("skip_ppo: done in {:.0} s", started.elapsed().as_secs_f64());
        return Ok(());
    }
    let env = frontier_env(&cfg.task, cfg.num_envs)?;
    let resumed = training.resuming() && last.exists();
    let mut trainer = if resumed {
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
    if cfg.kernel_rollouts {
        trainer.set_host_forward(Box::new(crate::kernels::FrontierHostForward::new()))?;
    }
    let mut log = training.metrics_resumed(resumed.then(|| trainer.updates_done()))?;
    let total = trainer.num_updates() * cfg.ppo.batch_size(cfg.num_envs) as u64;
    let b = training.progress(
        total,
        trainer.global_step(),
        "{elapsed_precise} [{bar:30}] {pos}/{len} decisions {msg}",
    );
    let (mut ended0, mut covered0) = (0u64, 0u64);
    while !trainer.finished() {
        let stats = trainer.train_update()?;
        let u = stats.update;
        let env = trainer.env();
        let csteps: u64 = env
            .drain_finished()
            .iter()
            .filter(|o| o.covered)
            .map(|o| o.steps as u64)
            .sum();
        let (ended, covered) = (
            env.episodes_ended - ended0,
            env.episodes_terminated - covered0,
        );
        (ended0, covered0) = (env.episodes_ended, env.episodes_terminated);
        let tm = trainer.timings();
        let mut extra: Vec<(&str, Value)> = vec![
            // Cumulative seconds of this session: where the training time goes.
            ("perf/inference_seconds", json!(tm.inference)),
            ("perf/env_seconds", json!(tm.env)),
            ("perf/update_seconds", json!(tm.update)),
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
            training.say(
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
            trainer.save_checkpoint(&last, &meta(&cfg, &net_cfg, "ppo", None).extras())?;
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
        if !training.tty() && (u.is_multiple_of(10) || finishing) {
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
    Ok(())
}
