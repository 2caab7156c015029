//! Profiling aid for docs/performance.md: GroupNorm (+ the conditioning's scale and shift + SiLU)
//! of the `cpu` preset's activation shapes, forward and forward + backward, with burn's
//! `GroupNorm` and element-wise ops and with stylemotion's fused operation
//! (crates/model/src/norm/), interleaved so that both see the same machine.
//!
//! `cargo run --release -p stylemotion-bench --example norm_ops -- [batch] [repeats]`

mod timing;

use burn::nn::GroupNormConfig;
use burn::prelude::*;
use burn::tensor::Distribution;
use stylemotion_model::norm::{group_norm_act, set_norm_path, Activation, NormPath};
use timing::{median, time_ms};

/// (channels, frames, modulated, occurrences per U-Net forward of the `cpu` preset).
const SHAPES: [(usize, usize, bool, usize); 6] = [
    (128, 32, false, 8), // level 0 and 1 blocks' first norm, heads, output norm
    (128, 32, true, 6),  // level 0 blocks' second norm (encoder 2, decoder 2), level 1 at T = 16 below
    (128, 16, true, 4),
    (256, 8, true, 4),   // level 2 blocks
    (256, 16, false, 2), // decoder inputs after concatenation
    (384, 32, false, 1),
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).map_or(64, |s| s.parse().expect("batch"));
    let repeats: usize = args.get(2).map_or(9, |s| s.parse().expect("repeats"));
    let device = Device::flex().autodiff();
    device.seed(1);
    println!("batch {batch}, median of {repeats}, ms per call (x n = per U-Net forward)");
    println!("   C  T mod  n | burn fwd  burn f+b | fused fwd  fused f+b");
    let mut totals = [0.0; 4];
    for (channels, frames, modulated, n) in SHAPES {
        let norm = GroupNormConfig::new(16, channels).init(&device);
        let x = Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.0, 1.0), &device).require_grad();
        let ss = Tensor::<2>::random([batch, channels], Distribution::Normal(0.0, 0.5), &device).require_grad();
        let g = Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.0, 1.0), &device);
        let modulation = || modulated.then(|| (ss.clone(), ss.clone()));
        let mut samples = vec![Vec::new(); 4];
        for _ in 0..=repeats {
            for (i, path) in [NormPath::Burn, NormPath::Fused].into_iter().enumerate() {
                set_norm_path(path);
                samples[2 * i].push(time_ms(|| {
                    let _ = group_norm_act(&norm, x.clone(), modulation(), Activation::Silu).sum().into_scalar::<f32>();
                }));
                samples[2 * i + 1].push(time_ms(|| {
                    let grads =
                        (group_norm_act(&norm, x.clone(), modulation(), Activation::Silu) * g.clone()).sum().backward();
                    let _ = x.grad(&grads).expect("x grad").sum().into_scalar::<f32>();
                }));
            }
        }
        let row: Vec<f64> = samples.into_iter().map(|mut s| median(s.split_off(1))).collect();
        println!(
            "{channels:4} {frames:2} {:>3} {n:2} | {:8.2}  {:8.2} | {:9.2}  {:9.2}",
            if modulated { "yes" } else { "no" },
            row[0],
            row[1],
            row[2],
            row[3]
        );
        for (t, v) in totals.iter_mut().zip(&row) {
            *t += v * n as f64;
        }
    }
    let [a, b, c, d] = totals;
    println!("total x n       | {a:8.1}  {b:8.1} | {c:9.1}  {d:9.1}");
}
