//! Style transfer of an input clip: SDEdit (noise the clip to t0 = strength·T, denoise with the
//! target style) or DDIM inversion (run DDIM forwards to t0 under the input's own labels when they
//! are known — DDIB, Su et al. 2023 — else under (none, none), then back under the target labels,
//! with guidance on the way back only). The input's root channels replace the result's, so the result
//! follows the input's path. Long inputs go through the same overlapping windows as sampling.

use crate::error::{GenerateError, Result};
use burn::prelude::Tensor;
use stylemotion_data::representation::ROOT_CHANNELS;
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::Motion;

use crate::clip::{to_clips, Clip, Input};
use crate::denoiser::Conditions;
use crate::generate::Stitching;
use crate::joint::denoise_jointly;
use crate::model_file::Loaded;
use crate::noise::Noise;
use crate::path_guide::PathGuide;
use crate::retime::{retime_root, RootRow};
use crate::sampler::{invert, Method, SamplerSettings, INVERSION_REFINEMENTS};
use crate::windows::{denoise_windows_steered, Plan, WindowSteer};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferMethod {
    Sdedit,
    Inversion,
}

impl TransferMethod {
    /// The name the command line, the messages and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sdedit => "sdedit",
            Self::Inversion => "inversion",
        }
    }
}

/// Where a restyled clip's root goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootPath {
    /// The input's root channels, frame by frame: the same path at the same time.
    #[default]
    Kept,
    /// The input's route (the same curve on the floor, the same facing along it) walked at the
    /// pace the root head predicts for the new style ([`crate::retime`]).
    Retimed,
    /// The root head's own path and speed for the restyled motion (an elderly walk is slower).
    Free,
}

impl RootPath {
    pub fn name(self) -> &'static str {
        match self {
            Self::Kept => "kept",
            Self::Retimed => "retimed",
            Self::Free => "free",
        }
    }
}

#[derive(Clone, Debug)]
pub struct TransferRequest {
    /// Content index; "none" (`n_contents`) lets the input's own motion carry the content.
    pub content: usize,
    pub style_weights: Vec<f32>,
    /// In [0, 1]: t0 = round(strength · T) noising steps; 0 returns the input.
    pub strength: f64,
    pub method: TransferMethod,
    /// The input's own (content, style weights), which inversion runs under (DDIB); `None`
    /// inverts under (none, none). SDEdit does not use it.
    pub source: Option<(usize, Vec<f32>)>,
    /// Where the restyled clip's root goes.
    pub root: RootPath,
    /// Weight of the path guidance ([`crate::path_guide`]) that generates the rotations for the
    /// kept root path; 0 turns it off. Unused with [`RootPath::Free`].
    pub path_guidance: f32,
    /// The reverse process (DDPM or DDIM) and guidance. Inversion always goes back with DDIM.
    pub settings: SamplerSettings,
    pub overlap: usize,
    /// How SDEdit stitches the windows of an input longer than one; inversion always runs its
    /// windows one after the other (each is inverted on its own).
    pub stitching: Stitching,
    pub seed: u64,
}

/// The number of noising steps for `strength`, refusing values outside [0, 1].
pub fn noising_steps(strength: f64, steps: usize) -> Result<usize> {
    if !(0.0..=1.0).contains(&strength) {
        return Err(GenerateError::Request(format!("the strength must be between 0 and 1 (got {strength})")));
    }
    Ok((strength * steps as f64).round() as usize)
}

/// Restyles `input` (already encoded for this model).
pub fn transfer(loaded: &Loaded, input: &Input, req: &TransferRequest) -> Result<Clip> {
    let steps = noising_steps(req.strength, loaded.diffusion.steps())?;
    let mut clip = Clip { frames: input.frames, rows: input.rows.clone(), start: input.start };
    if steps == 0 {
        return Ok(clip);
    }
    let t0 = steps - 1;
    let window = loaded.config.network.window;
    let plan = Plan::new(input.frames, window, req.overlap)?;
    let x_in = input.diffused(loaded, window);
    let cond = Conditions::repeat(req.content, req.style_weights.clone(), 1);
    let mut noise = Noise::new(req.seed, 1);
    let c = loaded.config.diffused_channels();
    let (model, diffusion) = (&loaded.denoiser(), &loaded.diffusion);
    let mut settings = req.settings;
    let ddim_steps = match settings.method {
        Method::Ddim { steps } => steps,
        Method::Ddpm => 50,
    };
    if req.method == TransferMethod::Inversion {
        settings.method = Method::Ddim { steps: ddim_steps };
    }
    // DDIB inverts over the timesteps its decode visits.
    let inversion_steps = settings.timesteps(diffusion, t0);
    let source = match &req.source {
        Some((content, style)) => Conditions::repeat(*content, style.clone(), 1),
        None => cond.unconditional(model_none(loaded)),
    };
    let guide = (req.path_guidance > 0.0 && req.root != RootPath::Free)
        .then(|| PathGuide::new(loaded, input, window, &cond, req.path_guidance))
        .flatten();
    let steer = |s: usize, x: &Tensor<3>, t: usize| guide.as_ref().expect("a guide").correction(s, x, t);
    let steer = guide.as_ref().map(|_| &steer as WindowSteer);
    // Joint SDEdit noises the whole input once and denoises its windows together; DDIB inverts
    // each window on its own, so its windows are decoded one after the other.
    let out = match req.method {
        TransferMethod::Sdedit if req.stitching == Stitching::Joint => {
            let span = plan.span();
            let x = x_in.clone().slice([0..1, 0..c, 0..span]);
            let x = diffusion.q_sample(x, noise.next(c, span, &loaded.device), &[t0]);
            denoise_jointly(model, diffusion, &plan, &cond, &settings, &mut noise, x, t0, steer)
        }
        TransferMethod::Sdedit | TransferMethod::Inversion => denoise_windows_steered(
            model,
            diffusion,
            &plan,
            &cond,
            &settings,
            &mut noise,
            |s, noise| {
                let part = x_in.clone().slice([0..1, 0..c, s..s + window]);
                let x = match req.method {
                    TransferMethod::Sdedit => diffusion.q_sample(part, noise.next(c, window, &loaded.device), &[t0]),
                    TransferMethod::Inversion => {
                        invert(model, diffusion, part, &inversion_steps, &source, INVERSION_REFINEMENTS)
                    }
                };
                (x, t0)
            },
            steer,
        ),
    };
    let made = to_clips(loaded, out.x0, out.root, out.contacts, settings.root_from).remove(0);
    if req.root == RootPath::Free {
        return Ok(Clip { start: input.start, ..made });
    }
    // Keep the input's root channels (raw rows), so the result walks the input's path.
    let w = made.rows.len() / made.frames;
    let n_rot = loaded.config.network.n_rot;
    for f in 0..clip.frames {
        let (dst, src) = (&mut clip.rows[f * w..(f + 1) * w], &made.rows[f * w..(f + 1) * w]);
        dst[..n_rot].copy_from_slice(&src[..n_rot]);
        dst[n_rot + ROOT_CHANNELS..].copy_from_slice(&src[n_rot + ROOT_CHANNELS..]);
    }
    if req.root == RootPath::Retimed {
        // The input's route at the restyled legs' own pace (a clip that stays within 20 cm
        // keeps its root as it is).
        let root = |rows: &[f32]| -> Vec<RootRow> {
            rows.chunks_exact(w).map(|r| std::array::from_fn(|k| r[n_rot + k] as f64)).collect()
        };
        if let Some(retimed) = retime_root(&root(&clip.rows), &root(&made.rows), 0.2 * loaded.rig.units_per_metre) {
            for (f, r) in retimed.iter().enumerate() {
                for (k, v) in r.iter().enumerate() {
                    clip.rows[f * w + n_rot + k] = *v as f32;
                }
            }
        }
    }
    Ok(clip)
}

fn model_none(loaded: &Loaded) -> usize {
    loaded.config.network.n_contents
}

/// Mean planar distance between the pelvis paths of two clips on one skeleton, in its units.
pub fn root_path_distance(a: &Motion, b: &Motion, pelvis: usize) -> f64 {
    let n = a.skeleton.len();
    let (pa, pb) = (world_positions(a), world_positions(b));
    let frames = a.frames().min(b.frames());
    if frames == 0 {
        return 0.0;
    }
    (0..frames)
        .map(|f| {
            let d = pa[f * n + pelvis] - pb[f * n + pelvis];
            (d.x() * d.x() + d.z() * d.z()).sqrt()
        })
        .sum::<f64>()
        / frames as f64
}
