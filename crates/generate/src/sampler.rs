//! The reverse process: DDPM ancestral sampling (paper eq. 3, σ_t² = β_t), DDIM (η = 0) with any
//! number of steps, classifier-free guidance, and inpainting of known frames.
//!
//! Every step runs the whole batch at once; the guided and unguided predictions share one forward
//! pass of twice the batch. Noise comes from [`Noise`], so a seed fixes the result.

use anyhow::{bail, Result};
use burn::prelude::*;
use stylemotion_model::{ModelOutput, Schedule};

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

impl Method {
    /// `ddpm` or `ddim`, with `steps` for DDIM (default 50).
    pub fn parse(name: &str, steps: Option<usize>) -> Result<Self> {
        match name {
            "ddpm" => match steps {
                None => Ok(Method::Ddpm),
                Some(_) => bail!("--steps applies to ddim only; ddpm always takes one step per timestep"),
            },
            "ddim" => {
                let steps = steps.unwrap_or(50);
                if steps == 0 {
                    bail!("--steps must be at least 1");
                }
                Ok(Method::Ddim { steps })
            }
            other => bail!("unknown sampler `{other}` (known: ddpm, ddim)"),
        }
    }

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

/// Sampler settings shared by generation and transfer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub method: Method,
    /// Classifier-free guidance scale w: ε = ε_uncond + w (ε_cond − ε_uncond); 1 is the plain model.
    pub guidance: f32,
    /// Clamp x̂0 to ±this at every step (off by default, as in the design).
    pub clamp_x0: Option<f32>,
}

impl Default for Settings {
    fn default() -> Self {
        Self { method: Method::Ddpm, guidance: 1.0, clamp_x0: None }
    }
}

/// Frames whose clean values are given: `mask [B, 1, T]` is 1 on them, 0 elsewhere.
#[derive(Clone, Debug)]
pub struct Known {
    pub values: Tensor<3>,
    pub mask: Tensor<3>,
}

impl Known {
    /// x_t with the known part replaced by the known values noised to t.
    fn impose(&self, x: Tensor<3>, schedule: &Schedule, t: usize, noise: &mut Noise) -> Tensor<3> {
        let [b, c, frames] = x.dims();
        let z = noise.next(c, frames, &x.device());
        let noised = schedule.q_sample(self.values.clone(), z, &vec![t; b]);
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

/// ε̂ under guidance `w`, with the conditional pass's heads.
pub fn guided<D: Denoiser>(model: &D, x: Tensor<3>, t: usize, cond: &Conditions, w: f32) -> ModelOutput {
    if w == 1.0 {
        return model.predict(x, t, cond);
    }
    let b = cond.batch();
    let both = cond.concat(&cond.unconditional(model.none_content()));
    let out = model.predict(Tensor::cat(vec![x.clone(), x], 0), t, &both);
    let [_, c, frames] = out.eps.dims();
    let eps_c = out.eps.clone().slice([0..b, 0..c, 0..frames]);
    let eps_u = out.eps.slice([b..2 * b, 0..c, 0..frames]);
    let first = |h: Option<Tensor<3>>| {
        h.map(|h| {
            let [_, c, f] = h.dims();
            h.slice([0..b, 0..c, 0..f])
        })
    };
    ModelOutput { eps: eps_u.clone() + (eps_c - eps_u) * w, root: first(out.root), contacts: first(out.contacts) }
}

/// Denoises `x` (at timestep `start`) to x0 along `settings.method`'s timesteps.
// Each argument is a different piece of the sampling problem (model, schedule, state, start,
// labels, settings, noise stream, inpainting constraint); bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn denoise<D: Denoiser>(
    model: &D,
    schedule: &Schedule,
    mut x: Tensor<3>,
    start: usize,
    cond: &Conditions,
    settings: &Settings,
    noise: &mut Noise,
    known: Option<&Known>,
) -> Denoised {
    let ts = settings.method.timesteps(start);
    let (ab, betas) = (schedule.alpha_bars(), schedule.betas());
    let device = x.device();
    let mut heads = (None, None);
    for (i, &t) in ts.iter().enumerate() {
        if let Some(k) = known {
            x = k.impose(x, schedule, t, noise);
        }
        let out = guided(model, x.clone(), t, cond, settings.guidance);
        heads = (out.root, out.contacts);
        let eps = out.eps;
        x = match settings.method {
            Method::Ddpm => {
                // x_{t-1} = (x_t − β_t/√(1−ᾱ_t) ε̂)/√(1−β_t) + √β_t z, z = 0 at the last step.
                let mean = match settings.clamp_x0 {
                    None => {
                        (x - eps * (betas[t] / (1.0 - ab[t]).sqrt()) as f32) * (1.0 / (1.0 - betas[t]).sqrt()) as f32
                    }
                    Some(c) => posterior_mean(schedule, schedule.predict_x0(x.clone(), eps, &[t]).clamp(-c, c), x, t),
                };
                if t == 0 {
                    mean
                } else {
                    let [_, c, f] = mean.dims();
                    mean + noise.next(c, f, &device) * betas[t].sqrt() as f32
                }
            }
            Method::Ddim { .. } => {
                let [b, ..] = x.dims();
                let mut x0 = schedule.predict_x0(x, eps.clone(), &vec![t; b]);
                if let Some(c) = settings.clamp_x0 {
                    x0 = x0.clamp(-c, c);
                }
                match ts.get(i + 1) {
                    None => x0,
                    Some(&s) => x0 * ab[s].sqrt() as f32 + eps * (1.0 - ab[s]).sqrt() as f32,
                }
            }
        };
    }
    if let Some(k) = known {
        x = k.blend(k.values.clone(), x);
    }
    Denoised { x0: x, root: heads.0, contacts: heads.1 }
}

/// The DDPM posterior mean from a (clamped) x̂0: the same step as eq. 3 written in x̂0.
fn posterior_mean(schedule: &Schedule, x0: Tensor<3>, x: Tensor<3>, t: usize) -> Tensor<3> {
    let (ab, betas) = (schedule.alpha_bars(), schedule.betas());
    let ab_prev = if t == 0 { 1.0 } else { ab[t - 1] };
    let c0 = ab_prev.sqrt() * betas[t] / (1.0 - ab[t]);
    let ct = (1.0 - betas[t]).sqrt() * (1.0 - ab_prev) / (1.0 - ab[t]);
    x0 * c0 as f32 + x * ct as f32
}

/// DDIM inversion: runs the deterministic DDIM update forwards, from clean `x0` up to timestep
/// `end`, under `cond` (no guidance), giving the x_end that DDIM maps back to about `x0`.
pub fn invert<D: Denoiser>(
    model: &D,
    schedule: &Schedule,
    x0: Tensor<3>,
    end: usize,
    steps: usize,
    cond: &Conditions,
) -> Tensor<3> {
    let mut ts = ddim_timesteps(end, steps);
    ts.reverse();
    let ab = schedule.alpha_bars();
    let mut x = x0;
    for w in ts.windows(2) {
        let (t, next) = (w[0], w[1]);
        let [b, ..] = x.dims();
        let eps = model.predict(x.clone(), t, cond).eps;
        let x0_hat = schedule.predict_x0(x, eps.clone(), &vec![t; b]);
        x = x0_hat * ab[next].sqrt() as f32 + eps * (1.0 - ab[next]).sqrt() as f32;
    }
    x
}
