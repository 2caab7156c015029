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
                let f = if n == 1 { 0.0 } else { i as f64 / (n - 1) as f64 };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, floats, plain, t3};

    fn paper_schedule() -> Schedule {
        Schedule::new(&DiffusionConfig { steps: 1000, beta_start: 1e-4, beta_end: 0.02 })
    }

    #[test]
    fn alpha_bar_matches_hand_computed_values() {
        let s = paper_schedule();
        assert_eq!(s.steps(), 1000);
        assert_eq!(s.betas()[0], 1e-4);
        assert!((s.betas()[999] - 0.02).abs() < 1e-15);
        // β_1 = 1e-4 + 0.0199 / 999.
        let beta1 = 1e-4 + 0.0199 / 999.0;
        assert!((s.betas()[1] - beta1).abs() < 1e-15);
        assert!((s.alpha_bars()[0] - 0.9999).abs() < 1e-15);
        assert!((s.alpha_bars()[1] - 0.9999 * (1.0 - beta1)).abs() < 1e-15);
        // ln ᾱ_T = Σ ln(1 − β_t) ≈ −Σβ − Σβ²/2 − Σβ³/3 with Σβ = 1000·(1e-4 + 0.02)/2 = 10.05;
        // the widely quoted value for this schedule is ᾱ_999 ≈ 4.036e-5.
        let last = s.alpha_bars()[999];
        assert!((last - 4.036e-5).abs() < 0.005e-5, "ᾱ_999 = {last}");
        assert!(s.alpha_bars().windows(2).all(|w| w[1] < w[0]));
        assert!((s.alphas()[5] - (1.0 - s.betas()[5])).abs() < 1e-15);
    }

    #[test]
    fn q_sample_at_first_step_is_hand_computed() {
        let s = paper_schedule();
        let d = plain();
        let x0 = t3(&[1.0, -2.0], [1, 1, 2], &d);
        let eps = t3(&[0.5, 3.0], [1, 1, 2], &d);
        let x_t = floats(s.q_sample(x0, eps, &[0]));
        let a = 0.9999f32.sqrt();
        assert_close(&x_t, &[a * 1.0 + 0.01 * 0.5, a * -2.0 + 0.01 * 3.0], 1e-6);
    }

    #[test]
    fn predict_x0_inverts_the_forward_noising() {
        let s = paper_schedule();
        let d = plain();
        let x0_values: Vec<f32> = (0..24).map(|i| (i as f32 * 0.37).sin() * 2.0).collect();
        let eps_values: Vec<f32> = (0..24).map(|i| (i as f32 * 1.3).cos()).collect();
        let x0 = t3(&x0_values, [3, 2, 4], &d);
        let eps = t3(&eps_values, [3, 2, 4], &d);
        let t = [0, 500, 999];
        let x_t = s.q_sample(x0, eps.clone(), &t);
        let back = floats(s.predict_x0(x_t, eps, &t));
        // At t = 999 the inverse multiplies f32 rounding by 1/√ᾱ ≈ 157.
        assert_close(&back, &x0_values, 2e-4);
    }
}
