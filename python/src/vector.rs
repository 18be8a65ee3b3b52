//! N envs stepped in Rust for `frontier_nav.FrontierNavVectorEnv`.
//!
//! The numpy arrays that Python sees (`image` (N, V, V, 3) uint8, `direction` (N,) int64,
//! `reward` (N,) float64, `terminated` / `truncated` (N,) bool) are allocated once here and
//! overwritten by every `reset` / `step`: a step creates no Python object per env, and the GIL
//! is released while the envs run, so other Python threads (a learner) go on meanwhile.
//!
//! Autoreset is gymnasium 1.x's `NEXT_STEP` (what `SyncVectorEnv` does by default): an env
//! whose episode ended on step `t` is reset on step `t + 1`, whose action it ignores, and that
//! step reports reward 0 and no end flags. Seeding is `SyncVectorEnv` over MiniGrid's: `reset`
//! seeds env `i` with its own seed (gymnasium passes `S + i`) and later autoresets draw from
//! that env's generator, so this env equals `SyncVectorEnv` of N MiniGrid envs step for step.
//! (`fnav_world::VecEnv` auto-resets in the same step and seeds episode `k` with `S + i + k N`,
//! the trainer's contract; gymnasium users expect the other one, hence this loop.)

use fnav_world::np_rng::NpRandom;
use fnav_world::{Action, Env};
use numpy::{PyArray1, PyArray4, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::errors;
use crate::layout::{self, Spec};

/// Envs one rayon task steps: below a few dozen envs the split costs more than it saves.
const MIN_ENVS_PER_TASK: usize = 32;

/// One env and what its autoreset needs.
#[derive(Clone)]
struct Slot {
    env: Env,
    /// MiniGrid's `np_random` of this env: seeded by `reset`, drawn from by autoresets.
    rng: NpRandom,
    /// The last step ended the episode: the next step resets instead of stepping.
    autoreset: bool,
}

impl Slot {
    /// One NEXT_STEP autoreset step of this env into its rows of the output arrays.
    #[inline]
    fn step(
        &mut self,
        action: Action,
        image: &mut [u8],
        direction: &mut i64,
        reward: &mut f64,
        terminated: &mut bool,
        truncated: &mut bool,
    ) {
        if self.autoreset {
            self.env.reset_with_rng(&mut self.rng);
            self.autoreset = false;
            (*reward, *terminated, *truncated) = (0.0, false, false);
        } else {
            let out = self.env.step(action);
            (*reward, *terminated, *truncated) = (out.reward, out.terminated, out.truncated);
            self.autoreset = out.done();
        }
        self.env.observe(image);
        *direction = self.env.agent_dir() as i64;
    }
}

/// N copies of one layout with NEXT_STEP autoreset, writing into numpy arrays it owns.
#[pyclass(module = "frontier_nav._frontier_nav")]
pub struct CoreVecEnv {
    slots: Vec<Slot>,
    /// Validated actions of the current step (reused: no allocation per step).
    actions: Vec<Action>,
    obs_len: usize,
    image: Py<PyArray4<u8>>,
    direction: Py<PyArray1<i64>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// `None`: step on the calling thread; else a pool of its own (not rayon's global one,
    /// which a host program may size for other work).
    pool: Option<rayon::ThreadPool>,
    ready: bool,
    closed: bool,
}

impl CoreVecEnv {
    fn check_open(&self, call: &str) -> PyResult<()> {
        if self.closed {
            return Err(errors::lifecycle(&format!(
                "{call}() on a closed vector env"
            )));
        }
        Ok(())
    }
}

fn slice_err(e: impl std::fmt::Display) -> PyErr {
    errors::lifecycle(&format!("output array is not contiguous: {e}"))
}

#[pymethods]
impl CoreVecEnv {
    /// `num_envs` envs of one layout id or text map, each as `CoreEnv` would build it;
    /// `num_threads` > 1 steps them on a rayon pool of that many threads.
    #[new]
    #[pyo3(signature = (layout=None, *, num_envs, text=None, max_steps=None, agent_view_size=7, see_through_walls=None, num_threads=1))]
    fn new(
        py: Python<'_>,
        layout: Option<&str>,
        num_envs: usize,
        text: Option<&str>,
        max_steps: Option<u32>,
        agent_view_size: usize,
        see_through_walls: Option<bool>,
        num_threads: usize,
    ) -> PyResult<CoreVecEnv> {
        if num_envs == 0 || num_envs > 1 << 20 {
            return Err(errors::value(format!(
                "num_envs must be in 1..={} (got {num_envs})",
                1 << 20
            )));
        }
        if num_threads == 0 || num_threads > 1024 {
            return Err(errors::value(format!(
                "num_threads must be in 1..=1024 (got {num_threads})"
            )));
        }
        let env = Spec {
            layout,
            text,
            max_steps,
            agent_view_size,
            see_through_walls,
        }
        .build()?;
        let v = env.view_size();
        let slot = Slot {
            env,
            rng: NpRandom::from_seed(0),
            autoreset: false,
        };
        let pool = if num_threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(num_threads)
                    .thread_name(|i| format!("frontier-nav-vec-{i}"))
                    .build()
                    .map_err(|e| errors::lifecycle(&format!("cannot start threads: {e}")))?,
            )
        } else {
            None
        };
        let n = num_envs;
        Ok(CoreVecEnv {
            slots: vec![slot; n],
            actions: vec![Action::Left; n],
            obs_len: v * v * 3,
            image: PyArray4::<u8>::zeros(py, [n, v, v, 3], false).unbind(),
            direction: PyArray1::<i64>::zeros(py, n, false).unbind(),
            reward: PyArray1::<f64>::zeros(py, n, false).unbind(),
            terminated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            truncated: PyArray1::<bool>::zeros(py, n, false).unbind(),
            pool,
            ready: false,
            closed: false,
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The owned output arrays `(image, direction, reward, terminated, truncated)`; every
    /// `reset` / `step` overwrites them in place.
    fn buffers<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Bound<'py, PyArray4<u8>>,
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    ) {
        (
            self.image.bind(py).clone(),
            self.direction.bind(py).clone(),
            self.reward.bind(py).clone(),
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
        )
    }

    /// Resets every env and writes the first observations, clearing rewards and flags: env
    /// `i` restarts its generator from `seeds[i]`, or with `None` draws its next layout from
    /// the generator it has (gymnasium's `reset(seed=None)`; the first reset needs seeds).
    fn reset(&mut self, py: Python<'_>, seeds: Vec<Option<u64>>) -> PyResult<()> {
        self.check_open("reset")?;
        let n = self.slots.len();
        if seeds.len() != n {
            return Err(errors::value(format!(
                "reset needs one seed per env: {n} envs, {} seeds",
                seeds.len()
            )));
        }
        if !self.ready && seeds.iter().any(Option::is_none) {
            return Err(errors::value(
                "the first reset() needs a seed for every env (the Python layer draws them)".into(),
            ));
        }
        let image = self.image.bind(py);
        let mut image = image.readwrite();
        let image = image.as_slice_mut().map_err(slice_err)?;
        let direction = self.direction.bind(py);
        let mut direction = direction.readwrite();
        let direction = direction.as_slice_mut().map_err(slice_err)?;
        let (slots, obs_len) = (&mut self.slots, self.obs_len);
        py.detach(|| {
            for (((slot, &seed), img), dir) in slots
                .iter_mut()
                .zip(&seeds)
                .zip(image.chunks_exact_mut(obs_len))
                .zip(direction.iter_mut())
            {
                if let Some(seed) = seed {
                    slot.rng = NpRandom::from_seed(seed);
                }
                slot.env.reset_with_rng(&mut slot.rng);
                slot.autoreset = false;
                slot.env.observe(img);
                *dir = slot.env.agent_dir() as i64;
            }
        });
        for a in [&self.terminated, &self.truncated] {
            a.bind(py)
                .readwrite()
                .as_slice_mut()
                .map_err(slice_err)?
                .fill(false);
        }
        self.reward
            .bind(py)
            .readwrite()
            .as_slice_mut()
            .map_err(slice_err)?
            .fill(0.0);
        self.ready = true;
        Ok(())
    }

    /// Steps every env with its action (an int64 array of shape `(num_envs,)`, values in
    /// 0..=6) into the owned arrays. Every action is checked before any env moves, so a bad
    /// one leaves all envs as they were.
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray1<'_, i64>) -> PyResult<()> {
        self.check_open("step")?;
        if !self.ready {
            return Err(errors::lifecycle("step() before reset()"));
        }
        let n = self.slots.len();
        if actions.len() != n {
            return Err(errors::value(format!(
                "actions must have shape ({n},), got ({},)",
                actions.len()
            )));
        }
        let acts = actions.as_slice().map_err(slice_err)?;
        for (i, (&a, slot)) in acts.iter().zip(self.actions.iter_mut()).enumerate() {
            *slot = layout::action(a)
                .map_err(|e| errors::value(format!("env {i}: {}", e.value(py))))?;
        }
        let image = self.image.bind(py);
        let mut image = image.readwrite();
        let image = image.as_slice_mut().map_err(slice_err)?;
        let direction = self.direction.bind(py);
        let mut direction = direction.readwrite();
        let direction = direction.as_slice_mut().map_err(slice_err)?;
        let reward = self.reward.bind(py);
        let mut reward = reward.readwrite();
        let reward = reward.as_slice_mut().map_err(slice_err)?;
        let terminated = self.terminated.bind(py);
        let mut terminated = terminated.readwrite();
        let terminated = terminated.as_slice_mut().map_err(slice_err)?;
        let truncated = self.truncated.bind(py);
        let mut truncated = truncated.readwrite();
        let truncated = truncated.as_slice_mut().map_err(slice_err)?;
        let (slots, acts, obs_len, pool) =
            (&mut self.slots, &self.actions, self.obs_len, &self.pool);
        py.detach(|| match pool {
            None => {
                for (i, slot) in slots.iter_mut().enumerate() {
                    slot.step(
                        acts[i],
                        &mut image[i * obs_len..(i + 1) * obs_len],
                        &mut direction[i],
                        &mut reward[i],
                        &mut terminated[i],
                        &mut truncated[i],
                    );
                }
            }
            Some(pool) => pool.install(|| {
                slots
                    .par_iter_mut()
                    .zip(acts.par_iter())
                    .zip(image.par_chunks_mut(obs_len))
                    .zip(direction.par_iter_mut())
                    .zip(reward.par_iter_mut())
                    .zip(terminated.par_iter_mut())
                    .zip(truncated.par_iter_mut())
                    .with_min_len(MIN_ENVS_PER_TASK)
                    .for_each(|((((((slot, &a), img), dir), r), te), tr)| {
                        slot.step(a, img, dir, r, te, tr)
                    });
            }),
        });
        Ok(())
    }

    /// Marks the env closed: later calls raise.
    fn close(&mut self) {
        self.closed = true;
        self.pool = None;
    }

    /// Whether `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.closed
    }

    /// Truncation limit shared by all envs.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.slots[0].env.max_steps()
    }

    /// Side of the egocentric view.
    #[getter]
    fn agent_view_size(&self) -> usize {
        self.slots[0].env.view_size()
    }

    /// Grid `(width, height)` of env 0 (all envs share the layout).
    #[getter]
    fn size(&self) -> (usize, usize) {
        let g = self.slots[0].env.grid();
        (g.width(), g.height())
    }
}
