//! [`EpisodeGif`]: an episode observer that draws every step into a [`GifWriter`].

use std::path::Path;

use fnav_mapping::{DecisionRecord, EpisodeObserver, Executor, Frontiers, StepRecord};
use fnav_world::render::TileRenderer;
use fnav_world::{Action, Pos};
use image::RgbImage;

use super::GifWriter;
use crate::map_render::{self, Overlay, Window};
use crate::{Error, Result};

/// An [`EpisodeObserver`] that renders every step of an episode into a [`GifWriter`].
pub struct EpisodeGif {
    renderer: TileRenderer,
    gif: Option<GifWriter>,
    /// Frame 0 (after the first observation), held until the first plan is known.
    first: Option<Executor>,
    frontiers: Frontiers,
    plan: Vec<Action>,
    plan_step: u32,
    /// Cells the agent drove through since a decision that came without a plan (local policy).
    trail: Vec<Pos>,
    driven: bool,
    target: Option<Pos>,
    error: Option<Error>,
}

impl EpisodeGif {
    /// A recorder drawing `tile`-pixel tiles.
    pub fn new(tile: u32) -> EpisodeGif {
        EpisodeGif {
            renderer: TileRenderer::new(tile),
            gif: None,
            first: None,
            frontiers: Frontiers::new(),
            plan: Vec::new(),
            plan_step: 0,
            trail: Vec::new(),
            driven: false,
            target: None,
            error: None,
        }
    }

    /// The frame for the executor's current state.
    fn frame(&mut self, exec: &Executor) -> RgbImage {
        let map = exec.map();
        self.frontiers.detect(map);
        let done = (exec.steps() - self.plan_step) as usize;
        let plan = self.plan.get(done..).unwrap_or(&[]);
        let t = self.renderer.tile_size();
        let truth = map_render::true_map(&mut self.renderer, exec.env());
        let overlay = Overlay {
            frontiers: Some(&self.frontiers),
            target: self.target,
            plan,
            trail: &self.trail,
            agent: true,
        };
        let seen = map_render::observed_map(&mut self.renderer, map, Window::world(map), &overlay);
        let both = map_render::side_by_side(&[&truth, &seen], t / 2);
        map_render::with_status(&both, t, exec.steps(), exec.coverage().fraction())
    }

    fn emit(&mut self, exec: &Executor) {
        if self.error.is_some() {
            return;
        }
        let img = self.frame(exec);
        let res = match &mut self.gif {
            Some(g) => g.push(&img),
            None => GifWriter::new(img.width(), img.height()).and_then(|mut g| {
                let r = g.push(&img);
                self.gif = Some(g);
                r
            }),
        };
        if let Err(e) = res {
            self.error = Some(e);
        }
    }

    fn flush_first(&mut self) {
        if let Some(exec) = self.first.take() {
            self.emit(&exec);
        }
    }

    /// Writes the GIF to `path` atomically; returns `(frames, bytes)`.
    pub fn save(mut self, path: &Path) -> Result<(usize, usize)> {
        self.flush_first();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let gif = self
            .gif
            .take()
            .ok_or_else(|| Error::Gif("the episode produced no frame".into()))?;
        let frames = gif.frames();
        Ok((frames, gif.save(path)?))
    }
}

impl EpisodeObserver for EpisodeGif {
    fn on_reset(&mut self, exec: &Executor) {
        self.plan.clear();
        self.target = None;
        self.plan_step = 0;
        self.trail.clear();
        self.driven = false;
        // Cloning the executor once per episode keeps frame 0 until the first plan is known.
        self.first = Some(exec.clone());
    }

    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        self.plan.clear();
        self.plan.extend_from_slice(rec.plan);
        self.plan_step = rec.step;
        self.trail.clear();
        self.driven = rec.plan.is_empty();
        self.target = Some(rec.target);
        self.flush_first();
    }

    fn on_step(&mut self, exec: &Executor, rec: &StepRecord) {
        if self.driven && self.trail.last() != Some(&rec.agent.pos) {
            self.trail.push(rec.agent.pos);
        }
        self.flush_first();
        self.emit(exec);
    }
}
