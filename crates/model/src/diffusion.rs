//! The forward process of DDPM (paper eqs. 1–2, 7–8): a linear β schedule, q(x_t | x0) and
//! the reconstruction x̂0 from predicted noise.
//!
//! Timesteps are indices `0..steps`; index `t` uses `β_t` and `ᾱ_t = Π_{s≤t} (1 − β_s)`, so
//! `t = 0` is the first, least noisy step. Coefficients are computed in f64 and stored, then
//! converted to f32 only when they become tensors.

use burn::prelude::*;

use crate::config::DiffusionConfig;

#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    betas: Vec<f64>,
    alpha_bars: Vec<f64>,
}

impl Schedule {
    /// β linear from `beta_start` to `beta_end` over `steps` (inclusive at both ends).
    pub fn new(config: &DiffusionConfig) -> Self {
        let n = config.steps;
        let betas: Vec<f64> = (0..n)
            .map(|i| {
                let f = if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                config.beta_start + f * (config.beta_end - config.beta_start)
            })
            .collect();
        let alpha_bars = betas
            .iter()
            .scan(1.0, |prod, beta| {
                *prod *= 1.0 - beta;
                Some(*prod)
            })
            .collect();
        Self { betas, alpha_bars }
    }

    pub fn steps(&self) -> usize {
        self.betas.len()
    }

    pub fn betas(&self) -> &[f64] {
        &self.betas
    }

    pub fn alphas(&self) -> Vec<f64> {
        self.betas.iter().map(|b| 1.0 - b).collect()
    }

    pub fn alpha_bars(&self) -> &[f64] {
        &self.alpha_bars
    }

    /// Per-sample `f(ᾱ_t)` as a `[B, 1, 1]` tensor that broadcasts over `[B, C, T]`.
    pub fn coefficient(&self, t: &[usize], f: impl Fn(f64) -> f64, device: &Device) -> Tensor<3> {
        let values: Vec<f32> = t.iter().map(|&i| f(self.alpha_bars[i]) as f32).collect();
        Tensor::<1>::from_floats(values.as_slice(), device).reshape([t.len(), 1, 1])
    }

    /// Per-sample ᾱ_t as `[B]`.
    pub fn alpha_bar_tensor(&self, t: &[usize], device: &Device) -> Tensor<1> {
        let values: Vec<f32> = t.iter().map(|&i| self.alpha_bars[i] as f32).collect();
        Tensor::from_floats(values.as_slice(), device)
    }

    /// x_t = √ᾱ_t x0 + √(1 − ᾱ_t) ε.
    pub fn q_sample(&self, x0: Tensor<3>, eps: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x0.device();
        let a = self.coefficient(t, f64::sqrt, &device);
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        x0 * a + eps * s
    }

    /// x̂0 = (x_t − √(1 − ᾱ_t) ε̂) / √ᾱ_t (paper eq. 8), unclamped.
    pub fn predict_x0(&self, x_t: Tensor<3>, eps_hat: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x_t.device();
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        let inv_a = self.coefficient(t, |ab| 1.0 / ab.sqrt(), &device);
        (x_t - eps_hat * s) * inv_a
    }
}
