//! Measures one training step of the local policy's conv-LSTM on the default backend: forward,
//! PPO-shaped loss, backward, global-norm clip and Adam over a minibatch of 1024 frames
//! (64 sequences x 16 steps), the budget of issue 5 (at most 1.5 s on 2 cores).
//!
//! `cargo run --release -p fnav-learning --example local_net_cost [CHANNELS] [STRIDES] [STEPS]`,
//! e.g. `... 4 2,2,2,1` (the defaults) or `... 4 1,1,1,1` (the paper's stride 1).
//!
//! It runs under mimalloc, as a training binary should: with glibc's allocator every step
//! unmaps and page-faults back its ~100 MB activation buffers, which costs ~1.7x here.

use std::time::Instant;

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use fnav_learning::burn::module::Module;
use fnav_learning::burn::optim::GradientsParams;
use fnav_learning::burn::tensor::{Distribution, Int, Tensor, TensorData};
use fnav_learning::distributions::{categorical_entropy, categorical_log_prob};
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::nets::ConvLstmPolicyConfig;
use fnav_learning::optimizer::Adam;
use fnav_learning::policy::{DistParams, Policy};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let channels = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(4);
    let strides: Vec<usize> = args
        .get(2)
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![2, 2, 2, 1]);
    let config = ConvLstmPolicyConfig {
        channels,
        goal_dim: 2,
        strides: strides.clone(),
        ..Default::default()
    };
    let device = fnav_learning::default_device();
    let mut policy = config.init(&device, 0).expect("valid network config");
    let mut adam = Adam::new(0.9, 0.999, 1e-5);
    let (seqs, steps) = (64, 16);
    let frames = seqs * steps;
    let obs = Tensor::<3>::random(
        [seqs, steps, config.obs_dim()],
        Distribution::Bernoulli(0.3),
        &device,
    );
    let starts = Tensor::<2>::zeros([seqs, steps], &device);
    let actions: Vec<i64> = (0..frames).map(|i| (i % 3) as i64).collect();
    let actions = Tensor::<1, Int>::from_data(TensorData::new(actions, [frames]), &device);
    let returns = Tensor::<1>::random([frames], Distribution::Default, &device);

    let mut times = Vec::new();
    let iterations = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(6usize)
        .max(2);
    for _ in 0..iterations {
        let t0 = Instant::now();
        let out = policy.forward(obs.clone(), starts.clone(), None);
        let DistParams::Categorical { logits } = out.dist else {
            unreachable!()
        };
        let log_p = categorical_log_prob(logits.clone(), None, actions.clone());
        let entropy = categorical_entropy(logits, None).mean();
        let value_loss = (out.value - returns.clone()).powi_scalar(2).mean();
        let loss = log_p.mean().neg() - entropy.mul_scalar(0.01) + value_loss.mul_scalar(0.5);
        let loss_value: f32 = loss.clone().inner().into_scalar();
        let t_forward = t0.elapsed().as_secs_f64();
        let mut grads = GradientsParams::from_grads(loss.backward(), &policy);
        let norm = clip_global_norm(&policy, &mut grads, 0.5);
        let t_backward = t0.elapsed().as_secs_f64();
        policy = adam.step(2.5e-4, policy, grads);
        // Force the update to finish before stopping the clock.
        let _: f32 = policy.critic.weight.val().sum().into_scalar();
        let total = t0.elapsed().as_secs_f64();
        eprintln!(
            "  forward {t_forward:.3} s, backward+clip {:.3} s, adam {:.3} s (loss {loss_value:.3}, grad norm {norm:.3})",
            t_backward - t_forward,
            total - t_backward
        );
        times.push(total);
    }
    let warm = &times[1..];
    let mean = warm.iter().sum::<f64>() / warm.len() as f64;
    let min = warm.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "conv-lstm step, {frames} frames ({seqs} x {steps}), channels {channels}, strides {strides:?}, \
         {} params: mean {mean:.3} s, min {min:.3} s (first {:.3} s), threads {}",
        policy.num_params(),
        times[0],
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(0)
    );
}
