//! Measures one imitation-shaped training step of the frontier-selection network on the default
//! backend: forward over a batch of flat observations (map planes + candidate rows), masked
//! cross-entropy on the chosen candidate plus a value loss, backward, global-norm clip and Adam.
//!
//! `cargo run --release -p fnav-learning --example frontier_net_cost [BATCH] [STEPS]`
//! (defaults 256 and 8; FourRooms canvas side 40, 32 candidate rows).

use std::time::Instant;

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use fnav_learning::burn::module::Module;
use fnav_learning::burn::optim::GradientsParams;
use fnav_learning::burn::tensor::{Distribution, Int, Tensor, TensorData};
use fnav_learning::distributions::categorical_log_prob;
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::nets::FrontierPolicyConfig;
use fnav_learning::optimizer::Adam;
use fnav_learning::policy::{DistParams, Policy};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(256);
    let iterations: usize = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8usize)
        .max(2);
    let config = FrontierPolicyConfig::default();
    let device = fnav_learning::default_device();
    let mut policy = config.init(&device, 0).expect("valid network config");
    let mut adam = Adam::new(0.9, 0.999, 1e-5);
    let obs = Tensor::<3>::random(
        [batch, 1, config.obs_dim()],
        Distribution::Bernoulli(0.3),
        &device,
    );
    let starts = Tensor::<2>::zeros([batch, 1], &device);
    let labels: Vec<i64> = (0..batch).map(|i| (i % 3) as i64).collect();
    let labels = Tensor::<1, Int>::from_data(TensorData::new(labels, [batch]), &device);
    let returns = Tensor::<1>::random([batch], Distribution::Default, &device);
    let mut times = Vec::new();
    for _ in 0..iterations {
        let t0 = Instant::now();
        let out = policy.forward(obs.clone(), starts.clone(), None);
        let DistParams::Categorical { logits } = out.dist else {
            unreachable!("the frontier policy is categorical")
        };
        let log_p = categorical_log_prob(logits, None, labels.clone());
        let value_loss = (out.value - returns.clone()).powi_scalar(2).mean();
        let loss = log_p.mean().neg() + value_loss.mul_scalar(0.5);
        let _: f32 = loss.clone().inner().into_scalar();
        let mut grads = GradientsParams::from_grads(loss.backward(), &policy);
        clip_global_norm(&policy, &mut grads, 0.5);
        policy = adam.step(1e-3, policy, grads);
        // Flex runs eagerly: the update is done when `step` returns.
        times.push(t0.elapsed().as_secs_f64());
    }
    let mut warm = times[1..].to_vec();
    warm.sort_by(f64::total_cmp);
    println!(
        "frontier-net step, batch {batch}, side {}, {} candidates, {} params: median {:.3} s, \
         min {:.3} s (first {:.3} s), threads {}",
        config.side,
        config.max_candidates,
        policy.num_params(),
        warm[warm.len() / 2],
        warm[0],
        times[0],
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(0)
    );
}
