//! Global-norm gradient clipping, as in PyTorch's `clip_grad_norm_` (burn clips per parameter).

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

/// Sums the squared gradient entries of every parameter that has a gradient.
struct SquaredNorm<'a> {
    grads: &'a GradientsParams,
    parts: Vec<Tensor<1>>,
}

impl ModuleVisitor for SquaredNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            self.parts.push(g.powi_scalar(2).sum());
        }
    }
}

/// Multiplies every parameter's gradient by one factor.
struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f32,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register(param.id, g.mul_scalar(self.factor));
        }
    }
}

/// The global L2 norm of all of `module`'s gradients in `grads`, as if they were one vector.
pub fn global_norm<M: Module>(module: &M, grads: &GradientsParams) -> f32 {
    let mut visitor = SquaredNorm {
        grads,
        parts: Vec::new(),
    };
    module.visit(&mut visitor);
    if visitor.parts.is_empty() {
        return 0.0;
    }
    let total: f32 = Tensor::cat(visitor.parts, 0).sum().into_scalar();
    total.sqrt()
}

/// Scales all of `module`'s gradients by `max_norm / (norm + 1e-6)` when their global norm
/// exceeds `max_norm`, and returns the norm measured before clipping.
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    let norm = global_norm(module, grads);
    if norm > max_norm {
        let factor = max_norm / (norm + 1e-6);
        module.visit(&mut Scale { grads, factor });
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::TensorData;

    #[derive(Module, Debug)]
    struct Two {
        a: Linear,
        b: Linear,
    }

    fn grads_for(model: &Two, scale: f32) -> GradientsParams {
        let dev = crate::default_device();
        let x = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -2.0, 0.5], [1, 3]), &dev);
        let y = model.b.forward(model.a.forward(x));
        GradientsParams::from_grads(y.sum().mul_scalar(scale).backward(), model)
    }

    fn flat(model: &Two, grads: &GradientsParams) -> Vec<f32> {
        let mut out = Vec::new();
        for (w, b) in [
            (&model.a.weight, &model.a.bias),
            (&model.b.weight, &model.b.bias),
        ] {
            out.extend(
                grads
                    .get::<2>(w.id)
                    .unwrap()
                    .into_data()
                    .try_to_vec::<f32>()
                    .unwrap(),
            );
            let b = b.as_ref().unwrap();
            out.extend(
                grads
                    .get::<1>(b.id)
                    .unwrap()
                    .into_data()
                    .try_to_vec::<f32>()
                    .unwrap(),
            );
        }
        out
    }

    #[test]
    fn clips_to_max_norm_and_leaves_small_gradients_alone() {
        let dev = crate::default_device();
        let model = Two {
            a: LinearConfig::new(3, 4).init(&dev),
            b: LinearConfig::new(4, 2).init(&dev),
        };
        let mut grads = grads_for(&model, 10.0);
        let before = flat(&model, &grads);
        let expected_norm = before.iter().map(|g| g * g).sum::<f32>().sqrt();
        assert!(expected_norm > 1.0);
        let norm = clip_global_norm(&model, &mut grads, 0.5);
        assert!((norm - expected_norm).abs() < 1e-4 * expected_norm);
        let after = flat(&model, &grads);
        let after_norm = after.iter().map(|g| g * g).sum::<f32>().sqrt();
        assert!((after_norm - 0.5).abs() < 1e-4, "{after_norm}");
        // Direction is kept: every entry is scaled by the same factor.
        let factor = 0.5 / (expected_norm + 1e-6);
        for (a, b) in after.iter().zip(&before) {
            assert!((a - b * factor).abs() < 1e-5);
        }
        // Under the limit nothing changes.
        let mut grads = grads_for(&model, 1e-3);
        let before = flat(&model, &grads);
        clip_global_norm(&model, &mut grads, 100.0);
        assert_eq!(flat(&model, &grads), before);
    }
}
