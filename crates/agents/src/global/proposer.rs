//! The paper's polar global policy as a [`Proposer`]: an MLP reads the global task's
//! observation and outputs `(u, v)`, mapped to a cell in polar coordinates around the agent.
//!
//! The observation is the global task's ([`fnav_tasks::global_task::GlobalObs`]: the cell planes
//! in the policy's frame and encoding, the last [`HISTORY`] proposals with used flags and, for
//! checkpoints trained with `waste_streak`, the wasted-proposal streak), written by the task's
//! own [`write_global_obs`] from the hierarchical explorer's map and proposal history, so a
//! checkpoint with any [`GlobalConfig`] option reads what it read in training. The explorer's
//! history holds only the last [`HISTORY`] proposals, so the proposer counts the streak itself
//! (see [`PolarProposer::observe`]); a test proves the observation equals
//! [`GlobalTask::write_obs`] in the same state. The action's cell is [`polar_cell`] (equal to
//! [`GlobalTask::polar_target`]).
//!
//! Actions are *sampled* from the policy's Gaussian with a ChaCha stream seeded per episode
//! from `mix_seed(seed, env seed)`: DESIGN.md notes that a deterministic polar policy whose
//! proposal is wasted sees nearly the same observation again and repeats itself to the cap.
//! Deterministic mode (the mean) is available for comparison.
//!
//! [`HISTORY`]: fnav_tasks::global_task::HISTORY
//! [`GlobalTask::write_obs`]: fnav_tasks::global_task::GlobalTask::write_obs
//! [`GlobalTask::polar_target`]: fnav_tasks::global_task::GlobalTask::polar_target

use std::path::Path;

use fnav_learning::burn::tensor::Device;
use fnav_tasks::global_task::{GlobalConfig, global_obs_layout, write_global_obs};
use fnav_world::Pos;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::explore::proposer::{ProposalContext, Proposer};
use crate::{Error, Result};
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::checkpoint;
use fnav_learning::env::ActionSpace;
use fnav_learning::nets::MlpPolicy;
use fnav_learning::policy::Policy;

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

/// The polar policy as a proposer (see the module docs).
#[derive(Clone, Debug)]
pub struct PolarProposer {
    agent: Agent<MlpPolicy>,
    cfg: GlobalConfig,
    mode: ActMode,
    seed: u64,
    rng: ChaCha8Rng,
    obs: Vec<f32>,
    acted: Acted,
    /// Consecutive wasted proposals ending with the latest one (the global task's streak;
    /// with `streak_no_gain`, proposals after which no canvas cell was newly seen).
    streak: u32,
    /// The map's seen-cell count at the previous proposal (for `streak_no_gain`).
    last_seen: u32,
}

impl PolarProposer {
    /// A proposer for `net` trained on task settings `cfg`; `seed` is mixed with each env seed
    /// into the episode's sampling stream.
    pub fn new(net: &MlpPolicy, cfg: GlobalConfig, mode: ActMode, seed: u64) -> Result<Self> {
        if net.action_space() != (ActionSpace::Continuous { dim: 2 }) {
            return Err(Error::Mismatch(format!(
                "a polar policy outputs (u, v); this network has {:?}",
                net.action_space()
            )));
        }
        Ok(PolarProposer {
            agent: Agent::new(net, 1),
            obs: vec![0.0; net.obs_dim()],
            cfg,
            mode,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            acted: Acted::default(),
            streak: 0,
            last_seen: 0,
        })
    }

    /// The task settings the policy was trained with.
    pub fn config(&self) -> &GlobalConfig {
        &self.cfg
    }

    /// Updates the wasted-proposal streak from `ctx` and writes the policy's observation of it
    /// (what [`Proposer::propose`] feeds the network). Call once per proposal, in order: the
    /// streak is the global task's (reset by the first proposal of an episode and by a used one,
    /// one more for each wasted one), read from the previous proposal's flag `ctx.history[0]`,
    /// because the history itself stops at [`HISTORY`](fnav_tasks::global_task::HISTORY)
    /// proposals while a streak does not.
    pub fn observe(&mut self, ctx: &ProposalContext<'_>) -> &[f32] {
        let seen = ctx.map.seen_count();
        let stalled = match ctx.history.first() {
            Some(&(_, used)) if ctx.proposals > 0 => {
                if self.cfg.streak_no_gain {
                    seen == self.last_seen
                } else {
                    !used
                }
            }
            _ => false,
        };
        self.streak = if stalled { self.streak + 1 } else { 0 };
        self.last_seen = seen;
        write_global_obs(&self.cfg, ctx.map, ctx.history, self.streak, &mut self.obs);
        &self.obs
    }
}

impl Proposer for PolarProposer {
    fn name(&self) -> &'static str {
        "polar"
    }

    fn uses_frontiers(&self) -> bool {
        false
    }

    fn check_side(&self, side: usize) -> fnav_infer::Result<()> {
        let want = self.agent.policy().obs_dim();
        let got = global_obs_layout(&self.cfg, side).len();
        if want != got {
            return Err(fnav_infer::Error::Mismatch(format!(
                "the polar policy reads {want} values but its {:?}-frame observation of a canvas \
                 of side {side} has {got}",
                self.cfg.frame
            )));
        }
        Ok(())
    }

    fn reset(&mut self, env_seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(fnav_mapping::explorer::mix_seed(self.seed, env_seed));
        self.streak = 0;
        self.last_seen = 0;
    }

    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
        self.observe(ctx);
        self.agent.act(
            &self.obs,
            &[false],
            None,
            self.mode,
            &mut self.rng,
            &mut self.acted,
        );
        let (u, v) = (self.acted.continuous[0], self.acted.continuous[1]);
        let (u, v) = self.cfg.polar.fold(u as f64, v as f64);
        Some(polar_cell(ctx.map.agent(), self.cfg.r_max, u, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_learning::nets::MlpPolicyConfig;
    use fnav_tasks::global_task::{GlobalTask, HISTORY};
    use rand::Rng;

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
            let mut p = PolarProposer::new(&net, cfg.clone(), ActMode::Sample, 0).unwrap();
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
        PolarProposer::new(&dense, dcfg, ActMode::Sample, 0)
            .unwrap()
            .check_side(40)
            .unwrap();
        let path = asset("global_sparse.safetensors");
        let (net, cfg) = load_polar_policy(&path, &fnav_learning::default_device()).unwrap();
        let mut p = PolarProposer::new(&net, cfg, ActMode::Sample, 0).unwrap();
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
