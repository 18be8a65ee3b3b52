//! `train global`: PPO on the global frontier-proposal task (DESIGN.md, "Global policy
//! task"), the paper's MLP actor and critic.
//!
//! A run directory ([`TrainingRun`]) holds `config.toml` (the resolved config: defaults, then
//! the TOML file, then `--seed` / `--total-steps`), `metrics.jsonl` (one line per update,
//! CleanRL's names plus the task's `charts/*` and the validation's `eval/*`),
//! `last.safetensors` (every `checkpoint.every_updates` updates and at the end) and
//! `best.safetensors` (the best validation result so far on validation seeds 90000-99999
//! under the paper's protocol with a smaller proposal budget, in the modes `eval.mode` names;
//! ranked by the fewest episodes covered in any of those modes, then the total, then mean
//! reward: see [`Validation::score`](super::eval::Validation::score)), and at the end `best_policy.safetensors` (the best
//! network alone, for `eval global` and assets/). PPO timesteps are proposals. `--resume`
//! continues from `last.safetensors` with the saved `config.toml` (a larger `--total-steps`
//! extends a run); episodes restart from a derived seed (the env does not save its state).
//!
//! With `net.log_std_final`, the Gaussian's log-std is a schedule rather than a parameter
//! (see [`NetConfig::log_std_final`](super::config::NetConfig::log_std_final)); `perf/*` in the metrics says where the time went
//! (inference, env steps, updates, validation; cumulative seconds of the session).

use std::time::Instant;

use fnav_learning::burn::module::Param;
use fnav_learning::burn::tensor::Tensor;
use fnav_learning::checkpoint::export_policy;
use fnav_learning::default_device;
use fnav_learning::nets::MlpPolicy;
use fnav_learning::ppo::{Trainer, UpdateStats, derive_seed, resume_with_total, streams};
use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
use serde_json::{Value, json};

use super::config::GlobalTrainConfig;
use super::eval::{score_of, validate_policy};
use super::meta::GlobalMeta;
use crate::error::ResultExt;
use crate::run::{RunConfig, RunOptions, TrainingRun};
use crate::vec_env::TaskVecEnv;
use crate::{Error, Result};

/// The training env: `num_envs` global tasks with settings `cfg`, stepped over rayon's threads.
pub fn global_env(cfg: &GlobalConfig, num_envs: usize) -> Result<TaskVecEnv<GlobalTask>> {
    if num_envs == 0 {
        return Err(Error::Config(
            "global env: num_envs must be at least 1".into(),
        ));
    }
    let task = GlobalTask::new(cfg.clone()).map_err(|e| Error::Config(e.to_string()))?;
    TaskVecEnv::new(vec![task; num_envs], true, 1.0)
}

/// The checkpoint metadata of a run with `cfg` at observation size `obs_dim`.
fn meta(cfg: &GlobalTrainConfig, obs_dim: usize, best: Option<&Value>) -> GlobalMeta {
    GlobalMeta {
        policy: cfg.net.mlp(obs_dim),
        task: cfg.task.clone(),
        best_validation: best.cloned(),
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

/// Runs `train global` (see the module docs); the report goes to stderr.
pub fn train(opts: &RunOptions) -> Result<()> {
    let (run, mut cfg) =
        TrainingRun::open::<GlobalTrainConfig>(opts, &["config.toml", "last.safetensors"])?;
    if let Some(s) = opts.seed {
        cfg.ppo.seed = s;
    }
    if let Some(t) = opts.total_steps {
        cfg.ppo.total_timesteps = t;
    }
    cfg.validate().context("after the command-line overrides")?;
    let (out, last, best_path) = (run.dir().to_path_buf(), run.last(), run.best());

    let device = default_device();
    let env = global_env(&cfg.task, cfg.num_envs)?;
    let obs_dim = GlobalTask::new(cfg.task.clone())?.obs_layout().len();
    let net = cfg.net.mlp(obs_dim);
    let template = net.init(&device, derive_seed(cfg.ppo.seed, streams::NETWORK))?;
    // The best validation so far: its score and its JSON.
    let mut best: Option<((usize, usize, f64), Value)> = None;
    let mut trainer = if run.resuming() {
        if let Some(v) = GlobalMeta::read_best(&last)? {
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
        run.create_dir()?;
        Trainer::new(cfg.ppo.clone(), template, env, device.clone())?
    };
    run.save_config(&cfg)?;
    let mut log = run.metrics_resumed(run.resuming().then(|| trainer.updates_done()))?;

    let total = trainer.num_updates() * cfg.ppo.batch_size(cfg.num_envs) as u64;
    let tty = run.tty();
    let bar = run.progress(
        total,
        trainer.global_step(),
        "{elapsed_precise} [{bar:30}] {pos}/{len} proposals {msg}",
    );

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
        let (ended, covered) = (
            env.episodes_ended - ended0,
            env.episodes_terminated - covered0,
        );
        let steps = env.low_level_steps - steps0;
        (ended0, covered0, steps0) = (
            env.episodes_ended,
            env.episodes_terminated,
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
                trainer.save_checkpoint(&best_path, &meta(&cfg, obs_dim, Some(&v)).extras())?;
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
            run.say(&bar, msg);
        }
        let fields: Vec<(&str, Value)> =
            extra.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        log.log(&stats, &fields)?;
        if u.is_multiple_of(cfg.checkpoint.every_updates) || finishing {
            let b = best.as_ref().map(|(_, v)| v);
            trainer.save_checkpoint(&last, &meta(&cfg, obs_dim, b).extras())?;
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
        trainer.save_checkpoint(&best_path, &meta(&cfg, obs_dim, None).extras())?;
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
    Ok(())
}
