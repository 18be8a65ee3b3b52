//! `train local`: the local (goal-conditioned navigation) policy on expert
//! submaps with the known-area curriculum (DESIGN.md, "Local policy task"), in up to two
//! phases:
//!
//! 1. imitation, when the config has an `[imitation]` section
//!    ([`super::dagger`]): DAgger from the pose-space oracle, the student's own states
//!    labelled with every optimal action, recurrent BPTT on a set cross-entropy plus a value
//!    warm-up;
//! 2. recurrent PPO ([`fnav_learning::ppo`]) from the resulting weights, unless `[loop] ppo =
//!    false`.
//!
//! `[loop] init` starts the network from another run's weights (e.g. a PPO run, then DAgger).
//!
//! `train local --config configs/local_shortest_path.toml --out runs/local-sp-dagger
//! [--resume] [--total-steps N]`. Settings layer as everywhere: built-in defaults, then the
//! TOML file ([`TrainLocalConfig`](super::config::TrainLocalConfig)), then the flags; `--total-steps` stops the session after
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

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use fnav_learning::checkpoint;
use fnav_learning::metrics::MetricsLog;
use fnav_learning::nets::ConvLstmPolicy;
use fnav_learning::ppo::{Trainer, UpdateStats, derive_seed, streams};
use fnav_tasks::local_task::EvalSummary;
use serde_json::{Value, json};

use super::config::TrainLocalConfig;
use super::dagger::{ImitationStats, Imitator, write_policy};
use super::env::{LocalVecEnv, local_env};
use super::eval::greedy_eval;
use super::meta::LocalMeta;
use crate::Result;
use crate::error::ResultExt;
use crate::run::{RunConfig, RunOptions, TrainingRun, write_atomic, write_toml};

/// The metadata of a run's files with validation `val`.
fn meta(cfg: &TrainLocalConfig, val: Option<&EvalSummary>) -> LocalMeta {
    LocalMeta::new(&cfg.net, &cfg.task, &cfg.data, val)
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
        let mut meta = meta(cfg, Some(v));
        meta.phase = Some(phase.into());
        meta.total_steps = Some(step);
        let weights = self.dir.join("best_policy.safetensors");
        write_policy(&weights, policy, &cfg.ppo, step, update, &meta.extras())?;
        write_toml(&self.dir.join("best_policy.toml"), cfg)?;
        let bytes =
            std::fs::read(&weights).with_context(|| format!("reading {}", weights.display()))?;
        write_atomic(&self.dir.join("best.safetensors"), &bytes)?;
        Ok(true)
    }
}

/// Runs `train local` (see the module docs); `opts.total_steps` caps this session's env
/// steps over both phases.
pub fn train(opts: &RunOptions) -> Result<()> {
    let (run, mut cfg) = TrainingRun::open_with_config::<TrainLocalConfig>(opts)?;
    if let Some(s) = opts.seed {
        cfg.ppo.seed = s;
    }
    cfg.validate()
        .context("settings after the command-line flags")?;
    let out = run.dir().to_path_buf();
    run.create_dir()?;
    let last = run.last();
    run.check_last()?;
    run.save_config(&cfg)?;

    let t0 = Instant::now();
    let train = Arc::new(
        cfg.data
            .source(cfg.data.train_seed, cfg.data.train_episodes, false)?,
    );
    let val = cfg
        .data
        .source(cfg.data.val_seed, cfg.data.val_episodes, false)?;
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
        local_env(
            train.clone(),
            cfg.task.clone(),
            &cfg.curriculum,
            cfg.train.reward_scale,
        )
    };
    let policy = cfg
        .net
        .init(&device, derive_seed(cfg.ppo.seed, streams::NETWORK))?;
    let policy = match (&cfg.train.init, run.resuming()) {
        (Some(p), false) => {
            let loaded = checkpoint::load_policy(p, policy)
                .with_context(|| format!("[loop] init = {}", p.display()))?;
            eprintln!("network initialised from {}", p.display());
            loaded
        }
        _ => policy,
    };
    let saved_phase = if run.resuming() {
        checkpoint::read_info(&last)?.extra.get("phase").cloned()
    } else {
        None
    };
    let best_file = out.join("best.safetensors");
    let mut best = Best {
        score: if run.resuming() && best_file.exists() {
            LocalMeta::read(&best_file).ok().and_then(|m| m.val)
        } else {
            None
        },
        dir: out.clone(),
    };
    // A resumed run opens its log once it knows where its checkpoint stopped (rows written
    // after it are dropped, per phase); a fresh one now.
    let metrics_path = out.join("metrics.jsonl");
    let resumed_log = |keep: &dyn Fn(&str, u64) -> bool| {
        MetricsLog::open_resumed_keeping(&metrics_path, |v| {
            let phase = v.get("charts/phase").and_then(Value::as_str).unwrap_or("");
            v.get("update")
                .and_then(Value::as_u64)
                .is_none_or(|u| keep(phase, u))
        })
    };
    let mut log = if run.resuming() {
        None
    } else {
        Some(run.metrics()?)
    };
    // --total-steps caps this session's env steps over both phases.
    let stop_at = opts.total_steps.unwrap_or(u64::MAX);
    let mut session_steps = 0u64;

    // Phase 1: imitation (DAgger from the pose-space oracle).
    let imitation = cfg.imitation.clone().filter(|i| i.total_frames > 0);
    let mut policy = Some(policy);
    let mut imitation_frames = 0u64;
    if let Some(icfg) = &imitation
        && saved_phase.as_deref().is_none_or(|p| p == "imitation")
    {
        let p = policy.take().ok_or_else(|| crate::msg!("network"))?;
        let mut im = if run.resuming() {
            Imitator::resume(&last, p, make_env()?, device.clone())?
        } else {
            Imitator::new(icfg.clone(), p, make_env()?, device.clone())?
        };
        if log.is_none() {
            let done = im.iterations();
            log = Some(resumed_log(&|phase, u| phase == "imitation" && u <= done)?);
        }
        let log = log.as_mut().expect("opened above");
        let mut last_ckpt = Instant::now();
        let mut last_val: Option<EvalSummary> = None;
        let ckpt = |im: &Imitator<ConvLstmPolicy>, v: Option<&EvalSummary>| -> Result<()> {
            im.save(&last, &cfg.ppo, &meta(&cfg, v).extras())?;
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
            return Ok(());
        }
        let (p, _) = im.into_parts();
        policy = Some(p);
    } else if let Some(i) = &imitation {
        imitation_frames = i.total_frames;
    }
    if !cfg.train.ppo {
        println!("nothing left to train in {}", out.display());
        return Ok(());
    }

    // Phase 2: recurrent PPO (from the imitated weights when phase 1 ran).
    let p = policy.take().unwrap_or_else(|| unreachable!());
    let mut trainer = if run.resuming() && saved_phase.as_deref() != Some("imitation") {
        let t = Trainer::resume(&last, p, make_env()?, device.clone())?;
        if let Some(f) = LocalMeta::read(&last)?.imitation_frames {
            imitation_frames = f;
        }
        t
    } else {
        Trainer::new(cfg.ppo.clone(), p, make_env()?, device.clone())?
    };
    if log.is_none() {
        // Resumed in PPO: every imitation row stays, PPO rows up to the checkpoint.
        let done = trainer.updates_done();
        log = Some(resumed_log(&|phase, u| phase != "ppo" || u <= done)?);
    }
    let mut log = log.expect("opened above");
    let ppo_extras = |v: Option<&EvalSummary>| {
        let mut m = meta(&cfg, v);
        m.phase = Some("ppo".into());
        m.imitation_frames = Some(imitation_frames);
        m.extras()
    };
    let bar = run.progress(
        trainer.config().total_timesteps,
        trainer.global_step(),
        "{elapsed_precise} [{bar:30}] {pos}/{len} steps {per_sec} {msg}",
    );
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
    Ok(())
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
