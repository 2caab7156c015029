//! Can the network denoise at all? Trains the DDPM baseline on i.i.d. N(0, 1) clips of 126
//! channels, whose best possible noise loss is exactly mean_t(ᾱ_t) ≈ 0.276, and prints how
//! close it gets (ε-prediction). This is how the need for `DiffusionConfig::noise_skip` was found.
//!
//! `cargo run --release -p stylemotion-model --example fit_gaussian -- [LR] [STEPS] [BASE] [skip]`
//! e.g. `-- 1e-3 300 16` (the tiny width, no skip: stalls near 0.94) vs `-- 1e-3 300 16 skip`.

use burn::prelude::*;
use burn::tensor::Distribution;
use stylemotion_model::{Batch, ModelConfig, PredictionTarget, SplitMix64, Trainer, Variant};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_string());
    let lr: f64 = arg(1, "1e-3").parse().expect("LR is a number");
    let steps: usize = arg(2, "300").parse().expect("STEPS is a whole number");
    let (channels, contents, styles, frames, batch) = (126, 18, 19, 32, 64);

    let mut config = ModelConfig::tiny(channels, contents, styles)
        .with_variant(Variant::Ddpm)
        .with_prediction(PredictionTarget::Eps);
    config.training.train.lr = lr;
    config.network.net.base_channels = arg(3, "16").parse().expect("BASE is a whole number");
    config.network.diffusion.noise_skip = arg(4, "") == "skip";
    let optimum = {
        let schedule = stylemotion_model::Diffusion::new(&config.network.diffusion);
        schedule.alpha_bars().iter().sum::<f64>() / schedule.steps() as f64
    };

    let device = Device::flex().autodiff();
    let mut trainer = Trainer::new(&config, &device, 1);
    trainer.body = Some(stylemotion_model::Body::chain(config.network.n_rot));
    let mut rng = SplitMix64::new(3);
    let mut recent = Vec::new();
    for k in 0..steps {
        let normal = |c: usize| Tensor::<3>::random([batch, c, frames], Distribution::Normal(0.0, 1.0), &device);
        let zeros = |c: usize| Tensor::<3>::zeros([batch, c, frames], &device);
        let content = (0..batch).map(|_| rng.below(contents)).collect();
        let style = (0..batch).map(|_| rng.below(styles)).collect();
        let b = Batch::with_random_noise(&config, normal(channels), zeros(4), zeros(4), content, style, &mut rng);
        recent.push(trainer.step(&b, &mut rng).noise);
        if (k + 1) % 50 == 0 || k + 1 == steps {
            let mean = recent.iter().sum::<f32>() / recent.len() as f32;
            println!("steps {:>4}: mean noise loss {mean:.4} (optimum {optimum:.4})", k + 1);
            recent.clear();
        }
    }
}
