//! The paper's polar global policy as a [`Proposer`]: an MLP reads the global task's
//! observation and outputs `(u, v)`, mapped to a cell in polar coordinates around the agent.
//!
//! The observation is the global task's ([`fnav_tasks::global_task::GlobalObs`]: free and
//! obstacle planes in the policy's frame, plus the last [`HISTORY`] proposals with used flags),
//! written by [`write_polar_obs`] from the hierarchical explorer's own map and proposal history
//! (a test proves it equals [`GlobalTask::write_obs`] in the same state); the action's cell is
//! [`polar_cell`] (equal to [`GlobalTask::polar_target`]).
//!
//! Actions are *sampled* from the policy's Gaussian with a ChaCha stream seeded per episode
//! from `mix_seed(seed, env seed)`: DESIGN.md notes that a deterministic polar policy whose
//! proposal is wasted sees nearly the same observation again and repeats itself to the cap.
//! Deterministic mode (the mean) is available for comparison.
//!
//! [`GlobalTask::write_obs`]: fnav_tasks::global_task::GlobalTask::write_obs
//! [`GlobalTask::polar_target`]: fnav_tasks::global_task::GlobalTask::polar_target

use std::path::Path;

use burn::tensor::Device;
use fnav_mapping::network_input::agent_frame_cell;
use fnav_mapping::{ObservedMap, Pose};
use fnav_tasks::global_task::{GlobalConfig, GlobalFrame, GlobalObs, HISTORY};
use fnav_world::Pos;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::proposer::{ProposalContext, Proposer};
use crate::agent::{ActMode, Acted, Agent};
use crate::checkpoint;
use crate::env::ActionSpace;
use crate::nets::{MlpPolicy, MlpPolicyConfig};
use crate::policy::Policy;
use crate::{Error, Result};

/// Loads a `train global` checkpoint (e.g. `assets/global_sparse.safetensors`) the way
/// `eval global` does: the network from metadata `policy_config`, its task settings (frame,
/// `r_max`) from `task_config`, then the weights. Errors name the file.
pub fn load_polar_policy(path: &Path, device: &Device) -> Result<(MlpPolicy, GlobalConfig)> {
    let info = checkpoint::read_info(path)?;
    let problem = |m: String| Error::Checkpoint {
        path: path.to_path_buf(),
        problem: m,
    };
    let get = |k: &str| {
        info.extra.get(k).ok_or_else(|| {
            problem(format!(
                "metadata `{k}` is missing: not a `train global` checkpoint"
            ))
        })
    };
    let net: MlpPolicyConfig = serde_json::from_str(get("policy_config")?)
        .map_err(|e| problem(format!("metadata `policy_config`: {e}")))?;
    let task: GlobalConfig = serde_json::from_str(get("task_config")?)
        .map_err(|e| problem(format!("metadata `task_config`: {e}")))?;
    let policy = checkpoint::load_policy(path, net.init(device, 0)?)?;
    Ok((policy, task))
}

/// The global task's observation layout for `cfg` on a canvas of side `side`.
pub fn polar_layout(cfg: &GlobalConfig, side: usize) -> GlobalObs {
    let hist = HISTORY * 4;
    match cfg.frame {
        GlobalFrame::World => GlobalObs {
            side,
            channels: 2,
            scalars: 6 + hist,
        },
        GlobalFrame::Agent => GlobalObs {
            side: 2 * cfg.r_max.ceil() as usize + 1,
            channels: 2,
            scalars: hist,
        },
    }
}

/// Writes the global task's observation ([`GlobalObs`]) of `map` with the proposal `history`
/// (most recent first, at most [`HISTORY`]) into `out[..layout.len()]`.
pub fn write_polar_obs(
    cfg: &GlobalConfig,
    map: &ObservedMap,
    history: &[(Pos, bool)],
    out: &mut [f32],
) {
    let c = map.side();
    let lay = polar_layout(cfg, c);
    let out = &mut out[..lay.len()];
    out.fill(0.0);
    let agent = map.agent();
    let s = lay.side;
    let plane = s * s;
    let mut put = |k: usize, p: Pos| {
        if map.index(p).is_some() && map.is_seen(p) {
            let ch = if map.passage_at(p).traversable() {
                0
            } else {
                1
            };
            out[ch * plane + k] = 1.0;
        }
    };
    match cfg.frame {
        GlobalFrame::World => {
            for x in 0..c {
                for y in 0..c {
                    put(x * c + y, Pos::new(x as i32, y as i32));
                }
            }
        }
        GlobalFrame::Agent => {
            for i in 0..s {
                for j in 0..s {
                    put(i * s + j, agent_frame_cell(agent, s, i, j));
                }
            }
        }
    }
    let mut k = 2 * plane;
    if cfg.frame == GlobalFrame::World {
        out[k] = agent.pos.x as f32 / c as f32;
        out[k + 1] = agent.pos.y as f32 / c as f32;
        out[k + 2 + agent.dir as usize] = 1.0;
        k += 6;
    }
    let (f, r) = (agent.dir.vec(), agent.dir.right_vec());
    for &(p, used) in history.iter().take(HISTORY) {
        let d = p - agent.pos;
        let (a, b) = match cfg.frame {
            GlobalFrame::World => (d.x, d.y),
            GlobalFrame::Agent => (d.x * f.x + d.y * f.y, d.x * r.x + d.y * r.y),
        };
        out[k] = a as f32 / cfg.r_max as f32;
        out[k + 1] = b as f32 / cfg.r_max as f32;
        out[k + 2] = used as u8 as f32;
        out[k + 3] = 1.0;
        k += 4;
    }
}

/// The cell the polar action `(u, v)` (clipped to `[-1, 1]`) proposes from `agent`: DESIGN.md's
/// `a + r (cos(theta) F + sin(theta) R)`, `r = (u + 1) / 2 * r_max`, `theta = v * pi`, rounded
/// half away from zero.
pub fn polar_cell(agent: Pose, r_max: f64, u: f64, v: f64) -> Pos {
    let (u, v) = (u.clamp(-1.0, 1.0), v.clamp(-1.0, 1.0));
    let r = (u + 1.0) / 2.0 * r_max;
    let theta = v * std::f64::consts::PI;
    let (f, rv) = (agent.dir.vec(), agent.dir.right_vec());
    let dx = r * (theta.cos() * f.x as f64 + theta.sin() * rv.x as f64);
    let dy = r * (theta.cos() * f.y as f64 + theta.sin() * rv.y as f64);
    Pos::new(
        agent.pos.x + dx.round() as i32,
        agent.pos.y + dy.round() as i32,
    )
}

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
        })
    }

    /// The task settings the policy was trained with.
    pub fn config(&self) -> &GlobalConfig {
        &self.cfg
    }
}

impl Proposer for PolarProposer {
    fn name(&self) -> &'static str {
        "polar"
    }

    fn uses_frontiers(&self) -> bool {
        false
    }

    fn check_side(&self, side: usize) -> Result<()> {
        let want = self.agent.policy().obs_dim();
        let got = polar_layout(&self.cfg, side).len();
        if want != got {
            return Err(Error::Mismatch(format!(
                "the polar policy reads {want} values but its {:?}-frame observation of a canvas \
                 of side {side} has {got}",
                self.cfg.frame
            )));
        }
        Ok(())
    }

    fn reset(&mut self, env_seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(fnav_mapping::explorer::mix_seed(self.seed, env_seed));
    }

    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
        write_polar_obs(&self.cfg, ctx.map, ctx.history, &mut self.obs);
        self.agent.act(
            &self.obs,
            &[false],
            None,
            self.mode,
            &mut self.rng,
            &mut self.acted,
        );
        let (u, v) = (self.acted.continuous[0], self.acted.continuous[1]);
        Some(polar_cell(
            ctx.map.agent(),
            self.cfg.r_max,
            u as f64,
            v as f64,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_tasks::global_task::GlobalTask;
    use rand::Rng;

    /// In the same state (the task's own map, the same proposals), the observation and the
    /// polar cells equal the global task's, in both frames.
    #[test]
    fn observation_and_cells_equal_the_global_task() {
        for frame in [GlobalFrame::World, GlobalFrame::Agent] {
            let cfg = GlobalConfig {
                frame,
                ..GlobalConfig::default()
            };
            let mut task = GlobalTask::new(cfg.clone()).unwrap();
            task.reset(100_003);
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut history: Vec<(Pos, bool)> = Vec::new();
            let lay = task.obs_layout();
            assert_eq!(lay, polar_layout(&cfg, task.executor().map().side()));
            let (mut want, mut got) = (vec![0.0; lay.len()], vec![9.0; lay.len()]);
            let mut used = 0;
            for n in 0..60 {
                task.write_obs(&mut want);
                write_polar_obs(&cfg, task.executor().map(), &history, &mut got);
                assert_eq!(got, want, "{frame:?}, proposal {n}");
                let (u, v) = (rng.random_range(-1.2..1.2), rng.random_range(-1.2..1.2));
                let g = polar_cell(task.executor().map().agent(), cfg.r_max, u, v);
                assert_eq!(g, task.polar_target(u, v));
                let out = task.step_polar(u, v);
                history.insert(0, (g, out.waste.is_none()));
                history.truncate(HISTORY);
                used += out.waste.is_none() as u32;
                if out.covered {
                    break;
                }
            }
            assert!(
                used >= 3 && history.iter().any(|h| !h.1),
                "used and wasted both seen"
            );
        }
    }

    #[test]
    fn the_shipped_polar_policy_loads_and_samples_per_episode_streams() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/global_sparse.safetensors");
        let (net, cfg) = load_polar_policy(&path, &crate::default_device()).unwrap();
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
        let e = load_polar_policy(missing, &crate::default_device()).unwrap_err();
        assert!(e.to_string().contains("no/such/weights.safetensors"), "{e}");
    }
}
