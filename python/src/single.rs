//! One env for `frontier_nav.FrontierNavEnv`: MiniGrid's `reset` / `step` / `render`.

use fnav_world::Env;
use fnav_world::np_rng::NpRandom;
use fnav_world::render::{self, TileRenderer};
use numpy::{PyArray3, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors;
use crate::layout::{self, Spec};

/// One MiniGrid-compatible env. Seeding follows MiniGrid: `reset(seed)` starts numpy's
/// `PCG64(SeedSequence(seed))` and `reset(None)` draws the next layout from the same generator,
/// so a seed given once fixes every later episode, as in MiniGrid.
#[pyclass(module = "frontier_nav._frontier_nav")]
pub struct CoreEnv {
    env: Env,
    /// MiniGrid's `np_random`; `None` until the first seeded reset.
    rng: Option<NpRandom>,
    /// Whether `reset` has been called (stepping before is an error, as in gymnasium).
    ready: bool,
    closed: bool,
    renderer: Option<TileRenderer>,
}

impl CoreEnv {
    fn check_open(&self, call: &str) -> PyResult<()> {
        if self.closed {
            return Err(errors::lifecycle(&format!("{call}() on a closed env")));
        }
        Ok(())
    }

    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray3<u8>>, u8)> {
        let v = self.env.view_size();
        let img = PyArray3::<u8>::zeros(py, [v, v, 3], false);
        {
            let mut rw = img.readwrite();
            let out = rw
                .as_slice_mut()
                .map_err(|e| errors::lifecycle(&e.to_string()))?;
            self.env.observe(out);
        }
        Ok((img, self.env.agent_dir() as u8))
    }
}

#[pymethods]
impl CoreEnv {
    /// An env for a layout id or a text map (exactly one), with MiniGrid's constructor kwargs.
    #[new]
    #[pyo3(signature = (layout=None, *, text=None, max_steps=None, agent_view_size=7, see_through_walls=None))]
    fn new(
        layout: Option<&str>,
        text: Option<&str>,
        max_steps: Option<u32>,
        agent_view_size: usize,
        see_through_walls: Option<bool>,
    ) -> PyResult<CoreEnv> {
        let env = Spec {
            layout,
            text,
            max_steps,
            agent_view_size,
            see_through_walls,
        }
        .build()?;
        Ok(CoreEnv {
            env,
            rng: None,
            ready: false,
            closed: false,
            renderer: None,
        })
    }

    /// MiniGrid's `reset(seed=seed)`; returns `(image, direction)`. Without a seed the next
    /// layout comes from the generator of the last seeded reset (the first reset needs one).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray3<u8>>, u8)> {
        self.check_open("reset")?;
        if let Some(s) = seed {
            self.rng = Some(NpRandom::from_seed(s));
        }
        let rng = self.rng.as_mut().ok_or_else(|| {
            errors::value("the first reset() needs a seed (the Python layer draws one)".into())
        })?;
        self.env.reset_with_rng(rng);
        self.ready = true;
        self.observation(py)
    }

    /// MiniGrid's `step(action)`: `(image, direction, reward, terminated, truncated)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: i64,
    ) -> PyResult<(Bound<'py, PyArray3<u8>>, u8, f64, bool, bool)> {
        self.check_open("step")?;
        if !self.ready {
            return Err(errors::lifecycle("step() before reset()"));
        }
        let out = self.env.step(layout::action(action)?);
        let (img, dir) = self.observation(py)?;
        Ok((img, dir, out.reward, out.terminated, out.truncated))
    }

    /// MiniGrid's `render()` in `rgb_array` mode: the whole grid at `tile_size` pixels a cell,
    /// the agent, and the cells of its view highlighted; `(H * tile, W * tile, 3)` uint8.
    #[pyo3(signature = (tile_size=32))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        tile_size: u32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        self.check_open("render")?;
        if !self.ready {
            return Err(errors::lifecycle("render() before reset()"));
        }
        let r = match &mut self.renderer {
            Some(r) if r.tile_size() == tile_size => r,
            slot => slot.insert(TileRenderer::try_new(tile_size).map_err(errors::to_py)?),
        };
        let img = render::try_render_env(r, &mut self.env).map_err(errors::to_py)?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        let arr = PyArray3::<u8>::zeros(py, [h, w, 3], false);
        arr.readwrite()
            .as_slice_mut()
            .map_err(|e| errors::lifecycle(&e.to_string()))?
            .copy_from_slice(img.as_raw());
        Ok(arr)
    }

    /// Frees nothing but marks the env closed: later calls raise instead of stepping.
    fn close(&mut self) {
        self.closed = true;
    }

    /// Whether `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.closed
    }

    /// The layout id (canonical for FrontierNav ids; `fixed-WxH` for text maps).
    #[getter]
    fn layout_id(&self) -> String {
        self.env.layout().id()
    }

    /// Grid `(width, height)`.
    #[getter]
    fn size(&self) -> (usize, usize) {
        (self.env.grid().width(), self.env.grid().height())
    }

    /// Truncation limit (`max_steps`).
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.max_steps()
    }

    /// Side of the egocentric view.
    #[getter]
    fn agent_view_size(&self) -> usize {
        self.env.view_size()
    }

    /// MiniGrid's `see_through_walls`.
    #[getter]
    fn see_through_walls(&self) -> bool {
        self.env.see_through_walls()
    }

    /// Steps taken in this episode.
    #[getter]
    fn step_count(&self) -> u32 {
        self.env.step_count()
    }

    /// Agent position `(x, y)`.
    #[getter]
    fn agent_pos(&self) -> (i32, i32) {
        let p = self.env.agent_pos();
        (p.x, p.y)
    }

    /// Agent heading (0 = +x, 1 = +y, 2 = -x, 3 = -y).
    #[getter]
    fn agent_dir(&self) -> u8 {
        self.env.agent_dir() as u8
    }

    /// MiniGrid's `grid.encode()`: `(W, H, 3)` uint8 indexed `[x][y]` (without the agent).
    fn grid_encoding<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let g = self.env.grid();
        let (w, h) = (g.width(), g.height());
        let arr = PyArray3::<u8>::zeros(py, [w, h, 3], false);
        {
            let mut rw = arr.readwrite();
            let out = rw
                .as_slice_mut()
                .map_err(|e| errors::lifecycle(&e.to_string()))?;
            for (x, col) in g.encode().iter().enumerate() {
                for (y, c) in col.iter().enumerate() {
                    out[(x * h + y) * 3..(x * h + y) * 3 + 3].copy_from_slice(c);
                }
            }
        }
        Ok(arr)
    }
}
