//! Sampling new clips of a content in a style (or a blend of styles) from a loaded model.

use crate::error::Result;

use crate::clip::{to_clips, Clip};
use crate::denoiser::Conditions;
use crate::model_file::Loaded;
use crate::noise::Noise;
use crate::sampler::SamplerSettings;
use crate::windows::{denoise_windows, Plan};

/// What to sample.
#[derive(Clone, Debug)]
pub struct Request {
    pub content: usize,
    /// Weights over the style rows (see `labels::style_weights`).
    pub style_weights: Vec<f32>,
    /// Samples, generated as one batch.
    pub n: usize,
    pub frames: usize,
    /// Frames each later window inpaints from the previous one.
    pub overlap: usize,
    pub settings: SamplerSettings,
    pub seed: u64,
}

/// Generated clips, with the frames where window borders fall.
pub struct Samples {
    pub clips: Vec<Clip>,
    pub borders: Vec<usize>,
}

/// Samples `req.n` clips of `req.frames` frames; the same request gives the same clips.
pub fn sample(loaded: &Loaded, req: &Request) -> Result<Samples> {
    let window = loaded.config.network.window;
    let plan = Plan::new(req.frames, window, req.overlap)?;
    let cond = Conditions::repeat(req.content, req.style_weights.clone(), req.n);
    let mut noise = Noise::new(req.seed, req.n);
    let (c, last) = (loaded.config.diffused_channels(), loaded.diffusion.steps() - 1);
    let device = loaded.device.clone();
    let out = denoise_windows(&loaded.model, &loaded.diffusion, &plan, &cond, &req.settings, &mut noise, |_, noise| {
        (noise.next(c, window, &device), last)
    });
    Ok(Samples { clips: to_clips(loaded, out.x0, out.root, out.contacts), borders: out.borders })
}
