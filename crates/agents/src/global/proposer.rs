//! The paper's polar global policy as a proposer of the hierarchical explorer: the proposer
//! itself ([`PolarProposer`]: the global task's observation, the streak, the sampled Gaussian
//! action and its polar cell) is `fnav-infer`'s, burn-free; here a burn network (a loaded
//! `train global` file through burn's loader, or one in memory) becomes one.

use std::path::Path;

use fnav_infer::MlpInference;
use fnav_learning::agent::ActMode;
use fnav_learning::burn::tensor::Device;
use fnav_learning::checkpoint;
use fnav_learning::env::ActionSpace;
use fnav_learning::nets::MlpPolicy;
use fnav_learning::policy::Policy;
use fnav_tasks::global_task::GlobalConfig;

use crate::kernels::params_of;
use crate::{Error, Result};

/// Loads a `train global` checkpoint (e.g. `assets/global_sparse.safetensors`) the way
/// `eval global` does: the network from metadata `policy_config`, its task settings (frame,
/// `r_max`) from `task_config`, then the weights. Errors name the file.
pub fn load_polar_policy(path: &Path, device: &Device) -> Result<(MlpPolicy, GlobalConfig)> {
    let meta = super::meta::GlobalMeta::read(path)?;
    let policy = checkpoint::load_policy(path, meta.policy.init(device, 0)?)?;
    Ok((policy, meta.task))
}

/// The polar geometry ([`fnav_tasks::global_task::polar_cell`]), re-exported here where the
/// proposer uses it.
pub use fnav_tasks::global_task::polar_cell;

/// The polar proposer (`fnav-infer`'s, burn-free: the MLP's acting kernel and its own draws).
pub use fnav_infer::PolarProposer;

/// The proposer of `net` (its current weights, through the MLP kernel) trained on task
/// settings `cfg`: sampled (`ActMode::Sample`) or the mean (`ActMode::Deterministic`); `seed`
/// is mixed with each env seed into the episode's sampling stream.
pub fn polar_proposer_of(
    net: &MlpPolicy,
    cfg: GlobalConfig,
    mode: ActMode,
    seed: u64,
) -> Result<PolarProposer> {
    if net.action_space() != (ActionSpace::Continuous { dim: 2 }) {
        return Err(Error::Mismatch(format!(
            "a polar policy outputs (u, v); this network has {:?}",
            net.action_space()
        )));
    }
    let sampling = match mode {
        ActMode::Sample => true,
        ActMode::Deterministic => false,
        ActMode::Mixed { .. } => {
            return Err(Error::Config(
                "a polar proposer samples or takes the mean, not a mix".into(),
            ));
        }
    };
    let kernel = MlpInference::from_params(&params_of(net), net.obs_dim, net.log_std_input)?;
    Ok(PolarProposer::new(kernel, cfg, sampling, seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::proposer::{ProposalContext, Proposer};
    use fnav_learning::nets::MlpPolicyConfig;
    use fnav_tasks::global_task::{GlobalTask, HISTORY};
    use fnav_world::Pos;
    use rand::Rng;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// In the same state (the task's own map, the same proposals), the proposer's observation
    /// (streak counted by the proposer itself) and its polar cells equal the global task's, in
    /// both frames, both cell encodings, with and without the streak. Runs of own-cell proposals
    /// (`u = -1`: radius 0) make streaks longer than the history.
    #[test]
    fn observation_and_cells_equal_the_global_task() {
        use fnav_tasks::global_task::{CellEncoding, GlobalFrame};
        let device = fnav_learning::default_device();
        for (frame, cells, waste_streak) in [
            (GlobalFrame::World, CellEncoding::TwoChannel, false),
            (GlobalFrame::Agent, CellEncoding::TwoChannel, true),
            (GlobalFrame::Agent, CellEncoding::Signed, true),
            (GlobalFrame::World, CellEncoding::Signed, true),
            (GlobalFrame::Agent, CellEncoding::Signed, false),
        ] {
            // The last configuration counts proposals without new cells.
            let no_gain = !waste_streak && cells == CellEncoding::Signed;
            let cfg = GlobalConfig {
                frame,
                cells,
                waste_streak: waste_streak || no_gain,
                streak_no_gain: no_gain,
                ..GlobalConfig::default()
            };
            let what = format!("{frame:?} {cells:?} streak {waste_streak} no-gain {no_gain}");
            let mut task = GlobalTask::new(cfg.clone()).unwrap();
            task.reset(100_003);
            let lay = task.obs_layout();
            let net = MlpPolicyConfig {
                obs_dim: lay.len(),
                ..MlpPolicyConfig::default()
            }
            .init(&device, 0)
            .unwrap();
            let mut p = polar_proposer_of(&net, cfg.clone(), ActMode::Sample, 0).unwrap();
            p.check_side(task.executor().map().side()).unwrap();
            p.reset(100_003);
            let (fr, pl) = (
                fnav_mapping::Frontiers::new(),
                fnav_mapping::PosePlanner::new(),
            );
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut history: Vec<(Pos, bool)> = Vec::new();
            let mut want = vec![0.0; lay.len()];
            let (mut used, mut longest) = (0, 0);
            for n in 0..80u32 {
                task.write_obs(&mut want);
                let ctx = ProposalContext {
                    map: task.executor().map(),
                    frontiers: &fr,
                    planner: &pl,
                    history: &history,
                    step: task.steps(),
                    proposals: task.proposals(),
                    avoid: &[],
                };
                assert_eq!(p.observe(&ctx), &want[..], "{what}, proposal {n}");
                let (u, v) = if n % 20 < 7 {
                    (-1.0, 0.0)
                } else {
                    (rng.random_range(-1.2..1.2), rng.random_range(-1.2..1.2))
                };
                let (fu, fv) = cfg.polar.fold(u, v);
                let g = polar_cell(task.executor().map().agent(), cfg.r_max, fu, fv);
                assert_eq!(g, task.polar_target(u, v));
                let out = task.step_polar(u, v);
                history.insert(0, (g, out.waste.is_none()));
                history.truncate(HISTORY);
                used += out.waste.is_none() as u32;
                longest = longest.max(task.waste_streak());
                if out.covered {
                    break;
                }
            }
            assert!(
                used >= 3 && longest as usize > HISTORY,
                "{what}: used {used}, longest streak {longest}"
            );
        }
    }

    #[test]
    fn the_shipped_polar_policy_loads_and_samples_per_episode_streams() {
        let asset = |name: &str| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../assets")
                .join(name)
        };
        // The dense agent-frame policy reads the waste streak: its observation fits too.
        let (dense, dcfg) = load_polar_policy(
            &asset("global_dense_agent.safetensors"),
            &fnav_learning::default_device(),
        )
        .unwrap();
        assert!(dcfg.waste_streak);
        polar_proposer_of(&dense, dcfg, ActMode::Sample, 0)
            .unwrap()
            .check_side(40)
            .unwrap();
        let path = asset("global_sparse.safetensors");
        let (net, cfg) = load_polar_policy(&path, &fnav_learning::default_device()).unwrap();
        let mut p = polar_proposer_of(&net, cfg, ActMode::Sample, 0).unwrap();
        p.check_side(40).unwrap();
        let mut exec =
            fnav_mapping::Executor::new(fnav_world::make("MiniGrid-FourRooms-v0").unwrap(), 7)
                .unwrap();
        exec.reset(100_000);
        let fr = fnav_mapping::Frontiers::new();
        let pl = fnav_mapping::PosePlanner::new();
        let ctx = ProposalContext {
            map: exec.map(),
            frontiers: &fr,
            planner: &pl,
            history: &[],
            step: 0,
            proposals: 0,
            avoid: &[],
        };
        let mut draw = |s: u64| {
            p.reset(s);
            (0..8).map(|_| p.propose(&ctx).unwrap()).collect::<Vec<_>>()
        };
        let a = draw(100_000);
        assert_eq!(a, draw(100_000), "same episode seed, same proposals");
        assert_ne!(a, draw(100_001), "another episode, another stream");
        assert!(a.windows(2).any(|w| w[0] != w[1]), "sampling varies: {a:?}");
        let missing = Path::new("no/such/weights.safetensors");
        let e = load_polar_policy(missing, &fnav_learning::default_device()).unwrap_err();
        assert!(e.to_string().contains("no/such/weights.safetensors"), "{e}");
    }
}
