//! Generation for evaluation: one batch of single-window clips whose every sample has its own
//! (content, style) label, so that the labels can follow the real test distribution without one
//! sampler call per label pair.

use stylemotion_generate::clip::to_clips;
use stylemotion_generate::windows::{denoise_windows, Plan};
use stylemotion_generate::{Clip, Conditions, Loaded, Noise, SamplerSettings};

/// A one-hot row over the model's `n_styles + 1` style rows.
pub fn one_hot_style(style: usize, n_styles: usize) -> Vec<f32> {
    let mut w = vec![0.0; n_styles + 1];
    w[style] = 1.0;
    w
}

/// Samples one window-long clip per `(content, style)` label, in batches of `batch`; the same
/// labels and seed give the same clips.
pub fn sample_labelled(
    loaded: &Loaded,
    labels: &[(usize, usize)],
    settings: &SamplerSettings,
    seed: u64,
    batch: usize,
) -> crate::error::Result<Vec<Clip>> {
    let window = loaded.config.network.window;
    let plan = Plan::new(window, window, 0)?;
    let (c, last) = (loaded.config.diffused_channels(), loaded.diffusion.steps() - 1);
    let n_styles = loaded.config.network.n_styles;
    let mut clips = Vec::with_capacity(labels.len());
    for (k, chunk) in labels.chunks(batch.max(1)).enumerate() {
        let cond = Conditions {
            content: chunk.iter().map(|l| l.0).collect(),
            style_weights: chunk.iter().map(|l| one_hot_style(l.1, n_styles)).collect(),
        };
        let mut noise = Noise::new(seed.wrapping_add(k as u64), chunk.len());
        let device = loaded.device.clone();
        let out =
            denoise_windows(&loaded.denoiser(), &loaded.diffusion, &plan, &cond, settings, &mut noise, |_, noise| {
                (noise.next(c, window, &device), last)
            });
        clips.extend(to_clips(loaded, out.x0, out.root, out.contacts, settings.root_from));
    }
    Ok(clips)
}
