//! Adam (Kingma & Ba 2015, PyTorch's formulation) with its state keyed by parameter path, so
//! the moments and step count go into checkpoints by name and come back bit for bit.
//!
//! burn's own Adam keys its state by random parameter ids and hides it in a private record;
//! owning the twenty lines of the update keeps checkpoints plain safetensors.

use std::collections::BTreeMap;

use burn::module::{Module, ModuleMapper, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};

/// First and second moments of one parameter, flattened.
#[derive(Clone, Debug)]
struct Moments {
    m: Tensor<1>,
    v: Tensor<1>,
}

/// Adam's saved state: the step count and, per parameter path, both moments (host side).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdamState {
    /// Number of steps taken.
    pub step: u64,
    /// `(path, first moment, second moment)`, flattened, in path order.
    pub moments: Vec<(String, Vec<f32>, Vec<f32>)>,
}

/// The Adam optimiser.
#[derive(Clone, Debug)]
pub struct Adam {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    step: u64,
    moments: BTreeMap<String, Moments>,
}

impl Adam {
    /// A fresh optimiser; CleanRL uses `(0.9, 0.999, 1e-5)`.
    pub fn new(beta_1: f32, beta_2: f32, epsilon: f32) -> Self {
        Self {
            beta_1,
            beta_2,
            epsilon,
            step: 0,
            moments: BTreeMap::new(),
        }
    }

    /// Number of steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Applies one update with learning rate `lr` to every parameter of `module` that has a
    /// gradient in `grads`, and returns the updated module.
    pub fn step<M: Module>(&mut self, lr: f32, module: M, mut grads: GradientsParams) -> M {
        self.step += 1;
        let t = self.step as i32;
        let bias_1 = 1.0 - self.beta_1.powi(t);
        let bias_2 = 1.0 - self.beta_2.powi(t);
        let mut mapper = AdamMapper {
            path: Vec::new(),
            adam: self,
            grads: &mut grads,
            lr,
            bias_1,
            bias_2,
        };
        module.map(&mut mapper)
    }

    /// The state as host data, for checkpoints.
    pub fn state(&self) -> AdamState {
        let read = |t: &Tensor<1>| t.to_data().try_to_vec::<f32>().unwrap_or_default();
        AdamState {
            step: self.step,
            moments: self
                .moments
                .iter()
                .map(|(name, mo)| (name.clone(), read(&mo.m), read(&mo.v)))
                .collect(),
        }
    }

    /// Restores a state produced by [`state`](Adam::state), placing tensors on `device`.
    pub fn load_state(&mut self, state: AdamState, device: &burn::tensor::Device) {
        let device = device.clone().inner();
        self.step = state.step;
        self.moments = state
            .moments
            .into_iter()
            .map(|(name, m, v)| {
                let (lm, lv) = (m.len(), v.len());
                let m = Tensor::from_data(TensorData::new(m, [lm]), &device);
                let v = Tensor::from_data(TensorData::new(v, [lv]), &device);
                (name, Moments { m, v })
            })
            .collect();
    }
}

struct AdamMapper<'a> {
    path: Vec<String>,
    adam: &'a mut Adam,
    grads: &'a mut GradientsParams,
    lr: f32,
    bias_1: f32,
    bias_2: f32,
}

impl ModuleMapper for AdamMapper<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let Some(grad) = self.grads.remove::<D>(id) else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let dims = tensor.dims();
        let numel: usize = dims.iter().product();
        let grad = grad.reshape([numel]);
        let (b1, b2) = (self.adam.beta_1, self.adam.beta_2);
        let name = self.path.join(".");
        let (m, v) = match self.adam.moments.remove(&name) {
            Some(Moments { m, v }) => (
                m.mul_scalar(b1) + grad.clone().mul_scalar(1.0 - b1),
                v.mul_scalar(b2) + grad.powi_scalar(2).mul_scalar(1.0 - b2),
            ),
            None => (
                grad.clone().mul_scalar(1.0 - b1),
                grad.powi_scalar(2).mul_scalar(1.0 - b2),
            ),
        };
        let denom = v
            .clone()
            .div_scalar(self.bias_2)
            .sqrt()
            .add_scalar(self.adam.epsilon);
        let update = (m.clone().div_scalar(self.bias_1) / denom).mul_scalar(self.lr);
        self.adam.moments.insert(name, Moments { m, v });
        let require_grad = tensor.is_require_grad();
        let autodiff = tensor.is_autodiff();
        let mut updated = tensor.inner() - update.reshape(dims);
        if autodiff {
            updated = updated.autodiff();
        }
        if require_grad {
            updated = updated.require_grad();
        }
        Param::from_mapped_value(id, updated, mapper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};

    /// Adam against a scalar re-implementation on a linear layer, for a few steps.
    #[test]
    fn matches_a_scalar_reference() {
        let dev = crate::default_device();
        let mut model: Linear = LinearConfig::new(2, 1).init(&dev);
        let x = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -2.0], [1, 2]), &dev);
        let mut adam = Adam::new(0.9, 0.999, 1e-5);
        let mut w: Vec<f64> = model
            .weight
            .val()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap()
            .iter()
            .map(|&v| v as f64)
            .collect();
        let (mut m, mut v) = (vec![0.0f64; 2], vec![0.0f64; 2]);
        let lr = 0.1;
        for t in 1..=5 {
            // loss = (x . w + b)^2 / 2 -> dL/dw = (x.w + b) x
            let y = model.forward(x.clone());
            let out: f32 = y.clone().sum().into_scalar();
            let grads = GradientsParams::from_grads(
                y.powi_scalar(2).sum().mul_scalar(0.5).backward(),
                &model,
            );
            model = adam.step(lr, model, grads);
            let g = [out as f64 * 1.0, out as f64 * -2.0];
            for j in 0..2 {
                m[j] = 0.9 * m[j] + 0.1 * g[j];
                v[j] = 0.999 * v[j] + 0.001 * g[j] * g[j];
                let mh = m[j] / (1.0 - 0.9f64.powi(t));
                let vh = v[j] / (1.0 - 0.999f64.powi(t));
                w[j] -= lr as f64 * mh / (vh.sqrt() + 1e-5);
            }
            let got = model.weight.val().into_data().try_to_vec::<f32>().unwrap();
            for j in 0..2 {
                assert!(
                    (got[j] as f64 - w[j]).abs() < 1e-4,
                    "step {t}: {got:?} vs {w:?}"
                );
            }
        }
        let state = adam.state();
        assert_eq!(state.step, 5);
        assert_eq!(state.moments.len(), 2);
        assert_eq!(state.moments[0].0, "bias");
        assert_eq!(state.moments[1].0, "weight");
    }
}
