//! `frontier_nav.explore`: the classical explorers of `fnav-mapping`, run as the CLI's
//! `explore --json` runs them, returning the same object.
//!
//! Episodes `seed .. seed + episodes` run in parallel on rayon's threads with the GIL released;
//! each depends only on its seed, so the numbers do not depend on the thread count.
//! `learned-frontier` runs the frontier-selection policy through `fnav-infer`'s hand-written
//! kernel (no burn in the package): the shipped `assets/frontier_policy.safetensors` is
//! embedded, `policy=PATH` loads another. `hierarchical` runs `fnav-infer`'s hierarchical
//! explorer: the frontier-selection proposer (or `policy="nearest-frontier"`) and the local
//! policy's driver (the embedded `assets/local_any.safetensors`, or `local=PATH`), as the
//! CLI's `explore --explorer hierarchical`; `policy=PATH` may also name a `train global`
//! file, whose polar proposer runs on `fnav-infer`'s MLP kernel, sampled as the CLI samples.

use std::path::Path;
use std::sync::Arc;

use fnav_infer::{
    FrontierProposer, FrontierScorer, HierarchicalConfig, HierarchicalExplorer, LearnedFrontier,
    LocalDriver, NearestFrontierProposer, PolarProposer, Proposer,
};
use fnav_mapping::{
    COVERAGE_AT, EpisodeRunner, EpisodeStats, ExploreConfig, ExploreSummary, ExplorerKind,
    NoObserver, Replan, RunEpisode, mean_coverage_after, mean_steps_to,
};
use fnav_tasks::seeds::Seeds;
use fnav_world::Layout;
use fnav_world::layout::FixedLayout;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::errors;

fn mapping_err(e: fnav_mapping::Error) -> PyErr {
    errors::value(e.to_string())
}

/// The shipped frontier-selection policy, embedded (the CLI's default `--global`).
const SHIPPED_FRONTIER_POLICY: &[u8] = include_bytes!("../../assets/frontier_policy.safetensors");

/// The shipped any-size local policy, embedded (the CLI's default `--local`).
const SHIPPED_LOCAL_POLICY: &[u8] = include_bytes!("../../assets/local_any.safetensors");

/// The hierarchical explorer's global policy.
enum Global {
    NearestFrontier,
    Frontier(FrontierScorer),
    Polar(PolarProposer),
}

/// The explorer an episode runner drives: a classical kind, the learned frontier scorer, or
/// the hierarchical explorer (its global policy and its local driver).
enum Chosen {
    Classical(ExplorerKind),
    Learned(FrontierScorer),
    Hierarchical(Global, LocalDriver),
}

impl Chosen {
    fn name(&self) -> &'static str {
        match self {
            Chosen::Classical(k) => k.name(),
            Chosen::Learned(_) => "learned-frontier",
            Chosen::Hierarchical(..) => "hierarchical",
        }
    }

    fn runner(
        &self,
        layout: &Arc<dyn Layout>,
        config: &ExploreConfig,
    ) -> Result<Box<dyn RunEpisode>, String> {
        let e = |e: fnav_mapping::Error| e.to_string();
        Ok(match self {
            Chosen::Classical(_) => {
                Box::new(EpisodeRunner::with_layout(layout.clone(), config.clone()).map_err(e)?)
            }
            Chosen::Learned(s) => Box::new(
                EpisodeRunner::with_explorer(
                    layout.clone(),
                    config.clone(),
                    Box::new(LearnedFrontier::new(s.clone())),
                )
                .map_err(e)?,
            ),
            Chosen::Hierarchical(g, d) => {
                let proposer: Box<dyn Proposer> = match g {
                    Global::NearestFrontier => Box::new(NearestFrontierProposer),
                    Global::Frontier(s) => Box::new(FrontierProposer::new(s.clone())),
                    Global::Polar(p) => Box::new(p.clone()),
                };
                Box::new(
                    HierarchicalExplorer::new(
                        layout.clone(),
                        HierarchicalConfig::with(config),
                        d.clone(),
                        proposer,
                    )
                    .map_err(|e| e.to_string())?,
                )
            }
        })
    }
}

/// The frontier-selection policy of `policy` (`None`: the embedded shipped one).
fn frontier_scorer(policy: Option<&str>) -> PyResult<FrontierScorer> {
    match policy {
        None => FrontierScorer::from_bytes(
            SHIPPED_FRONTIER_POLICY,
            "the shipped assets/frontier_policy.safetensors",
        ),
        Some(p) => FrontierScorer::load_spec(p),
    }
    .map_err(|e| errors::value(e.to_string()))
}

/// Runs `episodes` exploration episodes of an explorer (a classical one; `learned-frontier`
/// with the shipped policy or `policy=PATH` (`A+B+...`: an ensemble, the mean of their logits); `hierarchical` with the shipped or `policy=PATH`
/// frontier proposer, or `policy="nearest-frontier"`, and the shipped or `local=PATH` local
/// policy) on a layout id (or a text map: every episode on that one map) and returns the
/// CLI's `explore --json` object:
/// `explorer, env, replan, seed, layouts, episodes, covered, steps_mean, steps_median, steps_p90,
/// subgoals_mean, coverage_at {"25", "50", "75", "100"}, steps_to {"0.9", "0.95"}` (step statistics over covered
/// episodes; NaN when none is covered).
///
/// Seeds below 100000 (training and validation layouts) need `any_seed=True`, as the CLI's
/// `--any-seed`; the episodes' seeds are the CLI's (below 100000 the layouts held out of
/// training are skipped; `held_out_layouts=True`, as `--held-out-layouts`, keeps only those).
#[pyfunction]
#[pyo3(signature = (env="MiniGrid-FourRooms-v0", *, explorer="nearest-frontier", seed=100_000, episodes=1000, replan="on-change", lambda_=0.3, threshold=1.0, budget=2000, text=None, any_seed=false, held_out_layouts=false, policy=None, local=None))]
pub fn explore<'py>(
    py: Python<'py>,
    env: &str,
    explorer: &str,
    seed: u64,
    episodes: u64,
    replan: &str,
    lambda_: f64,
    threshold: f64,
    budget: u32,
    text: Option<&str>,
    any_seed: bool,
    held_out_layouts: bool,
    policy: Option<&str>,
    local: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    if local.is_some() && explorer != "hierarchical" {
        return Err(errors::value(format!(
            "local= is for hierarchical, not {explorer}"
        )));
    }
    let chosen = match explorer {
        "learned-frontier" => Chosen::Learned(frontier_scorer(policy)?),
        "hierarchical" => {
            let global = match policy {
                Some("nearest-frontier") => Global::NearestFrontier,
                None => Global::Frontier(frontier_scorer(None)?),
                // As the CLI's `--global PATH`: a frontier-selection policy, else a polar one.
                Some(p) => match FrontierScorer::load_spec(p) {
                    Ok(s) => Global::Frontier(s),
                    Err(fe) => Global::Polar(PolarProposer::load(Path::new(p)).map_err(|pe| {
                        errors::value(format!(
                            "policy {p}: neither a frontier-selection policy ({fe}) nor \
                                     a polar policy ({pe})"
                        ))
                    })?),
                },
            };
            let driver = match local {
                None => LocalDriver::from_bytes(
                    SHIPPED_LOCAL_POLICY,
                    "the shipped assets/local_any.safetensors",
                ),
                Some(p) => LocalDriver::load(Path::new(p)),
            }
            .map_err(|e| errors::value(format!("local: {e}")))?;
            Chosen::Hierarchical(global, driver)
        }
        _ => {
            if policy.is_some() {
                return Err(errors::value(format!(
                    "policy= is for learned-frontier and hierarchical, not {explorer}"
                )));
            }
            Chosen::Classical(
                ExplorerKind::from_name(explorer).map_err(|e| {
                    errors::value(format!("{e} (or learned-frontier, hierarchical)"))
                })?,
            )
        }
    };
    let kind = match &chosen {
        Chosen::Classical(k) => *k,
        _ => ExplorerKind::NearestFrontier,
    };
    let replan = match replan {
        "on-change" => Replan::OnChange,
        "commit" => Replan::Commit,
        other => {
            return Err(errors::value(format!(
                "replan {other:?} is not one of on-change, commit"
            )));
        }
    };
    if episodes == 0 {
        return Err(errors::value("episodes must be at least 1".into()));
    }
    fnav_tasks::seeds::check_eval_range(seed, episodes, any_seed)
        .map_err(|m| errors::value(format!("seed: {m} (any_seed=True)")))?;
    let config = ExploreConfig {
        explorer: kind,
        replan,
        lambda: lambda_,
        coverage_threshold: threshold,
        max_steps: budget,
        ..ExploreConfig::default()
    };
    config.validate().map_err(mapping_err)?;
    let (layout, env_name): (Arc<dyn Layout>, String) = match text {
        None => (
            fnav_world::make(env).map_err(errors::to_py)?,
            env.to_string(),
        ),
        Some(t) => {
            let state =
                fnav_world::textmap::parse(t, Path::new("<text map>")).map_err(errors::to_py)?;
            (Arc::new(FixedLayout::new(state)), "<text map>".to_string())
        }
    };
    // One runner here, so that a settings error surfaces before the threads start.
    chosen
        .runner(&layout, &config)
        .map_err(|e| errors::value(format!("{env_name}: {e}")))?;
    // As the CLI: a start from which only the agent's own cell is reachable has nothing to
    // explore.
    fnav_mapping::Executor::check_explorable(layout.clone(), config.view_size, seed)
        .map_err(|e| errors::value(format!("{env_name}: {e}")))?;
    // The CLI's episode seeds: below 100000 the layouts held out of training are skipped (the
    // validation seeds), and `held_out_layouts` keeps only those from 100000.
    let seeds = Seeds::new(seed, held_out_layouts)
        .first(&layout, episodes)
        .map_err(|m| errors::value(format!("seed: {m}")))?;
    let stats: Vec<EpisodeStats> = py
        .detach(|| {
            seeds
                .par_iter()
                .map_init(
                    || chosen.runner(&layout, &config),
                    |runner, &s| {
                        let r = runner.as_mut().map_err(|e| e.clone())?;
                        let mut stats = EpisodeStats::default();
                        r.run_with(s, &mut stats, &mut NoObserver);
                        Ok(stats)
                    },
                )
                .collect::<Result<Vec<_>, String>>()
        })
        .map_err(errors::value)?;
    let s = ExploreSummary::from_stats(&stats);
    let out = PyDict::new(py);
    out.set_item("explorer", chosen.name())?;
    out.set_item("env", env_name)?;
    out.set_item("replan", replan.name())?;
    out.set_item("seed", seed)?;
    out.set_item(
        "layouts",
        Seeds::new(seed, held_out_layouts).layouts_field(),
    )?;
    out.set_item("episodes", s.episodes)?;
    out.set_item("covered", s.covered)?;
    out.set_item("steps_mean", s.steps_mean)?;
    out.set_item("steps_median", s.steps_median)?;
    out.set_item("steps_p90", s.steps_p90)?;
    out.set_item("subgoals_mean", s.subgoals_mean)?;
    let cov = PyDict::new(py);
    for k in COVERAGE_AT {
        cov.set_item(k.to_string(), mean_coverage_after(&stats, k))?;
    }
    out.set_item("coverage_at", cov)?;
    let to = PyDict::new(py);
    for f in ["0.9", "0.95"] {
        to.set_item(f, mean_steps_to(&stats, f.parse().expect("a number")))?;
    }
    out.set_item("steps_to", to)?;
    Ok(out)
}
