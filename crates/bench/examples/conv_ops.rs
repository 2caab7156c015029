//! Profiling aid for docs/performance.md: the time of every k=3 conv shape of the `cpu` preset at
//! batch 128, forward and forward + backward, with burn's `Conv1d` (flex backend) and with
//! stylemotion's `conv1d` (flex's forward, the one-GEMM weight gradient; crates/model/src/conv/mod.rs).
//!
//! `cargo run --release -p stylemotion-bench --example conv_ops -- [batch] [repeats]`
//!
//! Layer list: every k=3 conv of the former `cpu` preset's U-Net (64→128→128 channels, T =
//! 32/16/8; today's is 128→128→256, the same kinds of shape, wider) with how many times it occurs
//! in one generator forward; the discriminator's and the 1×1 skip convs are left out.

mod timing;

use burn::nn::conv::Conv1dConfig;
use burn::nn::PaddingConfig1d;
use burn::prelude::*;
use burn::tensor::Distribution;
use stylemotion_model::conv::{conv1d, set_conv_path, ConvPath};
use timing::{median, time_ms};

/// (c_in, c_out, input frames, stride, occurrences per U-Net forward).
const LAYERS: [(usize, usize, usize, usize, usize); 12] = [
    (126, 64, 32, 1, 1),  // input
    (64, 64, 32, 1, 9),   // level-0 blocks (encoder 4, decoder 3), root and contact heads' first conv
    (64, 64, 32, 2, 1),   // downsample 0
    (64, 128, 16, 1, 1),  // level-1 first block
    (128, 128, 16, 1, 7), // level-1 blocks (encoder 3, decoder 3), upsample to level 1
    (128, 128, 16, 2, 1), // downsample 1
    (128, 128, 8, 1, 4),  // level-2 blocks
    (256, 128, 16, 1, 1), // decoder level-1 first block
    (192, 64, 32, 1, 1),  // decoder level-0 first block
    (128, 128, 32, 1, 1), // upsample conv to level 0
    (64, 126, 32, 1, 1),  // output conv
    (64, 4, 32, 1, 2),    // root and contact heads' second conv
];

fn time(repeats: usize, mut f: impl FnMut()) -> f64 {
    f();
    median((0..repeats).map(|_| time_ms(&mut f)).collect())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).map_or(128, |s| s.parse().expect("batch"));
    let repeats: usize = args.get(2).map_or(5, |s| s.parse().expect("repeats"));
    let device = Device::flex().autodiff();
    device.seed(1);
    println!("batch {batch}, median of {repeats}; ms per call (x n = per U-Net forward / forward+backward)");
    println!("c_in c_out  T s  n | burn fwd  burn f+b  burn f+wgrad | gemm fwd  gemm f+b  gemm f+wgrad");
    let mut totals = [0.0; 6];
    for (c_in, c_out, frames, stride, n) in LAYERS {
        let conv = Conv1dConfig::new(c_in, c_out, 3)
            .with_stride(stride)
            .with_padding(PaddingConfig1d::Explicit(1, 1))
            .init(&device);
        let x = Tensor::<3>::random([batch, c_in, frames], Distribution::Normal(0.0, 1.0), &device).require_grad();
        let out_frames = frames / stride;
        let g = Tensor::<3>::random([batch, c_out, out_frames], Distribution::Normal(0.0, 1.0), &device);
        let x_const = x.clone().detach();
        let mut row = [0.0; 6];
        for (i, path) in [ConvPath::Burn, ConvPath::Gemm].into_iter().enumerate() {
            set_conv_path(path);
            row[3 * i] = time(repeats, || {
                let _ = conv1d(&conv, x.clone()).sum().into_scalar::<f32>();
            });
            row[3 * i + 1] = time(repeats, || {
                let grads = (conv1d(&conv, x.clone()) * g.clone()).sum().backward();
                let _ = x.grad(&grads).expect("x grad").sum().into_scalar::<f32>();
            });
            // Weight (and bias) gradients only: the input needs no gradient.
            row[3 * i + 2] = time(repeats, || {
                let grads = (conv1d(&conv, x_const.clone()) * g.clone()).sum().backward();
                let _ = conv.weight.grad(&grads).expect("w grad").sum().into_scalar::<f32>();
            });
        }
        let [bf, bfb, bw, gf, gfb, gw] = row;
        println!(
            "{c_in:4} {c_out:4} {frames:2} {stride} {n:2} | {bf:8.2}  {bfb:8.2}  {bw:12.2} | {gf:8.2}  {gfb:8.2}  {gw:12.2}"
        );
        for (t, v) in totals.iter_mut().zip(row) {
            *t += v * n as f64;
        }
    }
    let [a, b, c, d, e, f] = totals;
    println!("total x n         | {a:8.1}  {b:8.1}  {c:12.1} | {d:8.1}  {e:8.1}  {f:12.1}");
}
