//! Seeded weight initialisation: orthogonal matrices (Saxe et al. 2013, as CleanRL uses) drawn
//! from the caller's ChaCha RNG, so a network depends only on its seed and never on a backend's
//! global RNG.

use burn::module::Param;
use burn::nn::Linear;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;

use crate::distributions::standard_normal;

/// A `rows x cols` matrix (row-major) with orthonormal rows (if `rows <= cols`) or columns,
/// times `gain`: modified Gram-Schmidt on Gaussian draws, with the sign fix that makes the
/// result uniformly distributed.
pub fn orthogonal<R: Rng + ?Sized>(rows: usize, cols: usize, gain: f32, rng: &mut R) -> Vec<f32> {
    // Work on a tall matrix (t_rows >= t_cols) whose columns become orthonormal.
    let (t_rows, t_cols) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    let mut a: Vec<f64> = (0..t_rows * t_cols)
        .map(|_| standard_normal(rng) as f64)
        .collect();
    let at = |a: &Vec<f64>, r: usize, c: usize| a[r * t_cols + c];
    for c in 0..t_cols {
        for prev in 0..c {
            let dot: f64 = (0..t_rows).map(|r| at(&a, r, c) * at(&a, r, prev)).sum();
            for r in 0..t_rows {
                a[r * t_cols + c] -= dot * at(&a, r, prev);
            }
        }
        let norm: f64 = (0..t_rows)
            .map(|r| at(&a, r, c).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = if norm > 1e-12 { norm } else { 1.0 };
        for r in 0..t_rows {
            a[r * t_cols + c] /= norm;
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let v = if rows >= cols {
                at(&a, r, c)
            } else {
                at(&a, c, r)
            };
            out[r * cols + c] = (v as f32) * gain;
        }
    }
    out
}

/// A [`Linear`] layer `d_in -> d_out` with an orthogonal weight of `gain` and zero bias.
pub fn linear<R: Rng + ?Sized>(
    d_in: usize,
    d_out: usize,
    gain: f32,
    rng: &mut R,
    device: &Device,
) -> Linear {
    // Orthogonal in PyTorch's [out, in] layout, stored transposed as burn's [in, out].
    let w = orthogonal(d_out, d_in, gain, rng);
    let mut wt = vec![0.0f32; d_in * d_out];
    for o in 0..d_out {
        for i in 0..d_in {
            wt[i * d_out + o] = w[o * d_in + i];
        }
    }
    Linear {
        weight: Param::from_data(TensorData::new(wt, [d_in, d_out]), device),
        bias: Some(Param::from_data(
            TensorData::new(vec![0.0f32; d_out], [d_out]),
            device,
        )),
    }
}

/// A [`Linear`] layer `d_in -> d_out` with zero weight and bias: a shape to load weights into.
pub fn zeros_linear(d_in: usize, d_out: usize, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(
            TensorData::new(vec![0.0f32; d_in * d_out], [d_in, d_out]),
            device,
        ),
        bias: Some(Param::from_data(
            TensorData::new(vec![0.0f32; d_out], [d_out]),
            device,
        )),
    }
}

/// A [`Conv2d`] layer (`c_in -> c_out`, square `kernel`, `stride`, no padding) with an
/// orthogonal weight of `gain` and zero bias.
pub fn conv2d<R: Rng + ?Sized>(
    c_in: usize,
    c_out: usize,
    kernel: usize,
    stride: usize,
    gain: f32,
    rng: &mut R,
    device: &Device,
) -> Conv2d {
    let w = orthogonal(c_out, c_in * kernel * kernel, gain, rng);
    Conv2d {
        weight: Param::from_data(TensorData::new(w, [c_out, c_in, kernel, kernel]), device),
        bias: Some(Param::from_data(
            TensorData::new(vec![0.0f32; c_out], [c_out]),
            device,
        )),
        stride: [stride, stride],
        kernel_size: [kernel, kernel],
        dilation: [1, 1],
        groups: 1,
        padding: PaddingConfig2d::Valid,
    }
}

/// A parameter vector of `len` copies of `value` (a Gaussian head's initial log-std).
pub fn constant(len: usize, value: f32, device: &Device) -> Param<Tensor<1>> {
    Param::from_data(TensorData::new(vec![value; len], [len]), device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn orthogonal_rows_or_columns_are_orthonormal() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for (rows, cols) in [(4, 7), (7, 4), (5, 5)] {
            let m = orthogonal(rows, cols, 2.0, &mut rng);
            let (n, len, stride_a, stride_b) = if rows <= cols {
                (rows, cols, cols, 1)
            } else {
                (cols, rows, 1, cols)
            };
            for i in 0..n {
                for j in 0..n {
                    let dot: f32 = (0..len)
                        .map(|k| m[i * stride_a + k * stride_b] * m[j * stride_a + k * stride_b])
                        .sum();
                    let expected = if i == j { 4.0 } else { 0.0 };
                    assert!(
                        (dot - expected).abs() < 1e-4,
                        "{rows}x{cols} {i},{j}: {dot}"
                    );
                }
            }
        }
    }
}
