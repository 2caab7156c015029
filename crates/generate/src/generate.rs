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

impl Stitching {
    /// The overlap of `sample` and `transfer` when none is given. Joint: half a window, so that
    /// every frame lies in two windows and the cross-fade has as many frames as can be spent on
    /// it; a quarter window left the seams at 1.5–2.9 × a clip's mean velocity change where real
    /// takes show 1.0–1.3, for a third fewer windows. Sequential: a quarter window; inpainting
    /// half a window of known frames stopped one walk in eight dead within a few windows
    /// (docs/sampling.md, "Seams").
    pub fn default_overlap(self, window: usize) -> usize {
        match self {
            Self::Joint => window / 2,
            Self::Sequential => window / 4,
        }
    }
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
