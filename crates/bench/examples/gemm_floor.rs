//! Profiling aid for docs/performance.md: how fast one `cpu`-preset forward pass could be if it
//! were nothing but its matrix products.
//!
//! `cargo run --release -p stylemotion-bench --example gemm_floor -- [batch] [repeats]`
//!
//! Every convolution and linear layer of the `cpu` preset's U-Net (128→128→256 channels, T =
//! 32/16/8) is timed as the one matrix product an im2col convolution reduces to, `[B·T_out, C_in·K]
//! · [C_in·K, C_out]`, on flex's GEMM with the process's rayon pool (`RAYON_NUM_THREADS`). The sum
//! over the layer list is a floor for the forward: im2col, GroupNorm, attention's small products,
//! the element-wise ops and the allocations all come on top. The label embedding and the blocks'
//! conditioning linears (one row per clip) are left out. The model's own forward (untrained
//! weights, the sampler's path: `Denoiser::predict`, sharded over the pool) is timed in the same
//! rounds, interleaved with the products, so that the two share the machine's state.

mod timing;

use burn::prelude::*;
use burn::tensor::Distribution;
use stylemotion_generate::{Conditions, Denoiser};
use stylemotion_model::{seeded_module, Model, ModelConfig};
use timing::{median, time_ms};

/// (what, c_in, c_out, kernel, output frames, occurrences per forward).
const LAYERS: [(&str, usize, usize, usize, usize, usize); 22] = [
    ("input conv", 126, 128, 3, 32, 1),
    ("level-0 encoder convs", 128, 128, 3, 32, 4),
    ("downsample 0", 128, 128, 3, 16, 1),
    ("level-1 encoder convs", 128, 128, 3, 16, 4),
    ("downsample 1", 128, 128, 3, 8, 1),
    ("level-2 first conv", 128, 256, 3, 8, 1),
    ("level-2 convs", 256, 256, 3, 8, 3),
    ("level-2 skip", 128, 256, 1, 8, 1),
    ("attention q, k, v, out", 256, 256, 1, 8, 8),
    ("upsample to level 1", 256, 256, 3, 16, 1),
    ("decoder level-1 first conv", 384, 128, 3, 16, 1),
    ("decoder level-1 skip", 384, 128, 1, 16, 1),
    ("decoder level-1 convs", 128, 128, 3, 16, 3),
    ("upsample to level 0", 128, 128, 3, 32, 1),
    ("decoder level-0 first conv", 256, 128, 3, 32, 1),
    ("decoder level-0 skip", 256, 128, 1, 32, 1),
    ("decoder level-0 convs", 128, 128, 3, 32, 3),
    ("output conv", 128, 126, 3, 32, 1),
    ("root head conv 1", 128, 64, 3, 32, 1),
    ("root head conv 2", 64, 4, 3, 32, 1),
    ("contact head conv 1", 128, 64, 3, 32, 1),
    ("contact head conv 2", 64, 4, 3, 32, 1),
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).map_or(64, |s| s.parse().expect("batch"));
    let repeats: usize = args.get(2).map_or(7, |s| s.parse().expect("repeats"));
    let device = Device::flex();
    let config = ModelConfig::preset("cpu", 126, 21, 19).expect("the cpu preset");
    let model = seeded_module(&device, 1, || Model::new(&config, &device));
    let mut style = vec![0.0; config.network.n_styles + 1];
    style[0] = 1.0;
    let cond = Conditions::repeat(0, style, batch);
    let x = Tensor::<3>::random(
        [batch, config.diffused_channels(), config.network.window],
        Distribution::Normal(0.0, 1.0),
        &device,
    );
    let forward = || {
        let _ = model.predict(x.clone(), 500, &cond).pred.into_data();
    };
    let products: Vec<_> = LAYERS
        .iter()
        .map(|&(_, c_in, c_out, kernel, frames, _)| {
            let cols = Tensor::<2>::random([batch * frames, c_in * kernel], Distribution::Normal(0.0, 1.0), &device);
            let weights = Tensor::<2>::random([c_in * kernel, c_out], Distribution::Normal(0.0, 1.0), &device);
            (cols, weights)
        })
        .collect();
    forward();
    let mut forward_ms = Vec::new();
    let mut layer_ms = vec![Vec::new(); LAYERS.len()];
    for _ in 0..repeats {
        forward_ms.push(time_ms(forward));
        for ((cols, weights), times) in products.iter().zip(&mut layer_ms) {
            times.push(time_ms(|| {
                let _ = cols.clone().matmul(weights.clone()).into_data();
            }));
        }
    }
    println!("batch {batch}, {} rayon threads, medians of {repeats} interleaved rounds", rayon::current_num_threads());
    println!("{:<28} {:>5} {:>6} {:>3} | {:>7} {:>8} {:>7}", "layer", "M", "K", "n", "ms", "GFLOP", "GFLOP/s");
    let (mut total_ms, mut total_flop) = (0.0, 0.0);
    for ((what, c_in, c_out, kernel, frames, n), times) in LAYERS.into_iter().zip(layer_ms) {
        let (m, k) = (batch * frames, c_in * kernel);
        let ms = median(times);
        let flop = 2.0 * (m * k * c_out) as f64;
        println!("{what:<28} {m:>5} {k:>6} {n:>3} | {ms:>7.2} {:>8.3} {:>7.1}", flop * n as f64 / 1e9, flop / ms / 1e6);
        total_ms += ms * n as f64;
        total_flop += flop * n as f64;
    }
    let forward = median(forward_ms);
    println!(
        "products alone: {total_ms:.1} ms per forward, {:.2} GFLOP, {:.1} GFLOP/s, {:.2} ms per clip",
        total_flop / 1e9,
        total_flop / total_ms / 1e6,
        total_ms / batch as f64
    );
    println!(
        "the model's forward: {forward:.1} ms, {:.2} ms per clip; the products are {:.0} % of it",
        forward / batch as f64,
        100.0 * total_ms / forward
    );
}
