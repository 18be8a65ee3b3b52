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
        debug_assert!(d_out > 0 && b.len() == d_out && w.len() % d_out == 0);
        Dense { w, b, d_out }
    }

    /// Inputs it reads.
    pub(crate) fn d_in(&self) -> usize {
        self.w.len() / self.d_out
    }

    /// `out = b + x W`, terms with `x_i == 0` skipped (they add exactly zero).
    #[inline(always)]
    pub(crate) fn forward(&self, x: &[f32], out: &mut [f32]) {
        out.copy_from_slice(&self.b);
        self.add(x, out);
    }

    /// `out += x W` (no bias), zero terms skipped.
    #[inline(always)]
    pub(crate) fn add(&self, x: &[f32], out: &mut [f32]) {
        let d = self.d_out;
        for (i, &xi) in x.iter().enumerate() {
            if xi == 0.0 {
                continue;
            }
            let row = &self.w[i * d..(i + 1) * d];
            for (o, &w) in out.iter_mut().zip(row) {
                *o += xi * w;
            }
        }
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
