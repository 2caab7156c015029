//! Measures parameter counts and the time of one full training step (D step + G step + EMA)
//! on synthetic data: `cargo run --release -p stylemotion-model --example bench_step -- cpu 128 5`.
//! Arguments: preset (tiny, cpu, paper), batch size, timed steps, then any of the flags
//! `weighted` (ᾱ_t weighting), `matched` (matched physical form), `ddpm`, `findlay`.
//! Bandai-Namco sizes: 126 rotation channels, 32 frames, 10 contents, 17 styles.

use std::time::Instant;

use burn::prelude::*;
use stylemotion_model::{Batch, ModelConfig, PhysicalForm, SplitMix64, Trainer, Variant};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("tiny", String::as_str);
    let batch_size: usize = args.get(2).map_or(16, |s| s.parse().expect("batch size"));
    let steps: usize = args.get(3).map_or(5, |s| s.parse().expect("steps"));
    let mut config = ModelConfig::preset(preset, 126, 10, 17).expect("preset");
    for flag in args.iter().skip(4) {
        match flag.as_str() {
            "weighted" => config.training.train.alpha_bar_weighting = true,
            "matched" => config.training.physical_form = PhysicalForm::Matched,
            "ddpm" => config = config.with_variant(Variant::Ddpm),
            "findlay" => config = config.with_variant(Variant::Findlay),
            other => panic!("unknown flag {other}"),
        }
    }
    let device = Device::flex().autodiff();
    let mut trainer = Trainer::new(&config, &device, 1);
    trainer.body = Some(stylemotion_model::Body::chain(config.network.n_rot));
    println!(
        "preset {preset}: model {} params, discriminator {} params",
        trainer.model.num_params(),
        trainer.disc.as_ref().map_or(0, |d| d.num_params())
    );
    let mut rng = SplitMix64::new(2);
    let frames = config.network.window;
    let randn =
        |c: usize| Tensor::<3>::random([batch_size, c, frames], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
    let mut times = Vec::new();
    for i in 0..steps + 2 {
        let contacts =
            Tensor::<3>::random([batch_size, 4, frames], burn::tensor::Distribution::Bernoulli(0.5), &device);
        let content = (0..batch_size).map(|_| rng.below(10)).collect();
        let style = (0..batch_size).map(|_| rng.below(17)).collect();
        let batch = Batch::with_random_noise(&config, randn(126), randn(4), contacts, content, style, &mut rng);
        let start = Instant::now();
        let losses = trainer.step(&batch, &mut rng);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        println!("step {i}: {ms:.1} ms, {losses:?}");
        if i >= 2 {
            times.push(ms);
        }
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("median step at batch {batch_size}: {:.1} ms over {} timed steps", times[times.len() / 2], times.len());
}
