//! Sampling new clips of a content in a style (or a blend of styles) from a loaded model.

use crate::error::Result;

use crate::clip::{to_clips, Clip};
use crate::denoiser::Conditions;
use crate::joint::denoise_jointly;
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
    /// Frames each later window shares with the previous one.
    pub overlap: usize,
    /// How the windows of a clip longer than one are made to agree.
    pub stitching: Stitching,
    pub settings: SamplerSettings,
    pub seed: u64,
}

/// How a clip longer than the model's window is stitched from windows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Stitching {
    /// All windows denoised together, their predictions averaged over the overlaps at every
    /// step ([`crate::joint`]; the default: it skates less on long walks, docs/sampling.md).
    #[default]
    Joint,
    /// One window after the other, each inpainting the previous one's overlap, the two
    /// cross-faded at the end ([`crate::windows`]).
    Sequential,
}

/// Generated clips, with the frames where the windows' cross-fades begin and end.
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
    let (model, diffusion) = (&loaded.denoiser(), &loaded.diffusion);
    let out = match req.stitching {
        Stitching::Joint => {
            let x = noise.next(c, plan.span(), &device);
            denoise_jointly(model, diffusion, &plan, &cond, &req.settings, &mut noise, x, last, None)
        }
        Stitching::Sequential => {
            denoise_windows(model, diffusion, &plan, &cond, &req.settings, &mut noise, |_, noise| {
                (noise.next(c, window, &device), last)
            })
        }
    };
    Ok(Samples {
        clips: to_clips(loaded, out.x0, out.root, out.contacts, req.settings.root_from),
        borders: out.borders,
    })
}
