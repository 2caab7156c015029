//! What an evaluation measures and how much: the settings `stylemotion eval` fills from its flags.

use stylemotion_generate::{Method, RootFrom, RootPath, SamplerSettings, TransferMethod};
use stylemotion_motion::postprocess::PostProcess;

/// The style weight of `transfer`'s separated guidance by default (content weight 1), chosen
/// by the transfer curve (docs/sampling.md): the target style at 100 % of 100 pairs against 92 %
/// without it, at a small cost in what is kept of the input's motion.
pub const TRANSFER_STYLE_GUIDANCE: f32 = 2.0;

/// What to evaluate and how much.
#[derive(Clone, Debug)]
pub struct EvalSettings {
    /// Generated (and real) samples per repeat.
    pub n: usize,
    pub repeats: usize,
    pub sampler: SamplerSettings,
    pub seed: u64,
    /// Restyled real test windows per repeat (0 skips style transfer).
    pub transfer_pairs: usize,
    /// SDEdit strength of the transfer.
    pub strength: f64,
    /// SDEdit, or DDIB inversion under each input's own labels (from the dataset).
    pub transfer_method: TransferMethod,
    /// Where the restyled clips' root goes (the input's path by default).
    pub root: RootPath,
    /// Weight of the kept path's guidance in the transfer (0: off).
    pub path_guidance: f32,
    /// Separated guidance's style weight for the transfer only (`transfer`'s default, 2; `None`
    /// restyles with the sampler's own guidance).
    pub transfer_style_guidance: Option<f32>,
    /// Transfer targets need this many training clips of the input's content in that style
    /// (`transfer_set`; 0 draws among all other styles, the protocol before the rule).
    pub min_target_clips: usize,
    /// Condition the restyling on the input's content label (as `transfer` does by default),
    /// else on `none`.
    pub transfer_content: bool,
    /// Samples per sampler batch.
    pub batch: usize,
    /// The post-processing whose clips are scored beside the network's output.
    pub post: PostProcess,
    /// Every clip, real and generated, is smoothed by a Gaussian of this σ (frames) before its
    /// dynamics features are taken (0: as they are, the protocol). A diagnostic: it says how much
    /// of a dynamics gap lies at the frame-to-frame scale, where capture carries its marker noise.
    pub dynamics_sigma: f64,
}

impl Default for EvalSettings {
    fn default() -> Self {
        Self {
            n: 1000,
            repeats: 5,
            sampler: SamplerSettings {
                method: Method::Ddim { steps: 50 },
                guidance: 1.0,
                style_guidance: None,
                clamp_x0: None,
                eta: 0.0,
                root_from: RootFrom::default(),
                ..SamplerSettings::default()
            },
            seed: 0,
            transfer_pairs: 100,
            strength: 0.5,
            transfer_method: TransferMethod::Sdedit,
            root: RootPath::Kept,
            path_guidance: 0.0,
            min_target_clips: 3,
            transfer_style_guidance: Some(TRANSFER_STYLE_GUIDANCE),
            transfer_content: true,
            batch: 250,
            post: PostProcess::default(),
            dynamics_sigma: 0.0,
        }
    }
}
