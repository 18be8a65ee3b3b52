//! The dense layer and activation of the hand-written acting kernels
//! ([`crate::frontier`], [`crate::conv_lstm`]): a linear layer's weights in flat arrays,
//! applied with zero inputs skipped. Everything here is `#[inline(always)]`, so
//! it is compiled into each kernel's vectorised (pulp-dispatched) body.

/// A dense layer `y = b + x W` with `W` stored `[d_in][d_out]` row-major (burn's layout).
#[derive(Clone, Debug)]
pub(crate) struct Dense {
    w: Vec<f32>,
    b: Vec<f32>,
    pub(crate) d_out: usize,
}

impl Dense {
    /// A layer of weights `w` (`[d_in][d_out]`, row-major) and bias `b` (`[d_out]`).
    pub(crate) fn new(w: Vec<f32>, b: Vec<f32>, d_out: usize) -> Dense {
        debug_assert!(d_out > 0 && b.len() == d_out && w.len().is_multiple_of(d_out));
        Dense { w, b, d_out }
    }

    /// Inputs it reads.
    pub(crate) fn d_in(&self) -> usize {
        self.w.len() / self.d_out
    }

    /// `out = b + x W`, terms with `x_i == 0` skipped (they add exactly zero); the non-zero
    /// list lives in `scratch`, which the kernel keeps between calls so that nothing is
    /// zeroed per call (a stack list cost a 3 KB memset a call, several percent of a
    /// ConvLSTM step).
    #[inline(always)]
    pub(crate) fn forward(&self, x: &[f32], out: &mut [f32], scratch: &mut Scratch) {
        out.copy_from_slice(&self.b);
        self.add(x, out, scratch);
    }

    /// `out += x W` (no bias), zero terms skipped.
    ///
    /// The input is read in blocks of [`BLOCK`]: a branch-free pass lists the block's non-zero
    /// entries (ReLU outputs are zero about half the time, at random, so a branch per input
    /// mispredicts often), then the listed rows are added into the outputs a [`LANES`]-wide
    /// chunk at a time, the chunk held in registers across all the rows, so each output is
    /// loaded and stored once per block instead of once per row. Every output still sees the
    /// same additions in the same order (the rows in input order, no fused multiply-add), so
    /// the bits are those of the one-row-at-a-time loop.
    #[inline(always)]
    pub(crate) fn add(&self, x: &[f32], out: &mut [f32], scratch: &mut Scratch) {
        scratch.vals.resize(BLOCK, 0.0);
        scratch.rows.resize(BLOCK, 0);
        self.add_listed(x, out, &mut scratch.vals, &mut scratch.rows);
    }

    /// [`Dense::add`] with `BLOCK`-long lists `vals` and `rows` (any contents).
    #[inline(always)]
    fn add_listed(&self, x: &[f32], out: &mut [f32], vals: &mut [f32], rows: &mut [usize]) {
        let d = self.d_out;
        let out = &mut out[..d];
        let (vals, rows) = (&mut vals[..BLOCK], &mut rows[..BLOCK]);
        for (b, block) in x.chunks(BLOCK).enumerate() {
            let mut n = 0;
            for (k, &xi) in block.iter().enumerate() {
                vals[n] = xi;
                rows[n] = (b * BLOCK + k) * d;
                n += usize::from(xi != 0.0);
            }
            let (vals, rows) = (&vals[..n], &rows[..n]);
            let mut chunks = out.chunks_exact_mut(LANES);
            let mut j0 = 0;
            for chunk in &mut chunks {
                let mut acc = [0.0f32; LANES];
                acc.copy_from_slice(chunk);
                for (&a, &r) in vals.iter().zip(rows) {
                    let w: &[f32; LANES] = self.w[r + j0..r + j0 + LANES].try_into().unwrap();
                    for l in 0..LANES {
                        acc[l] += a * w[l];
                    }
                }
                chunk.copy_from_slice(&acc);
                j0 += LANES;
            }
            let tail = chunks.into_remainder();
            if !tail.is_empty() {
                for (&a, &r) in vals.iter().zip(rows) {
                    let w = &self.w[r + j0..r + j0 + tail.len()];
                    for (o, &wv) in tail.iter_mut().zip(w) {
                        *o += a * wv;
                    }
                }
            }
        }
    }
}

/// The non-zero list of [`Dense::add`], kept by a kernel between calls.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    vals: Vec<f32>,
    rows: Vec<usize>,
}

/// Inputs listed per block by [`Dense::add`].
const BLOCK: usize = 256;

/// Outputs held in registers at a time by [`Dense::add`]: four AVX2 vectors.
const LANES: usize = 32;

/// burn-flex's sigmoid, branch for branch (the ConvLSTM's gates and the MLP's `fast_tanh`).
#[inline(always)]
pub(crate) fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// `max(x, 0)` in place.
#[inline(always)]
pub(crate) fn relu(v: &mut [f32]) {
    for x in v {
        *x = x.max(0.0);
    }
}

/// Runs `op` compiled for AVX2 where the CPU has it (pulp's runtime dispatch), else for the
/// build's baseline (SSE2). The kernels' loops are auto-vectorised adds and multiplies, never
/// fused, so both paths give the same bits.
#[inline]
pub(crate) fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return pulp::Simd::vectorize(simd, op);
    }
    pulp::Simd::vectorize(pulp::Scalar::new(), op)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grouped rows give the one-row loop's bits: random weights and inputs (a third of
    /// them zero), input counts that are and are not multiples of four, odd output widths.
    #[test]
    fn grouped_rows_add_exactly_as_one_row_at_a_time() {
        let mut state = 0x1234_5678_9ABC_DEF0u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32 / (1u64 << 24) as f32) * 4.0 - 2.0
        };
        for (d_in, d_out) in [(1, 1), (3, 5), (4, 8), (13, 7), (64, 33), (295, 512)] {
            let w: Vec<f32> = (0..d_in * d_out).map(|_| next()).collect();
            let b: Vec<f32> = (0..d_out).map(|_| next()).collect();
            let layer = Dense::new(w.clone(), b.clone(), d_out);
            for _ in 0..5 {
                let x: Vec<f32> = (0..d_in)
                    .map(|_| {
                        let v = next();
                        if v < -0.7 { 0.0 } else { v * 1e3 }
                    })
                    .collect();
                let mut want = b.clone();
                for (i, &xi) in x.iter().enumerate() {
                    if xi != 0.0 {
                        for (o, &wv) in want.iter_mut().zip(&w[i * d_out..(i + 1) * d_out]) {
                            *o += xi * wv;
                        }
                    }
                }
                let mut got = vec![0.0; d_out];
                layer.forward(&x, &mut got, &mut Scratch::default());
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "{d_in} x {d_out}");
            }
        }
    }
}
