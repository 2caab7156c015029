//! Profiling aid for docs/performance.md: the time of every k=3 conv shape of the `cpu` preset at
//! batch 128, forward and forward + backward, with burn's `Conv1d` (flex backend) and with the
//! same convolution written as one matrix product (pad, stack the three shifted copies on the
//! channels, one `[C_out, 3·C_in] × [3·C_in, B·T]` matmul).
//!
//! `cargo run --release -p stylemotion --example conv_ops -- [batch] [repeats]`
//!
//! Layer list: every k=3 conv of the `cpu` preset's U-Net (64→128→128 channels, T = 32/16/8)
//! with how many times it occurs in one generator forward; the discriminator's and the 1×1 skip
//! convs are left out.

use std::time::Instant;

use burn::nn::conv::Conv1dConfig;
use burn::nn::PaddingConfig1d;
use burn::prelude::*;
use burn::tensor::Distribution;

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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time(repeats: usize, mut f: impl FnMut()) -> f64 {
    f();
    median(
        (0..repeats)
            .map(|_| {
                let start = Instant::now();
                f();
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    )
}

/// k=3, padding 1 convolution as one matmul: `w` is `[c_out, 3·c_in]` (tap-major), `b` `[c_out]`.
fn matmul_conv(x: Tensor<3>, w: Tensor<2>, b: Tensor<1>, stride: usize) -> Tensor<3> {
    let [batch, c_in, frames] = x.dims();
    let c_out = w.dims()[0];
    let device = x.device();
    let zeros = Tensor::<3>::zeros([batch, c_in, 1], &device);
    let padded = Tensor::cat(vec![zeros.clone(), x, zeros], 2);
    let taps = (0..3).map(|k| padded.clone().narrow(2, k, frames)).collect();
    let mut cols = Tensor::cat(taps, 1); // [B, 3C, T]
    let mut out_frames = frames;
    if stride == 2 {
        out_frames = frames / 2;
        cols = cols.reshape([batch, 3 * c_in, out_frames, 2]).narrow(3, 0, 1).reshape([batch, 3 * c_in, out_frames]);
    }
    let cols = cols.swap_dims(0, 1).reshape([3 * c_in, batch * out_frames]);
    let out = w.matmul(cols) + b.reshape([c_out, 1]);
    out.reshape([c_out, batch, out_frames]).swap_dims(0, 1)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).map_or(128, |s| s.parse().expect("batch"));
    let repeats: usize = args.get(2).map_or(5, |s| s.parse().expect("repeats"));
    let device = Device::flex().autodiff();
    device.seed(1);
    println!("batch {batch}, median of {repeats}; ms per call (x n = per U-Net forward / forward+backward)");
    println!("c_in c_out  T s  n | burn fwd  burn f+b  burn f+wgrad | matmul fwd  matmul f+b");
    let mut totals = [0.0; 5];
    for (c_in, c_out, frames, stride, n) in LAYERS {
        let conv = Conv1dConfig::new(c_in, c_out, 3)
            .with_stride(stride)
            .with_padding(PaddingConfig1d::Explicit(1, 1))
            .init(&device);
        let x = Tensor::<3>::random([batch, c_in, frames], Distribution::Normal(0.0, 1.0), &device).require_grad();
        let w = Tensor::<2>::random([c_out, 3 * c_in], Distribution::Normal(0.0, 0.05), &device).require_grad();
        let b = Tensor::<1>::zeros([c_out], &device).require_grad();
        let out_frames = frames / stride;
        let g = Tensor::<3>::random([batch, c_out, out_frames], Distribution::Normal(0.0, 1.0), &device);
        let burn_fwd = time(repeats, || {
            let _ = conv.forward(x.clone()).sum().into_scalar::<f32>();
        });
        let burn_fb = time(repeats, || {
            let grads = (conv.forward(x.clone()) * g.clone()).sum().backward();
            let _ = x.grad(&grads).expect("x grad").sum().into_scalar::<f32>();
        });
        // Weight (and bias) gradients only: the input needs no gradient.
        let x_const = x.clone().detach();
        let burn_wgrad = time(repeats, || {
            let grads = (conv.forward(x_const.clone()) * g.clone()).sum().backward();
            let _ = conv.weight.grad(&grads).expect("w grad").sum().into_scalar::<f32>();
        });
        let mm_fwd = time(repeats, || {
            let _ = matmul_conv(x.clone(), w.clone(), b.clone(), stride).sum().into_scalar::<f32>();
        });
        let mm_fb = time(repeats, || {
            let grads = (matmul_conv(x.clone(), w.clone(), b.clone(), stride) * g.clone()).sum().backward();
            let _ = x.grad(&grads).expect("x grad").sum().into_scalar::<f32>();
        });
        println!(
            "{c_in:4} {c_out:4} {frames:2} {stride} {n:2} | {burn_fwd:8.2}  {burn_fb:8.2}  {burn_wgrad:12.2} | {mm_fwd:10.2}  {mm_fb:10.2}"
        );
        for (t, v) in totals.iter_mut().zip([burn_fwd, burn_fb, burn_wgrad, mm_fwd, mm_fb]) {
            *t += v * n as f64;
        }
    }
    let [a, b, c, d, e] = totals;
    println!("total x n         | {a:8.1}  {b:8.1}  {c:12.1} | {d:10.1}  {e:10.1}");
}
