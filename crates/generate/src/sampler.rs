//! The reverse process: DDPM ancestral sampling (paper eq. 3, σ_t² = β_t), DDIM (η = 0) with any
//! number of steps, classifier-free guidance, and inpainting of known frames.
//!
//! Every step runs the whole batch at once; the guided and unguided predictions share one forward
//! pass of twice the batch. Noise comes from [`Noise`], so a seed fixes the result.

use burn::prelude::*;
use stylemotion_model::{Diffusion, Heads, ModelOutput};

use crate::denoiser::{Conditions, Denoiser};
use crate::noise::Noise;

/// How to walk from x_t back to x0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// One ancestral step per timestep, σ_t² = β_t (paper eq. 3).
    Ddpm,
    /// Deterministic DDIM (η = 0) over `steps` timesteps spread evenly down to 0.
    Ddim { steps: usize },
}

/// `DDPM` or `DDIM-K`, as the messages and tables name the samplers.
impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Method::Ddpm => write!(f, "DDPM"),
            Method::Ddim { steps } => write!(f, "DDIM-{steps}"),
        }
    }
}

impl Method {
    /// The timesteps visited, from `start` (inclusive) down to 0.
    pub fn timesteps(&self, start: usize) -> Vec<usize> {
        match *self {
            Method::Ddpm => (0..=start).rev().collect(),
            Method::Ddim { steps } => ddim_timesteps(start, steps),
        }
    }
}

/// `k` timesteps evenly spaced from `start` down to 0 (rounded, deduplicated); `k = start + 1`
/// visits every one.
pub fn ddim_timesteps(start: usize, k: usize) -> Vec<usize> {
    let k = k.clamp(1, start + 1);
    if k == 1 {
        return vec![start];
    }
    let mut ts: Vec<usize> =
        (0..k).map(|i| ((i as f64 * start as f64) / (k - 1) as f64).round() as usize).rev().collect();
    ts.dedup();
    ts
}

/// How DDIM spreads its timesteps between the start and 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Spacing {
    /// Evenly in t ([`ddim_timesteps`]).
    #[default]
    Uniform,
    /// Evenly in σ^(1/7), σ_t = √((1 − ᾱ_t)/ᾱ_t) (Karras et al. 2022's ρ = 7): the steps crowd
    /// towards the lowest noise levels, where the frame-level detail is decided
    /// ([`karras_timesteps`]).
    Karras,
}

/// `k` timesteps from `start` down to 0 spaced evenly in σ^(1/ρ) (EDM's schedule), each the
/// timestep whose σ is nearest in log; timesteps that several fall on are visited once, so fewer
/// than `k` may come back.
pub fn karras_timesteps(alpha_bars: &[f64], start: usize, k: usize, rho: f64) -> Vec<usize> {
    let k = k.clamp(1, start + 1);
    if k == 1 {
        return vec![start];
    }
    let log_sigma: Vec<f64> = alpha_bars[..=start].iter().map(|&a| ((1.0 - a) / a).sqrt().ln()).collect();
    let (hi, lo) = (log_sigma[start].exp().powf(1.0 / rho), log_sigma[0].exp().powf(1.0 / rho));
    let mut ts: Vec<usize> = (0..k)
        .map(|i| {
            let target = (hi + i as f64 / (k - 1) as f64 * (lo - hi)).powf(rho).ln();
            let nearest = log_sigma.partition_point(|&l| l < target).min(start);
            match nearest {
                0 => 0,
                n if (log_sigma[n] - target).abs() < (target - log_sigma[n - 1]).abs() => n,
                n => n - 1,
            }
        })
        .collect();
    ts.dedup();
    ts
}

/// Sampler settings shared by generation and transfer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerSettings {
    pub method: Method,
    /// Classifier-free guidance scale w: ε = ε_uncond + w (ε_cond − ε_uncond); 1 is the plain model.
    /// With `style_guidance`, the weight of the content term instead (see [`guided_separately`]).
    pub guidance: f32,
    /// Separated guidance's style weight w_s: style guided against (content, none), content
    /// against (none, none) with `guidance`. `None` (or equal to `guidance`) is plain guidance.
    pub style_guidance: Option<f32>,
    /// Clamp x̂0 to ±this at every step (off by default, as in the design).
    pub clamp_x0: Option<f32>,
    /// DDIM's stochasticity η ([`Diffusion::ddim_step_eta`]): 0 is deterministic DDIM, 1 gives
    /// each jump the posterior's variance. Ignored by DDPM and by DDIM inversion.
    pub eta: f32,
    /// Where the clip's planar root velocity comes from once the sampler is done.
    pub root_from: RootFrom,
    /// How DDIM spreads its steps. Ignored by DDPM.
    pub spacing: Spacing,
}

impl SamplerSettings {
    /// The timesteps the sampler visits from `start` down to 0 under `diffusion`'s schedule.
    pub fn timesteps(&self, diffusion: &Diffusion, start: usize) -> Vec<usize> {
        match (self.method, self.spacing) {
            (Method::Ddim { steps }, Spacing::Karras) => karras_timesteps(diffusion.alpha_bars(), start, steps, 7.0),
            (method, _) => method.timesteps(start),
        }
    }
}

/// Where a generated clip's planar root velocity (the pelvis's path over the floor) comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RootFrom {
    /// The root head's r̂ (the diffused root channels for the baselines), as in the paper.
    Head,
    /// The legs, wherever a foot is predicted on the ground: the pelvis moves so that the feet in
    /// contact stay where they are ([`root_from_stance`]); the head's r̂ elsewhere. The head
    /// regresses to the mean of the small sway of a standing body, so under its r̂ the legs
    /// drift (docs/sampling.md, "The root from the stance feet").
    ///
    /// [`root_from_stance`]: stylemotion_data::representation::root_from_stance
    #[default]
    Stance,
}

impl Default for SamplerSettings {
    fn default() -> Self {
        Self {
            method: Method::Ddpm,
            guidance: 1.0,
            style_guidance: None,
            clamp_x0: None,
            eta: 0.0,
            root_from: RootFrom::default(),
            spacing: Spacing::default(),
        }
    }
}

/// Frames whose clean values are given: `mask [B, 1, T]` is 1 on them, 0 elsewhere.
#[derive(Clone, Debug)]
pub struct Known {
    pub values: Tensor<3>,
    pub mask: Tensor<3>,
    /// Whether the result holds the known values exactly on the known frames (inpainting), or the
    /// model's own last prediction there (for callers that blend it in themselves, as long clips
    /// cross-fade their window overlaps).
    pub exact: bool,
}

impl Known {
    /// x_t with the known part replaced by the known values noised to t.
    fn impose(&self, x: Tensor<3>, diffusion: &Diffusion, t: usize, noise: &mut Noise) -> Tensor<3> {
        let [b, c, frames] = x.dims();
        let z = noise.next(c, frames, &x.device());
        let noised = diffusion.q_sample(self.values.clone(), z, &vec![t; b]);
        self.blend(noised, x)
    }

    fn blend(&self, known: Tensor<3>, free: Tensor<3>) -> Tensor<3> {
        let m = self.mask.clone();
        known * m.clone() + free * (m.neg() + 1.0)
    }
}

/// The sampler's result: x0 and the heads' root and contacts at the final step (`None` for the
/// baselines, whose x0 holds them).
#[derive(Clone, Debug)]
pub struct Denoised {
    pub x0: Tensor<3>,
    pub root: Option<Tensor<3>>,
    pub contacts: Option<Tensor<3>>,
}

/// The network's prediction under guidance `w`, with the conditional pass's heads. The
/// combination u + w (c − u) is affine with weights summing to 1, so it means the same whether
/// the prediction is ε, x0 or v.
pub fn guided<D: Denoiser>(model: &D, x: Tensor<3>, t: usize, cond: &Conditions, w: f32, heads: Heads) -> ModelOutput {
    if w == 1.0 {
        return model.predict_with(x, t, cond, heads);
    }
    let b = cond.batch();
    let both = cond.concat(&cond.unconditional(model.none_content()));
    let out = model.predict_with(Tensor::cat(vec![x.clone(), x], 0), t, &both, heads);
    let [_, c, frames] = out.pred.dims();
    let pred_c = out.pred.clone().slice([0..b, 0..c, 0..frames]);
    let pred_u = out.pred.slice([b..2 * b, 0..c, 0..frames]);
    let first = |h: Option<Tensor<3>>| {
        h.map(|h| {
            let [_, c, f] = h.dims();
            h.slice([0..b, 0..c, 0..f])
        })
    };
    ModelOutput { pred: pred_u.clone() + (pred_c - pred_u) * w, root: first(out.root), contacts: first(out.contacts) }
}

/// Separated guidance: u + w_c (c − u) + w_s (f − c), with u the (none, none) prediction, c the
/// (content, none) one and f the full (content, style) one, from one forward pass of three times
/// the batch. Content is guided against nothing, style against the content alone, each with its
/// own weight; at w_c = w_s = w it is [`guided`] with w, and at (1, 1) the plain conditional
/// model. With content "none", c is u and only the style term acts.
pub fn guided_separately<D: Denoiser>(
    model: &D,
    x: Tensor<3>,
    t: usize,
    cond: &Conditions,
    content_weight: f32,
    style_weight: f32,
    heads: Heads,
) -> ModelOutput {
    let b = cond.batch();
    let all = cond.concat(&cond.without_style()).concat(&cond.unconditional(model.none_content()));
    let out = model.predict_with(Tensor::cat(vec![x.clone(), x.clone(), x], 0), t, &all, heads);
    let [_, c, frames] = out.pred.dims();
    let part = |k: usize| out.pred.clone().slice([k * b..(k + 1) * b, 0..c, 0..frames]);
    let (full, content_only, none) = (part(0), part(1), part(2));
    let first = |h: Option<Tensor<3>>| {
        h.map(|h| {
            let [_, c, f] = h.dims();
            h.slice([0..b, 0..c, 0..f])
        })
    };
    let pred = none.clone() + (content_only.clone() - none) * content_weight + (full - content_only) * style_weight;
    ModelOutput { pred, root: first(out.root), contacts: first(out.contacts) }
}

/// The prediction under `settings`' guidance: [`guided_separately`] when it has a style weight
/// other than the content weight, else [`guided`].
pub fn guided_by<D: Denoiser>(
    model: &D,
    x: Tensor<3>,
    t: usize,
    cond: &Conditions,
    settings: &SamplerSettings,
    heads: Heads,
) -> ModelOutput {
    match settings.style_guidance {
        Some(ws) if ws != settings.guidance => guided_separately(model, x, t, cond, settings.guidance, ws, heads),
        _ => guided(model, x, t, cond, settings.guidance, heads),
    }
}

/// (x̂0, ε̂) at x_t from the (guided) prediction, with x̂0 clamped to ±`clamp` when asked (ε̂
/// then follows the clamped x̂0).
pub(crate) fn estimate(
    diffusion: &Diffusion,
    x: Tensor<3>,
    pred: Tensor<3>,
    t: usize,
    clamp: Option<f32>,
) -> (Tensor<3>, Tensor<3>) {
    let ts = vec![t; x.dims()[0]];
    let (x0, eps) = diffusion.interpret(x.clone(), pred, &ts);
    match clamp {
        None => (x0, eps),
        Some(c) => {
            let x0 = x0.clamp(-c, c);
            let eps = diffusion.eps_from_x0(x, x0.clone(), &ts);
            (x0, eps)
        }
    }
}

/// One step of `settings.method` from `x` at timestep `t` to `next` (`None`: the end), given x̂0
/// and, where the caller has it, ε̂ (else it is read from x_t and x̂0): DDPM's ancestral step or
/// DDIM's with `settings.eta`. Noise is drawn from `noise` only where the step has some. Both
/// samplers' loops ([`denoise_steered`], `joint::denoise_jointly`) take their steps here.
// The arguments are the step's whole state; bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn reverse_step(
    diffusion: &Diffusion,
    settings: &SamplerSettings,
    x: Tensor<3>,
    x0: Tensor<3>,
    eps: Option<Tensor<3>>,
    t: usize,
    next: Option<usize>,
    noise: &mut Noise,
) -> Tensor<3> {
    let [b, c, frames] = x.dims();
    let device = x.device();
    let z = || noise.next(c, frames, &device);
    match settings.method {
        Method::Ddpm => diffusion.ddpm_step(x, x0, t, z),
        Method::Ddim { .. } => {
            let eps = eps.unwrap_or_else(|| diffusion.eps_from_x0(x, x0.clone(), &vec![t; b]));
            diffusion.ddim_step_eta(x0, eps, t, next, settings.eta as f64, z)
        }
    }
}

/// A correction of x̂0 at every step, from (x_t, t): steers the reverse process towards a
/// constraint that is not a diffused channel (transfer's kept root path, [`crate::path_guide`]).
pub type Steer<'a> = &'a dyn Fn(&Tensor<3>, usize) -> Tensor<3>;

/// Denoises `x` (at timestep `start`) to x0 along `settings.method`'s timesteps.
// Each argument is a different piece of the sampling problem (model, diffusion, state, start,
// labels, settings, noise stream, inpainting constraint); bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn denoise<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    x: Tensor<3>,
    start: usize,
    cond: &Conditions,
    settings: &SamplerSettings,
    noise: &mut Noise,
    known: Option<&Known>,
) -> Denoised {
    denoise_steered(model, diffusion, x, start, cond, settings, noise, known, None)
}

/// [`denoise`] with x̂0 corrected by `steer` at every step (ε̂ follows the corrected x̂0).
#[allow(clippy::too_many_arguments)]
pub fn denoise_steered<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    mut x: Tensor<3>,
    start: usize,
    cond: &Conditions,
    settings: &SamplerSettings,
    noise: &mut Noise,
    known: Option<&Known>,
    steer: Option<Steer>,
) -> Denoised {
    let ts = settings.timesteps(diffusion, start);
    let mut last_heads = (None, None);
    for (i, &t) in ts.iter().enumerate() {
        if let Some(k) = known {
            x = k.impose(x, diffusion, t, noise);
        }
        // Only the last step's heads are returned.
        let heads = if i + 1 == ts.len() { Heads::Predict } else { Heads::Skip };
        let out = guided_by(model, x.clone(), t, cond, settings, heads);
        last_heads = (out.root, out.contacts);
        let (mut x0, mut eps) = estimate(diffusion, x.clone(), out.pred, t, settings.clamp_x0);
        if let Some(steer) = steer {
            x0 = x0 + steer(&x, t);
            eps = diffusion.eps_from_x0(x.clone(), x0.clone(), &vec![t; x.dims()[0]]);
        }
        x = reverse_step(diffusion, settings, x, x0, Some(eps), t, ts.get(i + 1).copied(), noise);
    }
    if let Some(k) = known.filter(|k| k.exact) {
        x = k.blend(k.values.clone(), x);
    }
    Denoised { x0: x, root: last_heads.0, contacts: last_heads.1 }
}

/// Refinements of each DDIM inversion step (see [`invert`]). On the shipped model's transfer
/// (100 pairs, docs/sampling.md) 0 / 3 / 10 reach the target style 69 / 84 / 89 % of the time
/// and keep the content 60 / 76 / 81 %; each costs one forward pass per step.
pub const INVERSION_REFINEMENTS: usize = 10;

/// DDIM inversion: runs the deterministic DDIM update forwards, from clean `x0` up through the
/// timesteps `ts` (given from the end down to 0, as the decoder visits them, so that an inversion
/// and its decode share any spacing: [`SamplerSettings::timesteps`]), under `cond` (no
/// guidance), giving the x_end that DDIM maps back to about `x0`.
///
/// The plain step (`refinements` = 0) takes x_n from the prediction at (x_t, t). For an
/// x0-predicting network that reads ε̂ = (x_t − √ᾱ_t x̂0) / √(1 − ᾱ_t) at t ≈ 0, which multiplies
/// x̂0's error by up to 100, and the decoder, which predicts at x_n, does not come back to x_t.
/// Each refinement reads ε̂ at the current guess of x_n instead and takes the x̂0 that this ε̂ and
/// x_t imply, so the fixed point is the x_n whose DDIM step back lands exactly on x_t. Each
/// refinement moves the guess by √(ᾱ_n/ᾱ_t) times the decoder's miss of x_t, which contracts
/// where the network's x̂0 follows its input near t (a good denoiser); on a random network it
/// converges slowly (about 10 % per refinement, tested).
pub fn invert<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    x0: Tensor<3>,
    ts: &[usize],
    cond: &Conditions,
    refinements: usize,
) -> Tensor<3> {
    let mut ts = ts.to_vec();
    ts.reverse();
    let mut x = x0;
    for w in ts.windows(2) {
        let (t, next) = (w[0], w[1]);
        let pred = model.predict_with(x.clone(), t, cond, Heads::Skip).pred;
        let (x0_hat, eps) = estimate(diffusion, x.clone(), pred, t, None);
        let mut guess = diffusion.ddim_step(x0_hat, eps, Some(next));
        let at_t = vec![t; x.dims()[0]];
        for _ in 0..refinements {
            let pred = model.predict_with(guess.clone(), next, cond, Heads::Skip).pred;
            let (_, eps) = estimate(diffusion, guess, pred, next, None);
            let x0_implied = diffusion.x0_from_eps(x.clone(), eps.clone(), &at_t);
            guess = diffusion.ddim_step(x0_implied, eps, Some(next));
        }
        x = guess;
    }
    x
}
