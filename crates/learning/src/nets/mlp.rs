//! The paper's global policy: separate actor and critic MLPs (two hidden layers of 64, tanh),
//! with a diagonal Gaussian head (state-independent log-std) or a categorical head.

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::Tensor;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::ActionSpace;
use crate::nets::init;
use crate::policy::{DistParams, ObsColumns, Policy, PolicyOutput, RecurrentState};
use crate::{Error, Result};

/// Shape of an [`MlpPolicy`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MlpPolicyConfig {
    /// Length of the flat observation (default: 0, must be set).
    pub obs_dim: usize,
    /// Action space of the head (default: Continuous { dim: 2 }, the global task's polar action).
    pub action_space: ActionSpace,
    /// Widths of the hidden layers, the same for actor and critic (default: [64, 64]).
    pub hidden: Vec<usize>,
    /// Initial log standard deviation of the Gaussian head (default: 0.0).
    pub init_log_std: f32,
    /// Makes the Gaussian's log-std depend on the state: observation value `log_std_input`
    /// times `log_std_gain` is added to it, and the sum is capped at `log_std_max`. The global
    /// task's saturating streak value `min(k, 32) / 32` with gain `32 ln 2` doubles the spread
    /// with every consecutive stalled proposal, so the policy explores most where its mean
    /// is stuck, and PPO can learn there where the *mean* should go instead. Measured on
    /// FourRooms it did not help: both modes got worse (README, global policy table)
    /// (default: none, a state-independent log-std).
    pub log_std_input: Option<usize>,
    /// Gain of `log_std_input` (default: 0).
    pub log_std_gain: f32,
    /// Cap of the state-dependent log-std (default: 0, a standard deviation of 1).
    pub log_std_max: f32,
}

impl Default for MlpPolicyConfig {
    fn default() -> Self {
        Self {
            obs_dim: 0,
            action_space: ActionSpace::Continuous { dim: 2 },
            hidden: vec![64, 64],
            init_log_std: 0.0,
            log_std_input: None,
            log_std_gain: 0.0,
            log_std_max: 0.0,
        }
    }
}

impl MlpPolicyConfig {
    /// Checks the sizes.
    pub fn validate(&self) -> Result<()> {
        if self.obs_dim == 0 {
            return Err(Error::Config("mlp policy: obs_dim must be positive".into()));
        }
        if self.action_space.head_size() == 0 {
            return Err(Error::Config(
                "mlp policy: the action space is empty".into(),
            ));
        }
        if self.hidden.contains(&0) {
            return Err(Error::Config(
                "mlp policy: a hidden layer has width 0".into(),
            ));
        }
        if let Some(i) = self.log_std_input {
            if i >= self.obs_dim {
                return Err(Error::Config(format!(
                    "mlp policy: log_std_input {i} is outside the observation ({} values)",
                    self.obs_dim
                )));
            }
            if !matches!(self.action_space, ActionSpace::Continuous { .. }) {
                return Err(Error::Config(
                    "mlp policy: log_std_input needs a Gaussian head".into(),
                ));
            }
        }
        if !self.log_std_gain.is_finite() || !self.log_std_max.is_finite() {
            return Err(Error::Config(
                "mlp policy: log_std_gain and log_std_max must be finite".into(),
            ));
        }
        Ok(())
    }

    /// Builds the network on `device` with weights drawn from `seed` (CleanRL's init:
    /// orthogonal, gain sqrt(2) for hidden layers, 0.01 for the actor's output, 1 for the
    /// critic's, zero biases).
    pub fn init(&self, device: &burn::tensor::Device, seed: u64) -> Result<MlpPolicy> {
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let gain = std::f32::consts::SQRT_2;
        let tower = |rng: &mut ChaCha8Rng, out: usize, out_gain: f32| {
            let mut layers = Vec::new();
            let mut width = self.obs_dim;
            for &h in &self.hidden {
                layers.push(init::linear(width, h, gain, rng, device));
                width = h;
            }
            (layers, init::linear(width, out, out_gain, rng, device))
        };
        let head = self.action_space.head_size();
        let (actor, actor_out) = tower(&mut rng, head, 0.01);
        let (critic, critic_out) = tower(&mut rng, 1, 1.0);
        let log_std = match self.action_space {
            ActionSpace::Continuous { dim } => Some(init::constant(dim, self.init_log_std, device)),
            ActionSpace::Discrete { .. } => None,
        };
        Ok(MlpPolicy {
            actor,
            actor_out,
            critic,
            critic_out,
            log_std,
            obs_dim: self.obs_dim,
            action_space: self.action_space,
            log_std_input: self
                .log_std_input
                .map(|i| (i, self.log_std_gain, self.log_std_max)),
        })
    }
}

/// Separate actor and critic MLPs with tanh activations; see [`MlpPolicyConfig`].
#[derive(Module, Debug)]
pub struct MlpPolicy {
    /// Actor hidden layers.
    pub actor: Vec<Linear>,
    /// Actor output: logits or Gaussian means.
    pub actor_out: Linear,
    /// Critic hidden layers.
    pub critic: Vec<Linear>,
    /// Critic output: the value.
    pub critic_out: Linear,
    /// State-independent log-std of the Gaussian head (`None` for a categorical head).
    pub log_std: Option<Param<Tensor<1>>>,
    /// Observation length.
    #[module(skip)]
    pub obs_dim: usize,
    /// Action space.
    #[module(skip)]
    pub action_space: ActionSpace,
    /// `(index, gain, cap)` of a state-dependent log-std ([`MlpPolicyConfig::log_std_input`]).
    #[module(skip)]
    pub log_std_input: Option<(usize, f32, f32)>,
}

/// The first layer's input: full observations, or only some of their columns (the others
/// being zero).
enum Input<'a> {
    Full(Tensor<2>),
    Columns(Tensor<2>, &'a ObsColumns),
}

impl Input<'_> {
    /// `layer.forward` of the full observations. From columns, only the weight rows that meet
    /// them enter the product: the others meet zeros and get zero gradients, so the result is
    /// the full product up to summation order, at a fraction of its cost. That fraction is
    /// what matters for the global policy: its world-frame canvas is mostly zeros (the unseen
    /// cells, and the canvas around the map, are 0 in the signed encoding; about 650 of 1,622
    /// inputs are ever non-zero in a FourRooms rollout), and the first layer's products,
    /// forward and weight gradient, were most of a PPO update.
    fn first_layer(&self, layer: &Linear) -> Tensor<2> {
        match self {
            Input::Full(x) => layer.forward(x.clone()),
            Input::Columns(x, columns) => {
                let w = layer.weight.val().select(0, columns.tensor.clone());
                let y = x.clone().matmul(w);
                match &layer.bias {
                    Some(b) => y + b.val().unsqueeze_dim(0),
                    None => y,
                }
            }
        }
    }

    /// Observation column `i` as `[frames, 1]` (zeros when it was left out).
    fn column(&self, i: usize) -> Tensor<2> {
        match self {
            Input::Full(x) => {
                let [frames, _] = x.dims();
                x.clone().slice([0..frames, i..i + 1])
            }
            Input::Columns(x, columns) => {
                let [frames, _] = x.dims();
                match columns.index.binary_search(&i) {
                    Ok(p) => x.clone().slice([0..frames, p..p + 1]),
                    Err(_) => Tensor::zeros([frames, 1], &x.device()),
                }
            }
        }
    }
}

impl MlpPolicy {
    fn tower(layers: &[Linear], out: &Linear, input: &Input) -> Tensor<2> {
        let Some((first, rest)) = layers.split_first() else {
            return input.first_layer(out);
        };
        let mut x = fast_tanh(input.first_layer(first));
        for layer in rest {
            x = fast_tanh(layer.forward(x));
        }
        out.forward(x)
    }

    fn forward_input(&self, input: Input, frames: usize) -> PolicyOutput {
        let head = Self::tower(&self.actor, &self.actor_out, &input);
        let log_std = self.log_std.as_ref().map(|p| {
            let base = p.val();
            let [d] = base.dims();
            let base = base.reshape([1, d]);
            match self.log_std_input {
                Some((i, gain, cap)) => {
                    let value = input.column(i).detach();
                    (base + value.mul_scalar(gain)).clamp_max(cap)
                }
                None => base,
            }
        });
        let value = Self::tower(&self.critic, &self.critic_out, &input).reshape([frames]);
        let dist = match log_std {
            Some(log_std) => DistParams::Gaussian {
                mean: head,
                log_std,
            },
            None => DistParams::Categorical { logits: head },
        };
        PolicyOutput {
            dist,
            value,
            state: None,
        }
    }
}

/// `tanh(x)` computed as `2 sigmoid(2x) - 1`: the same function to within f32 rounding (3e-7
/// absolute, tested). burn Flex evaluates `tanh` element by element with libm and, under
/// autodiff, a second time in the backward pass; libm's `tanh`/`expm1` were 14% of a
/// `train global` profile. Measured on 2 shared cores: a `[512, 64]` activation alone 1.3 ms
/// with `tanh`, 0.34 ms in this form; a whole forward + backward of the paper's actor and critic
/// on 512 observations only 2-3% faster (the matmuls dominate).
pub fn fast_tanh<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    burn::tensor::activation::sigmoid(x.mul_scalar(2.0))
        .mul_scalar(2.0)
        .sub_scalar(1.0)
}

impl Policy for MlpPolicy {
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn action_space(&self) -> ActionSpace {
        self.action_space
    }

    fn forward(
        &self,
        obs: Tensor<3>,
        _starts: Tensor<2>,
        _state: Option<RecurrentState>,
    ) -> PolicyOutput {
        let [batch, time, dim] = obs.dims();
        self.forward_input(Input::Full(obs.reshape([batch * time, dim])), batch * time)
    }

    fn reads_compact_obs(&self) -> bool {
        true
    }

    fn forward_columns(
        &self,
        obs: Tensor<3>,
        columns: &ObsColumns,
        _starts: Tensor<2>,
        _state: Option<RecurrentState>,
    ) -> PolicyOutput {
        let [batch, time, k] = obs.dims();
        let x = obs.reshape([batch * time, k]);
        self.forward_input(Input::Columns(x, columns), batch * time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_seeded_init() {
        let dev = crate::default_device();
        let cfg = MlpPolicyConfig {
            obs_dim: 5,
            ..Default::default()
        };
        let a = cfg.init(&dev, 1).unwrap();
        let b = cfg.init(&dev, 1).unwrap();
        let c = cfg.init(&dev, 2).unwrap();
        let obs = Tensor::<3>::ones([3, 1, 5], &dev);
        let out = a.forward(obs.clone(), Tensor::zeros([3, 1], &dev), None);
        assert_eq!(out.value.dims(), [3]);
        let DistParams::Gaussian { mean, log_std } = out.dist else {
            panic!("gaussian")
        };
        assert_eq!(mean.dims(), [3, 2]);
        assert_eq!(log_std.dims(), [1, 2]);
        let v = |p: &MlpPolicy| {
            p.forward(obs.clone(), Tensor::zeros([3, 1], &dev), None)
                .value
                .into_data()
                .try_to_vec::<f32>()
                .unwrap()
        };
        assert_eq!(v(&a), v(&b));
        assert_ne!(v(&a), v(&c));
        assert!(MlpPolicyConfig::default().validate().is_err());
    }

    /// The compacted path ([`Policy::forward_columns`]) is the full forward: outputs and
    /// weight gradients, with live columns scattered over the observation and the log-std
    /// reading a live column or a left-out one.
    #[test]
    fn compacted_observations_give_the_full_forward_and_gradients() {
        use burn::optim::GradientsParams;
        use burn::tensor::TensorData;
        let dev = crate::default_device();
        let live = [2usize, 5, 11, 23, 24, 37];
        let (frames, dim) = (6, 40);
        let mut full = vec![0.0f32; frames * dim];
        let mut compact = Vec::new();
        for f in 0..frames {
            for (k, &j) in live.iter().enumerate() {
                let x = ((f * 7 + k * 3) % 5) as f32 - 2.0 + 0.25 * k as f32;
                full[f * dim + j] = x;
                compact.push(x);
            }
        }
        for log_std_input in [Some(11), Some(12), None] {
            let net = MlpPolicyConfig {
                obs_dim: dim,
                hidden: vec![8, 8],
                log_std_input,
                log_std_gain: 0.5,
                log_std_max: 1.0,
                ..Default::default()
            }
            .init(&dev, 4)
            .unwrap();
            let columns = ObsColumns::active(full.chunks_exact(dim), dim, &dev)
                .expect("6 of 40 columns live");
            assert_eq!(columns.index, live);
            let starts = Tensor::zeros([frames, 1], &dev);
            let run = |out: PolicyOutput| {
                let DistParams::Gaussian { mean, log_std } = out.dist else {
                    panic!("gaussian")
                };
                let loss = mean.clone().powi_scalar(2).sum()
                    + log_std.clone().sum()
                    + out.value.clone().sum();
                let grads = GradientsParams::from_grads(loss.backward(), &net);
                let host = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
                let g = |l: &Linear| host(grads.get::<2>(l.weight.id).expect("a gradient"));
                (
                    [
                        host(mean),
                        host(log_std),
                        out.value.into_data().try_to_vec::<f32>().unwrap(),
                    ],
                    [g(&net.actor[0]), g(&net.critic[0]), g(&net.actor[1])],
                )
            };
            let x = Tensor::<3>::from_data(TensorData::new(full.clone(), [frames, 1, dim]), &dev);
            let a = run(net.forward(x, starts.clone(), None));
            let x = Tensor::<3>::from_data(
                TensorData::new(compact.clone(), [frames, 1, live.len()]),
                &dev,
            );
            let b = run(net.forward_columns(x, &columns, starts, None));
            for (u, v) in a.0.iter().chain(&a.1).zip(b.0.iter().chain(&b.1)) {
                assert_eq!(u.len(), v.len());
                for (x, y) in u.iter().zip(v) {
                    assert!((x - y).abs() <= 1e-5 * x.abs().max(1.0), "{x} against {y}");
                }
            }
            // The first layer's weight gradient is zero exactly on the left-out rows.
            let g = &b.1[0];
            for j in 0..dim {
                let row = &g[j * 8..(j + 1) * 8];
                assert_eq!(row.iter().any(|&x| x != 0.0), live.contains(&j), "row {j}");
            }
        }
    }

    #[test]
    fn fast_tanh_matches_tanh() {
        let dev = crate::default_device();
        let xs: Vec<f32> = (-400..=400).map(|i| i as f32 * 0.05).collect();
        let x = Tensor::<1>::from_data(burn::tensor::TensorData::new(xs.clone(), [xs.len()]), &dev);
        let got = fast_tanh(x).into_data().try_to_vec::<f32>().unwrap();
        for (x, y) in xs.iter().zip(got) {
            assert!(
                (x.tanh() - y).abs() < 3e-7,
                "tanh({x}) = {}, got {y}",
                x.tanh()
            );
        }
    }

    #[test]
    fn the_log_std_can_follow_one_observation_value_up_to_its_cap() {
        let dev = crate::default_device();
        let cfg = MlpPolicyConfig {
            obs_dim: 4,
            init_log_std: -3.0,
            log_std_input: Some(2),
            log_std_gain: 2.0,
            log_std_max: -0.5,
            ..Default::default()
        };
        let net = cfg.init(&dev, 1).unwrap();
        let xs = [0.0f32, 0.5, 1.0, 2.0];
        let obs: Vec<f32> = xs.iter().flat_map(|&x| [0.3, -0.2, x, 0.1]).collect();
        let obs = Tensor::<3>::from_data(burn::tensor::TensorData::new(obs, [4, 1, 4]), &dev);
        let out = net.forward(obs, Tensor::zeros([4, 1], &dev), None);
        let DistParams::Gaussian { log_std, .. } = out.dist else {
            panic!("gaussian")
        };
        assert_eq!(log_std.dims(), [4, 2]);
        let got = log_std.into_data().try_to_vec::<f32>().unwrap();
        for (row, &x) in xs.iter().enumerate() {
            let want = (-3.0 + 2.0 * x).min(-0.5);
            assert_eq!(&got[2 * row..2 * row + 2], &[want, want], "input {x}");
        }
        let outside = MlpPolicyConfig {
            log_std_input: Some(4),
            ..cfg
        };
        assert!(
            outside
                .validate()
                .unwrap_err()
                .to_string()
                .contains("log_std_input 4")
        );
    }
}
