use std::time::Instant;
use fnav_learning::burn::tensor::{Distribution, Tensor};

fn time<F: FnMut() -> f32>(name: &str, mut f: F) {
    for _ in 0..3 { let t0 = Instant::now(); let v = f(); println!("{name}: {:.3} s ({v})", t0.elapsed().as_secs_f64()); }
}

fn main() {
    let dev = fnav_learning::default_device().inner();
    let p = Tensor::<2>::random([409600, 16], Distribution::Default, &dev);
    let w = Tensor::<2>::random([16, 64], Distribution::Default, &dev);
    time("a [409600,16]x[16,64]", || p.clone().matmul(w.clone()).sum().into_scalar());
    let pt = p.clone().transpose();
    let pt = pt.clone() * 1.0;
    let wt = w.clone().transpose() * 1.0;
    time("b [64,16]x[16,409600]", || wt.clone().matmul(pt.clone()).sum().into_scalar());
    let p3 = p.clone().reshape([1024, 400, 16]);
    let w3 = w.clone().reshape([1, 16, 64]);
    time("c batched [1024,400,16]x[1,16,64]", || p3.clone().matmul(w3.clone()).sum().into_scalar());
    let p4 = p.clone().reshape([16, 25600, 16]);
    time("d batched [16,25600,16]x[1,16,64]", || p4.clone().matmul(w3.clone()).sum().into_scalar());
    let big = Tensor::<2>::random([409600, 64], Distribution::Default, &dev);
    time("sum only 26M", || big.clone().sum().into_scalar());
    time("relu 26M", || fnav_learning::burn::tensor::activation::relu(big.clone()).sum().into_scalar());
    let p2 = Tensor::<2>::random([102400, 256], Distribution::Default, &dev);
    let w2 = Tensor::<2>::random([256, 64], Distribution::Default, &dev);
    time("e [102400,256]x[256,64]", || p2.clone().matmul(w2.clone()).sum().into_scalar());
}
