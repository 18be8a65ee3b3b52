//! Many environments stepped together into caller-owned flat buffers, parallel over cores.
//!
//! Seeds: with master seed `S` and `n` envs, env `i`'s `k`-th episode uses layout seed
//! `S + i + k * n`, so the envs together walk the consecutive seeds `S, S + 1, ...` of
//! DESIGN.md and a run is reproducible whatever the thread count. Episodes auto-reset: the
//! observation written for an env whose episode just ended is the first one of its next episode.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::action::Action;
use crate::env::Env;
use crate::error::{Error, Result};
use crate::layout::Layout;

/// Chunk of envs one rayon task steps; small batches run on the calling thread.
const MIN_ENVS_PER_TASK: usize = 32;

/// `n` copies of one layout with auto-reset.
#[derive(Clone, Debug)]
pub struct VecEnv {
    envs: Vec<Env>,
    episode: Vec<u64>,
    master_seed: u64,
    obs_len: usize,
}

impl VecEnv {
    /// `n` envs of `layout` with the given view size; call [`VecEnv::reset`] first.
    pub fn new(
        layout: Arc<dyn Layout>,
        n: usize,
        view_size: usize,
        master_seed: u64,
    ) -> Result<VecEnv> {
        if n == 0 {
            return Err(Error::Env("a vectorised env needs at least one env".into()));
        }
        let env = Env::new(layout, view_size)?;
        Ok(VecEnv {
            envs: vec![env; n],
            episode: vec![0; n],
            master_seed,
            obs_len: view_size * view_size * 3,
        })
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false (a vectorised env has at least one env).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Bytes of one observation (`V * V * 3`).
    pub fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// The envs (read-only).
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The layout seed env `i` is currently playing.
    pub fn current_seed(&self, i: usize) -> u64 {
        self.master_seed
            .wrapping_add(i as u64)
            .wrapping_add(self.episode[i].wrapping_mul(self.envs.len() as u64))
    }

    fn check(&self, obs: usize, other: &[usize]) -> Result<()> {
        let n = self.envs.len();
        if obs != n * self.obs_len || other.iter().any(|&l| l != n) {
            return Err(Error::Env(format!(
                "buffers for {n} envs need obs {} and {n} per-env slots (got obs {obs}, {other:?})",
                n * self.obs_len
            )));
        }
        Ok(())
    }

    /// Resets every env to its first episode and writes all observations.
    pub fn reset(&mut self, obs: &mut [u8]) -> Result<()> {
        self.check(obs.len(), &[])?;
        self.episode.fill(0);
        let s = self.master_seed;
        self.envs
            .par_iter_mut()
            .zip(obs.par_chunks_mut(self.obs_len))
            .enumerate()
            .with_min_len(MIN_ENVS_PER_TASK)
            .for_each(|(i, (env, o))| {
                env.reset(s.wrapping_add(i as u64));
                env.observe(o);
            });
        Ok(())
    }

    /// Steps every env with its action and writes observations, rewards and end flags.
    pub fn step(
        &mut self,
        actions: &[Action],
        obs: &mut [u8],
        rewards: &mut [f32],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<()> {
        self.check(
            obs.len(),
            &[
                actions.len(),
                rewards.len(),
                terminated.len(),
                truncated.len(),
            ],
        )?;
        let n = self.envs.len() as u64;
        let s = self.master_seed;
        let step_one = |i: usize, env: &mut Env, ep: &mut u64, o: &mut [u8], a: Action| {
            let out = env.step(a);
            if out.done() {
                *ep += 1;
                env.reset(s.wrapping_add(i as u64).wrapping_add(ep.wrapping_mul(n)));
            }
            env.observe(o);
            (out.reward as f32, out.terminated, out.truncated)
        };
        // One contiguous block of envs per thread; the calling thread steps the first block
        // itself while the pool takes the others. A plain parallel iterator made the caller
        // hand every block to the pool and sleep until they were done: two thread hand-offs
        // per step, which cost as much as stepping 256 FourRooms envs.
        let obs_len = self.obs_len;
        let len = self.envs.len();
        let blocks = rayon::current_num_threads()
            .min(len.div_ceil(MIN_ENVS_PER_TASK))
            .max(1);
        let per = len.div_ceil(blocks);
        let mut jobs = self
            .envs
            .chunks_mut(per)
            .zip(self.episode.chunks_mut(per))
            .zip(obs.chunks_mut(per * obs_len))
            .zip(actions.chunks(per))
            .zip(rewards.chunks_mut(per))
            .zip(terminated.chunks_mut(per))
            .zip(truncated.chunks_mut(per))
            .enumerate()
            .map(|(b, ((((((envs, eps), o), acts), r), te), tr))| {
                move || {
                    for (j, env) in envs.iter_mut().enumerate() {
                        let o = &mut o[j * obs_len..(j + 1) * obs_len];
                        (r[j], te[j], tr[j]) = step_one(b * per + j, env, &mut eps[j], o, acts[j]);
                    }
                }
            })
            .collect::<Vec<_>>()
            .into_iter();
        let spawned = jobs.len() - 1;
        let mut first = jobs.next().expect("at least one env");
        let done = AtomicUsize::new(0);
        rayon::in_place_scope(|scope| {
            for mut job in jobs {
                let done = &done;
                scope.spawn(move |_| {
                    job();
                    done.fetch_add(1, Ordering::Release);
                });
            }
            first();
            // Wait for the pool's blocks spinning, briefly, before the scope's own wait puts
            // this thread to sleep: a sleep and a wake-up cost about as much as a block. Past
            // a few microseconds the spin yields, so that on a busy machine the thread it waits
            // for can run here, and past 50 it gives up. (A pool thread does not spin: its
            // wait runs the blocks itself.)
            let started = std::time::Instant::now();
            while rayon::current_thread_index().is_none() && done.load(Ordering::Acquire) < spawned
            {
                let waited = started.elapsed();
                if waited > std::time::Duration::from_micros(50) {
                    break;
                } else if waited > std::time::Duration::from_micros(5) {
                    std::thread::yield_now();
                } else {
                    std::hint::spin_loop();
                }
            }
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vec_env_matches_single_envs_stepped_by_hand() {
        let layout = crate::layout::make("MiniGrid-FourRooms-v0").unwrap();
        let n = 130;
        let mut v = VecEnv::new(layout.clone(), n, 7, 500).unwrap();
        let mut obs = vec![0u8; n * 147];
        v.reset(&mut obs).unwrap();
        let mut singles: Vec<Env> = (0..n)
            .map(|i| {
                let mut e = Env::new(layout.clone(), 7).unwrap();
                e.reset(500 + i as u64);
                e
            })
            .collect();
        let mut eps = vec![0u64; n];
        let (mut r, mut te, mut tr) = (vec![0f32; n], vec![false; n], vec![false; n]);
        let mut one = [0u8; 147];
        for t in 0..250 {
            let acts: Vec<Action> = (0..n)
                .map(|i| Action::ALL[(i * 7 + t * 3 + t / 5) % 7])
                .collect();
            v.step(&acts, &mut obs, &mut r, &mut te, &mut tr).unwrap();
            for i in 0..n {
                let out = singles[i].step(acts[i]);
                assert_eq!(
                    (out.reward as f32, out.terminated, out.truncated),
                    (r[i], te[i], tr[i])
                );
                if out.done() {
                    eps[i] += 1;
                    singles[i].reset(500 + i as u64 + eps[i] * n as u64);
                }
                singles[i].observe(&mut one);
                assert_eq!(&obs[i * 147..(i + 1) * 147], &one[..], "env {i} step {t}");
            }
        }
        assert!(
            eps.iter().all(|&e| e >= 2),
            "episodes of 100 steps must have auto-reset"
        );
        let mut small = vec![0u8; 3];
        assert!(v.reset(&mut small).is_err());
    }
}
