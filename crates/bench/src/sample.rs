//! `stylemotion-bench sample`: milliseconds per generated clip for DDPM-1000 and DDIM with 50, 20
//! and 10 steps, at several batch sizes, on untrained weights (the time does not depend on the
//! values).

use std::time::Instant;

use anyhow::{bail, Result};
use burn::prelude::*;
use clap::{Args, ValueEnum};
use stylemotion_data::sizes::BANDAI_NAMCO;
use stylemotion_generate::{denoise, Conditions, Method, Noise, RootFrom, SamplerSettings};
use stylemotion_model::conv::{set_conv_path, ConvPath};
use stylemotion_model::{backend, seeded_module, Diffusion, Model, ModelConfig};
use stylemotion_preview::table::Table;

/// The reverse processes to time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Sampler {
    /// 1000 ancestral steps.
    Ddpm,
    /// DDIM at each of `--steps`.
    Ddim,
}

#[derive(Args)]
pub struct SampleBench {
    /// Model preset (tiny, cpu, paper), with Bandai-Namco's sizes.
    #[arg(long, default_value = "cpu")]
    preset: String,
    /// Batch sizes, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,64")]
    batches: Vec<usize>,
    /// Samplers, comma-separated: ddpm (1000 steps), ddim (at each of --steps).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "ddpm,ddim")]
    sampler: Vec<Sampler>,
    /// DDIM step counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "50,20,10", value_parser = clap::value_parser!(u64).range(1..))]
    steps: Vec<u64>,
    /// Classifier-free guidance scale (anything but 1 doubles the batch of every forward).
    #[arg(long, default_value_t = 1.0)]
    guidance: f32,
    /// Convolution paths, comma-separated, each in its own rows, timed in turn within each round:
    /// `winograd` (F(4, 3) for kernel-3 stride-1 convs, one product over the batch for the rest;
    /// what sampling uses), `gemm` (one product over the batch everywhere) and `burn` (flex's own
    /// conv1d).
    #[arg(long, value_delimiter = ',', default_value = "winograd")]
    conv: Vec<ConvPath>,
    /// Rounds per row, interleaved across the --conv paths (the median is reported).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    rounds: u64,
    /// Backend: flex (CPU), or wgpu / cuda when built with them.
    #[arg(long, default_value = "flex")]
    device: String,
}

/// The methods to time: DDPM once, DDIM at each step count.
fn methods(args: &SampleBench) -> Vec<Method> {
    let mut out = Vec::new();
    for s in &args.sampler {
        match s {
            Sampler::Ddpm => out.push(Method::Ddpm),
            Sampler::Ddim => out.extend(args.steps.iter().map(|&steps| Method::Ddim { steps: steps as usize })),
        }
    }
    out
}

pub fn run(args: &SampleBench) -> Result<()> {
    let methods = methods(args);
    if args.batches.contains(&0) {
        bail!("batch sizes must be at least 1");
    }
    let device = backend::device(&args.device)?;
    let sizes = BANDAI_NAMCO;
    let config = ModelConfig::preset(&args.preset, sizes.rotation_channels, sizes.contents, sizes.styles)?;
    let model = seeded_module(&device, 0, || Model::new(&config, &device));
    let diffusion = Diffusion::new(&config.network.diffusion);
    let (c, t) = (config.diffused_channels(), config.network.window);
    println!(
        "preset {}, {c} channels × {t} frames, untrained weights, guidance {}, device {}",
        args.preset, args.guidance, args.device
    );
    let mut table = Table::new(["sampler", "conv", "batch", "forwards", "total s", "ms per clip"]);
    for &b in &args.batches {
        let cond = Conditions::repeat(0, one_hot(19, 0), b);
        // One untimed DDIM-2 run allocates the buffers for this batch size.
        warm(&model, &diffusion, &cond, c, t, &device);
        for &method in &methods {
            let settings = SamplerSettings {
                method,
                guidance: args.guidance,
                style_guidance: None,
                clamp_x0: None,
                eta: 0.0,
                root_from: RootFrom::default(),
                ..SamplerSettings::default()
            };
            let mut seconds = vec![Vec::new(); args.conv.len()];
            for _ in 0..args.rounds {
                for (path, times) in args.conv.iter().zip(&mut seconds) {
                    set_conv_path(*path);
                    let mut noise = Noise::new(1, b);
                    let x = noise.next(c, t, &device);
                    let clock = Instant::now();
                    let out = denoise(&model, &diffusion, x, diffusion.steps() - 1, &cond, &settings, &mut noise, None);
                    let _ = out.x0.into_data();
                    times.push(clock.elapsed().as_secs_f64());
                }
            }
            let forwards = method.timesteps(diffusion.steps() - 1).len();
            for (path, times) in args.conv.iter().zip(&mut seconds) {
                times.sort_by(f64::total_cmp);
                let s = times[times.len() / 2];
                table.row([
                    method.to_string(),
                    path.name().to_string(),
                    b.to_string(),
                    forwards.to_string(),
                    format!("{s:.2}"),
                    format!("{:.1}", 1000.0 * s / b as f64),
                ]);
            }
        }
    }
    set_conv_path(ConvPath::Winograd);
    print!("{}", table.render());
    Ok(())
}

fn warm(model: &Model, diffusion: &Diffusion, cond: &Conditions, c: usize, t: usize, device: &Device) {
    let mut noise = Noise::new(0, cond.batch());
    let x = noise.next(c, t, device);
    let settings = SamplerSettings { method: Method::Ddim { steps: 2 }, ..SamplerSettings::default() };
    let _ = denoise(model, diffusion, x, diffusion.steps() - 1, cond, &settings, &mut noise, None).x0.into_data();
}

fn one_hot(styles: usize, i: usize) -> Vec<f32> {
    (0..=styles).map(|k| if k == i { 1.0 } else { 0.0 }).collect()
}
