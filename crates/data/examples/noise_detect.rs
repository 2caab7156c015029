//! How much of the diffusion's noise the data lets a simple denoiser find at the low noise
//! levels: white noise of deviation σ is added to every normalised rotation channel of the test
//! windows, and a linear high-pass (x_t − G ∗ x_t, the part a Gaussian of σ_g frames takes out)
//! scaled per channel by least squares predicts it. The mean squared error of that prediction,
//! 1 for predicting nothing, is the v-loss (≈ ε-loss at these levels) such a predictor reaches:
//! where it stays near 1, the noise is not told apart from the data's own frame-level detail
//! (docs/evaluation.md, "What each content costs the dynamics FID").
//!
//!     cargo run --release -p stylemotion-data --example noise_detect -- DATA

use std::path::PathBuf;

use stylemotion_data::{default_cache_dir, load_or_prepare, PrepareSettings};
use stylemotion_motion::filter::gaussian_kernel;
use stylemotion_motion::rng::SplitMix64;

/// The noise levels of the first timesteps under a linear β from 1e-6 (t = 0, 1, 3, 10, 20, 40).
const SIGMAS: [f64; 6] = [0.001, 0.0047, 0.0111, 0.0334, 0.065, 0.13];
/// At most this many test windows.
const MAX_WINDOWS: usize = 2000;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = PathBuf::from(std::env::args().nth(1).ok_or("usage: noise_detect DATA")?);
    let (ds, _) = load_or_prepare(&data, &PrepareSettings::default(), &default_cache_dir())?;
    let windows = ds.test_windows();
    let batch = ds.batch(&windows[..windows.len().min(MAX_WINDOWS)]);
    let (channels, frames) = (ds.frame_layout.rotations, batch.frames);
    println!("{} test windows, {channels} rotation channels", batch.batch);
    let mut rng = SplitMix64::new(7);
    for sigma_g in [0.5, 1.0] {
        let kernel = gaussian_kernel(sigma_g);
        let r = kernel.len() / 2;
        for sigma in SIGMAS {
            let mut losses: Vec<f64> = (0..channels)
                .map(|ch| {
                    // Sums of (high-pass · ε), (high-pass²) and ε² over the channel's inner frames.
                    let (mut hp_eps, mut hp2, mut eps2) = (0.0, 0.0, 0.0);
                    for i in 0..batch.batch {
                        let x = &batch.rotations[(i * channels + ch) * frames..(i * channels + ch + 1) * frames];
                        let eps: Vec<f64> = (0..frames).map(|_| rng.normal_pair().0).collect();
                        let x_t: Vec<f64> = (0..frames).map(|f| x[f] as f64 + sigma * eps[f]).collect();
                        for f in r..frames - r {
                            let smooth: f64 = kernel.iter().enumerate().map(|(j, k)| k * x_t[f + j - r]).sum();
                            let hp = (x_t[f] - smooth) / sigma;
                            hp_eps += hp * eps[f];
                            hp2 += hp * hp;
                            eps2 += eps[f] * eps[f];
                        }
                    }
                    // The least-squares scale a = Σ hp·ε / Σ hp² leaves Σ ε² − a·Σ hp·ε.
                    (eps2 - hp_eps * hp_eps / hp2) / eps2
                })
                .collect();
            losses.sort_by(f64::total_cmp);
            let mean = losses.iter().sum::<f64>() / losses.len() as f64;
            println!(
                "noise σ {sigma}, high-pass below G(σ {sigma_g}): loss mean {mean:.3}, median channel {:.3}, best channel {:.3}",
                losses[losses.len() / 2],
                losses[0]
            );
        }
    }
    Ok(())
}
