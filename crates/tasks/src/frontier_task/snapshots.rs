//! Compact decision snapshots, shared by the imitation set ([`super::ImitationSet`]) and the
//! cost-to-go set ([`super::ReturnSet`]): per decision the observed map as one byte per cell
//! (0 unseen, 1 traversable, 2 blocked) cropped to the seen bounding box (everything outside is
//! unseen), the agent's canvas cell and the candidates' feature rows. [`Snapshots::write_obs`]
//! writes the live task's observation back bit for bit (tests in both users check it).

use fnav_world::Pos;

use super::features::{BLOCKED, CodeMap};
use super::{FrontierObsLayout, MAP_CHANNELS, RowLayout};
use crate::error::{Error, Result};
use crate::npz::{Array, NpzReader, NpzWriter};

/// Decision snapshots in one observation layout (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Snapshots {
    pub layout: FrontierObsLayout,
    agent: Vec<u32>,
    crop: Vec<[u16; 4]>,
    code_offset: Vec<u64>,
    codes: Vec<u8>,
    cand_offset: Vec<u64>,
    feats: Vec<f32>,
}

impl Snapshots {
    /// No snapshots yet.
    pub fn new(layout: FrontierObsLayout) -> Snapshots {
        Snapshots {
            layout,
            agent: Vec::new(),
            crop: Vec::new(),
            code_offset: vec![0],
            codes: Vec::new(),
            cand_offset: vec![0],
            feats: Vec::new(),
        }
    }

    /// Number of snapshots.
    pub fn len(&self) -> usize {
        self.agent.len()
    }

    /// Candidates of snapshot `i`.
    pub fn count(&self, i: usize) -> usize {
        (self.cand_offset[i + 1] - self.cand_offset[i]) as usize
    }

    /// Index of snapshot `i`'s first candidate row among all rows (the rows of later
    /// snapshots follow in order), for per-candidate data kept beside the snapshots.
    pub fn first_row(&self, i: usize) -> usize {
        self.cand_offset[i] as usize
    }

    /// Total candidate rows.
    pub fn rows(&self) -> usize {
        self.feats.len() / self.layout.cand_features
    }

    /// Adds a snapshot of `map` (side `layout.side`) with the agent at `agent` and the
    /// candidates' rows `rows` (a whole number of rows, at most `max_candidates`).
    pub fn push(&mut self, map: &impl CodeMap, agent: Pos, rows: &[f32]) {
        let side = self.layout.side;
        debug_assert_eq!(map.side(), side);
        let f = self.layout.cand_features;
        debug_assert!(rows.len().is_multiple_of(f));
        debug_assert!(rows.len() / f <= self.layout.max_candidates);
        let (mut x0, mut y0, mut x1, mut y1) = (side, side, 0, 0);
        for i in 0..side * side {
            if map.code(i) != 0 {
                let (x, y) = (i / side, i % side);
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
        // Everything seen lies in the bounding box; an empty box cannot happen (the start
        // cell is seen) but is kept well-defined.
        let (w, h) = if x1 >= x0 {
            (x1 - x0 + 1, y1 - y0 + 1)
        } else {
            (0, 0)
        };
        for x in x0..x0 + w {
            for y in y0..y0 + h {
                self.codes.push(map.code(x * side + y));
            }
        }
        self.code_offset.push(self.codes.len() as u64);
        self.crop.push([x0 as u16, y0 as u16, w as u16, h as u16]);
        self.agent
            .push((agent.x as usize * side + agent.y as usize) as u32);
        self.feats.extend_from_slice(rows);
        self.cand_offset.push((self.feats.len() / f) as u64);
    }

    /// Appends every snapshot of `other` (same layout).
    pub fn extend(&mut self, other: &Snapshots) {
        debug_assert_eq!(self.layout, other.layout);
        let (c0, r0) = (self.codes.len() as u64, self.rows() as u64);
        self.agent.extend_from_slice(&other.agent);
        self.crop.extend_from_slice(&other.crop);
        self.codes.extend_from_slice(&other.codes);
        self.feats.extend_from_slice(&other.feats);
        self.code_offset
            .extend(other.code_offset[1..].iter().map(|o| o + c0));
        self.cand_offset
            .extend(other.cand_offset[1..].iter().map(|o| o + r0));
    }

    /// Frees spare capacity once loading is done.
    pub fn shrink_to_fit(&mut self) {
        self.codes.shrink_to_fit();
        self.feats.shrink_to_fit();
    }

    /// Bytes of heap held (capacities), for memory reports.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.agent.capacity() * size_of::<u32>()
            + self.crop.capacity() * size_of::<[u16; 4]>()
            + self.code_offset.capacity() * size_of::<u64>()
            + self.codes.capacity()
            + self.cand_offset.capacity() * size_of::<u64>()
            + self.feats.capacity() * size_of::<f32>()
    }

    /// Writes snapshot `i`'s observation and mask exactly as the live
    /// [`super::write_map_planes`] and [`super::write_candidates`] did.
    ///
    /// # Panics
    /// If `i >= len` or the buffers are shorter than the layout says.
    pub fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]) {
        let l = self.layout;
        let side = l.side;
        let n = side * side;
        let (planes, cands) = obs[..l.obs_dim()].split_at_mut(l.map_len());
        planes.fill(0.0);
        planes[2 * n..3 * n].fill(1.0);
        let [x0, y0, w, h] = self.crop[i].map(|v| v as usize);
        let codes = &self.codes[self.code_offset[i] as usize..self.code_offset[i + 1] as usize];
        for dx in 0..w {
            for dy in 0..h {
                let c = codes[dx * h + dy];
                if c != 0 {
                    let cell = (x0 + dx) * side + y0 + dy;
                    planes[2 * n + cell] = 0.0;
                    planes[(c as usize - 1) * n + cell] = 1.0;
                }
            }
        }
        debug_assert_eq!(MAP_CHANNELS, 4);
        planes[3 * n + self.agent[i] as usize] = 1.0;
        let (r0, r1) = (
            self.cand_offset[i] as usize,
            self.cand_offset[i + 1] as usize,
        );
        let count = r1 - r0;
        cands.fill(0.0);
        let f = l.cand_features;
        cands[..count * f].copy_from_slice(&self.feats[r0 * f..r1 * f]);
        for (k, m) in mask[..l.max_candidates].iter_mut().enumerate() {
            *m = k < count;
        }
    }

    /// Adds the snapshot arrays to an archive (`snap_*`, with the layout as `snap_layout`).
    pub fn save<W: std::io::Write>(&self, w: &mut NpzWriter<W>) -> Result<()> {
        let l = self.layout;
        w.add(
            "snap_layout",
            &[2],
            &[l.side as u64, l.max_candidates as u64],
        )?;
        w.add("snap_agent", &[self.agent.len()], &self.agent)?;
        let crop: Vec<u16> = self.crop.iter().flatten().copied().collect();
        w.add("snap_crop", &[self.crop.len(), 4], &crop)?;
        w.add(
            "snap_code_offset",
            &[self.code_offset.len()],
            &self.code_offset,
        )?;
        w.add("snap_codes", &[self.codes.len()], &self.codes)?;
        w.add(
            "snap_cand_offset",
            &[self.cand_offset.len()],
            &self.cand_offset,
        )?;
        w.add("snap_feats", &[self.rows(), l.cand_features], &self.feats)?;
        Ok(())
    }

    /// Reads what [`Snapshots::save`] wrote, checking every array against the others so that
    /// [`Snapshots::write_obs`] cannot index out of bounds; `what` names the file in errors.
    pub fn load<R: std::io::Read + std::io::Seek>(
        r: &mut NpzReader<R>,
        what: &str,
    ) -> Result<Snapshots> {
        let bad = |m: String| Error::Format(format!("{what}: {m}"));
        let layout: Array<u64> = r.read("snap_layout")?;
        let [side, max_candidates] = layout.data[..] else {
            return Err(bad("snap_layout must hold 2 values".into()));
        };
        let (side, max_candidates) = (side as usize, max_candidates as usize);
        if !(1..=4096).contains(&side) || !(1..=4096).contains(&max_candidates) {
            return Err(bad(format!(
                "snap_layout side {side} / candidates {max_candidates} out of range"
            )));
        }
        let agent = r.read::<u32>("snap_agent")?.data;
        let crop_a = r.read::<u16>("snap_crop")?;
        let code_offset = r.read::<u64>("snap_code_offset")?.data;
        let codes = r.read::<u8>("snap_codes")?.data;
        let cand_offset = r.read::<u64>("snap_cand_offset")?.data;
        let feats_a = r.read::<f32>("snap_feats")?;
        let d = agent.len();
        let f = feats_a.shape.get(1).copied().unwrap_or(0);
        let features_ok = RowLayout::of_width(f).is_some();
        if crop_a.shape != [d, 4] || feats_a.shape.len() != 2 || !features_ok {
            return Err(bad(format!(
                "snap_crop {:?} / snap_feats {:?} do not fit {d} snapshots of {} features",
                crop_a.shape,
                feats_a.shape,
                RowLayout::widths()
            )));
        }
        let monotone = |o: &[u64], end: usize| {
            o.len() == d + 1
                && o[0] == 0
                && o.windows(2).all(|w| w[0] <= w[1])
                && o[d] == end as u64
        };
        let rows = feats_a.shape[0];
        if !monotone(&code_offset, codes.len()) || !monotone(&cand_offset, rows) {
            return Err(bad("snapshot offsets are not 0..=N increasing".into()));
        }
        let crop: Vec<[u16; 4]> = crop_a
            .data
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        for i in 0..d {
            let [x0, y0, w, h] = crop[i].map(|v| v as usize);
            let len = (code_offset[i + 1] - code_offset[i]) as usize;
            let count = (cand_offset[i + 1] - cand_offset[i]) as usize;
            if x0 + w > side || y0 + h > side || w * h != len {
                return Err(bad(format!(
                    "snapshot {i}: crop {:?} does not fit",
                    crop[i]
                )));
            }
            if agent[i] as usize >= side * side || count > max_candidates {
                return Err(bad(format!(
                    "snapshot {i}: agent cell or candidate count out of range"
                )));
            }
        }
        if codes.iter().any(|&c| c > BLOCKED) {
            return Err(bad("snap_codes holds a code above 2".into()));
        }
        Ok(Snapshots {
            layout: FrontierObsLayout {
                side,
                max_candidates,
                cand_features: f,
            },
            agent,
            crop,
            code_offset,
            codes,
            cand_offset,
            feats: feats_a.data,
        })
    }
}
