//! How much frame-to-frame detail the model's inputs carry: per rotation channel of the
//! normalised test windows of each content named, the standard deviation of the part a Gaussian
//! of σ 1 frame takes out (x − G₁ ∗ x, over each window's inner frames), set beside the
//! diffusion's noise levels (docs/evaluation.md, "What each content costs the dynamics FID").
//!
//!     cargo run --release -p stylemotion-data --example frame_detail -- DATA CONTENT...

use std::path::PathBuf;

use stylemotion_data::{default_cache_dir, load_or_prepare, PrepareSettings};
use stylemotion_motion::filter::gaussian_kernel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let data = PathBuf::from(args.next().ok_or("usage: frame_detail DATA CONTENT...")?);
    let contents: Vec<String> = args.collect();
    let (ds, _) = load_or_prepare(&data, &PrepareSettings::default(), &default_cache_dir())?;
    // The Gaussian of σ 1 frame (normalised weights, cut at 3 σ).
    let kernel = gaussian_kernel(1.0);
    let radius = kernel.len() / 2;
    for name in &contents {
        let c = ds
            .contents
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("{}: no content `{name}`", data.display()))?;
        let windows: Vec<_> =
            ds.test_windows().into_iter().filter(|w| ds.clips[w.clip as usize].content == c).collect();
        if windows.is_empty() {
            println!("{name}: no test windows");
            continue;
        }
        let batch = ds.batch(&windows);
        let (channels, frames) = (ds.frame_layout.rotations, batch.frames);
        let inner = radius..frames - radius;
        let mut detail: Vec<f64> = (0..channels)
            .map(|ch| {
                let sum: f64 = (0..batch.batch)
                    .map(|i| {
                        let x = &batch.rotations[(i * channels + ch) * frames..(i * channels + ch + 1) * frames];
                        inner
                            .clone()
                            .map(|f| {
                                let smooth: f64 =
                                    kernel.iter().enumerate().map(|(j, k)| k * x[f + j - radius] as f64).sum();
                                (x[f] as f64 - smooth).powi(2)
                            })
                            .sum::<f64>()
                            / inner.len() as f64
                    })
                    .sum();
                (sum / batch.batch as f64).sqrt()
            })
            .collect();
        detail.sort_by(f64::total_cmp);
        let at = |q: f64| detail[((detail.len() - 1) as f64 * q).round() as usize];
        println!(
            "{name}: {} test windows; detail per rotation channel (normalised units): median {:.4}, 90th percentile {:.4}, largest {:.4}",
            batch.batch,
            at(0.5),
            at(0.9),
            at(1.0)
        );
    }
    Ok(())
}
