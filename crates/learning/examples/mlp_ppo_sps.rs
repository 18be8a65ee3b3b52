//! Measures the PPO trainer's throughput with the paper's global-policy MLP (64-64, Gaussian
//! head) on a stand-in env that costs nothing, so the figure is the learning stack's own:
//! rollout inference plus updates, in env steps (proposals) per second.
//!
//! `cargo run --release -p fnav-learning --example mlp_ppo_sps [OBS_DIM] [EPOCHS] [SHARDS] [ACTIVE]`
//!
//! The observation's first `ACTIVE` values (default: all) change every step, the rest stay 0,
//! as on the world-frame canvas (about 650 of 1,622 ever non-zero on FourRooms); `SHARDS` is
//! `ppo.grad_shards` (default: its default).

use std::time::Instant;

use fnav_learning::Result;
use fnav_learning::env::{ActionSpace, Actions, EnvSpec, StepBuffers, VecEnv};
use fnav_learning::nets::MlpPolicyConfig;
use fnav_learning::ppo::{PpoConfig, Trainer};

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Observations that change every step, a reward for moving right, episodes of 100 steps.
struct Stand {
    n: usize,
    dim: usize,
    active: usize,
    t: Vec<u32>,
}

impl VecEnv for Stand {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.n,
            obs_dim: self.dim,
            action_space: ActionSpace::Continuous { dim: 2 },
            action_masks: false,
        }
    }

    fn reset(&mut self, _seed: u64, buf: &mut StepBuffers) -> Result<()> {
        self.t.fill(0);
        buf.obs.fill(0.0);
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        let Actions::Continuous(a) = actions else {
            unreachable!()
        };
        for i in 0..self.n {
            self.t[i] += 1;
            buf.rewards[i] = a[2 * i].clamp(-1.0, 1.0);
            buf.terminated[i] = false;
            buf.truncated[i] = self.t[i] >= 100;
            if buf.truncated[i] {
                self.t[i] = 0;
            }
            let o = &mut buf.obs[i * self.dim..(i + 1) * self.dim];
            let t = self.t[i] as usize;
            for (j, x) in o[..self.active].iter_mut().enumerate() {
                *x = if (j * 7 + t * 13 + i).is_multiple_of(3) {
                    -1.0
                } else {
                    1.0
                };
            }
        }
        Ok(())
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dim = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1600);
    let epochs = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let shards = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(PpoConfig::default().grad_shards);
    let active = args
        .get(4)
        .and_then(|s| s.parse().ok())
        .unwrap_or(dim)
        .min(dim);
    let (n, steps) = (8, 256);
    let config = PpoConfig {
        total_timesteps: 20 * (n * steps) as u64,
        num_steps: steps,
        update_epochs: epochs,
        grad_shards: shards,
        ..Default::default()
    };
    let device = fnav_learning::default_device();
    let net = MlpPolicyConfig {
        obs_dim: dim,
        ..Default::default()
    };
    let policy = net.init(&device, 0).expect("valid network");
    let env = Stand {
        n,
        dim,
        active,
        t: vec![0; n],
    };
    let mut trainer = Trainer::new(config, policy, env, device).expect("valid trainer");
    let t0 = Instant::now();
    trainer.train(|_, _| Ok(())).expect("training");
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "mlp ppo: obs {dim} ({active} active), {n} envs x {steps} steps, {epochs} epochs x 4 \
         minibatches, {shards} shards: {:.0} steps/s \
         ({} steps in {secs:.2} s; 1M steps would take {:.0} s)",
        trainer.global_step() as f64 / secs,
        trainer.global_step(),
        1e6 / (trainer.global_step() as f64 / secs)
    );
}
