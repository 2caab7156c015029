//! The Gaussian diffusion process, and all of its maths: the β schedule, q(x_t | x0), the
//! conversions between the network's prediction and ε, x0 and v, the posterior q(x_{t−1} | x_t, x0),
//! and the DDPM, DDIM and reverse-DDIM steps (as guided-diffusion's `GaussianDiffusion`).
//!
//! The network sees only (x_t, t, labels) and returns a raw tensor; what that tensor means is
//! the diffusion's [`PredictionTarget`], and [`Diffusion::interpret`] turns it into x̂0 and ε̂.
//! Samplers keep only their loops, guidance and inpainting.
//!
//! Timesteps are indices `0..steps`; index `t` uses `β_t` and `ᾱ_t = Π_{s≤t} (1 − β_s)`, so
//! `t = 0` is the first, least noisy step. Coefficients are computed in f64 and stored, then
//! converted to f32 only when they become tensors.

use burn::prelude::*;

use crate::config::{BetaSchedule, DiffusionConfig, PredictionTarget};

#[derive(Debug, Clone, PartialEq)]
pub struct Diffusion {
    betas: Vec<f64>,
    alpha_bars: Vec<f64>,
    prediction: PredictionTarget,
    noise_skip: bool,
    detail_skip: f64,
}

/// The β of each step: linear from `beta_start` to `beta_end` (inclusive at both ends; the
/// paper), or Nichol & Dhariwal's cosine ᾱ(t) = cos²((t/T + s)/(1 + s) · π/2), s = 0.008, with
/// β clipped at 0.999.
fn betas(config: &DiffusionConfig) -> Vec<f64> {
    let n = config.steps;
    match config.schedule {
        BetaSchedule::Linear => (0..n)
            .map(|i| {
                let f = if n == 1 { 0.0 } else { i as f64 / (n - 1) as f64 };
                config.beta_start + f * (config.beta_end - config.beta_start)
            })
            .collect(),
        BetaSchedule::Cosine => {
            let s = 0.008;
            let f = |i: usize| ((i as f64 / n as f64 + s) / (1.0 + s) * std::f64::consts::FRAC_PI_2).cos().powi(2);
            (0..n).map(|i| (1.0 - f(i + 1) / f(i)).min(0.999)).collect()
        }
    }
}

impl Diffusion {
    pub fn new(config: &DiffusionConfig) -> Self {
        let betas = betas(config);
        let alpha_bars = betas
            .iter()
            .scan(1.0, |prod, beta| {
                *prod *= 1.0 - beta;
                Some(*prod)
            })
            .collect();
        Self {
            betas,
            alpha_bars,
            prediction: config.prediction,
            noise_skip: config.noise_skip,
            detail_skip: config.detail_skip,
        }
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

    /// What the network's raw output means.
    pub fn prediction(&self) -> PredictionTarget {
        self.prediction
    }

    /// Signal-to-noise ratio ᾱ_t / (1 − ᾱ_t) of step `t`.
    pub fn snr(&self, t: usize) -> f64 {
        let ab = self.alpha_bars[t];
        ab / (1.0 - ab)
    }

    /// Per-sample `f(ᾱ_t)` as a `[B, 1, 1]` tensor that broadcasts over `[B, C, T]`.
    pub fn coefficient(&self, t: &[usize], f: impl Fn(f64) -> f64, device: &Device) -> Tensor<3> {
        let values: Vec<f32> = t.iter().map(|&i| f(self.alpha_bars[i]) as f32).collect();
        Tensor::<1>::from_floats(values.as_slice(), device).reshape([t.len(), 1, 1])
    }

    /// Per-sample ᾱ_t as `[B]`.
    pub fn alpha_bar_tensor(&self, t: &[usize], device: &Device) -> Tensor<1> {
        self.per_sample(t, |i| self.alpha_bars[i], device)
    }

    /// Per-sample `f(t)` as `[B]`.
    pub fn per_sample(&self, t: &[usize], f: impl Fn(usize) -> f64, device: &Device) -> Tensor<1> {
        let values: Vec<f32> = t.iter().map(|&i| f(i) as f32).collect();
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
    pub fn x0_from_eps(&self, x_t: Tensor<3>, eps: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x_t.device();
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        let inv_a = self.coefficient(t, |ab| 1.0 / ab.sqrt(), &device);
        (x_t - eps * s) * inv_a
    }

    /// ε̂ = (x_t − √ᾱ_t x̂0) / √(1 − ᾱ_t).
    pub fn eps_from_x0(&self, x_t: Tensor<3>, x0: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x_t.device();
        let a = self.coefficient(t, f64::sqrt, &device);
        let inv_s = self.coefficient(t, |ab| 1.0 / (1.0 - ab).sqrt(), &device);
        (x_t - x0 * a) * inv_s
    }

    /// v = √ᾱ_t ε − √(1 − ᾱ_t) x0 (Salimans & Ho 2022).
    pub fn v_from(&self, x0: Tensor<3>, eps: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x0.device();
        let a = self.coefficient(t, f64::sqrt, &device);
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        eps * a - x0 * s
    }

    /// x̂0 = √ᾱ_t x_t − √(1 − ᾱ_t) v̂.
    pub fn x0_from_v(&self, x_t: Tensor<3>, v: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x_t.device();
        let a = self.coefficient(t, f64::sqrt, &device);
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        x_t * a - v * s
    }

    /// ε̂ = √(1 − ᾱ_t) x_t + √ᾱ_t v̂.
    pub fn eps_from_v(&self, x_t: Tensor<3>, v: Tensor<3>, t: &[usize]) -> Tensor<3> {
        let device = x_t.device();
        let a = self.coefficient(t, f64::sqrt, &device);
        let s = self.coefficient(t, |ab| (1.0 - ab).sqrt(), &device);
        x_t * s + v * a
    }

    /// The network's raw output read as the prediction target, with the noise skip added where it
    /// is on: for ε, ε̂ = raw + √(1 − ᾱ_t) x_t (the best linear denoiser of unit-variance data;
    /// the form the shipped ε-models were trained with, docs/training.md "The noise skip").
    /// For x0 with the detail skip, x̂0 = (1 − λ_t)·raw + λ_t·x_t/√ᾱ_t
    /// (`DiffusionConfig::detail_skip`).
    pub fn predicted_target(&self, x_t: &Tensor<3>, raw: Tensor<3>, t: &[usize]) -> Tensor<3> {
        match (self.prediction, self.noise_skip) {
            (PredictionTarget::Eps, true) => {
                raw + x_t.clone() * self.coefficient(t, |ab| (1.0 - ab).sqrt(), &x_t.device())
            }
            (PredictionTarget::X0, _) if self.detail_skip > 0.0 => {
                let d2 = self.detail_skip * self.detail_skip;
                let lambda = move |ab: f64| d2 * ab / (d2 * ab + 1.0 - ab);
                let device = x_t.device();
                raw * self.coefficient(t, move |ab| 1.0 - lambda(ab), &device)
                    + x_t.clone() * self.coefficient(t, move |ab| lambda(ab) / ab.sqrt(), &device)
            }
            _ => raw,
        }
    }

    /// What [`Diffusion::predicted_target`] should equal for a clean `x0` noised with `eps`.
    pub fn target(&self, x0: Tensor<3>, eps: Tensor<3>, t: &[usize]) -> Tensor<3> {
        match self.prediction {
            PredictionTarget::Eps => eps,
            PredictionTarget::X0 => x0,
            PredictionTarget::V => self.v_from(x0, eps, t),
        }
    }

    /// (x̂0, ε̂) from the network's raw output at x_t.
    pub fn interpret(&self, x_t: Tensor<3>, raw: Tensor<3>, t: &[usize]) -> (Tensor<3>, Tensor<3>) {
        let pred = self.predicted_target(&x_t, raw, t);
        self.from_target(x_t, pred, t)
    }

    /// (x̂0, ε̂) from a prediction already read as the target ([`Diffusion::predicted_target`]).
    pub fn from_target(&self, x_t: Tensor<3>, pred: Tensor<3>, t: &[usize]) -> (Tensor<3>, Tensor<3>) {
        match self.prediction {
            PredictionTarget::Eps => (self.x0_from_eps(x_t, pred.clone(), t), pred),
            PredictionTarget::X0 => (pred.clone(), self.eps_from_x0(x_t, pred, t)),
            PredictionTarget::V => (self.x0_from_v(x_t.clone(), pred.clone(), t), self.eps_from_v(x_t, pred, t)),
        }
    }

    /// The per-sample loss weight, in the prediction's own space, that makes the denoising loss
    /// an x0 loss weighted by min(SNR_t, γ) (Min-SNR-γ, Hang et al. 2023): min(SNR, γ)/SNR for ε,
    /// min(SNR, γ) for x0, min(SNR, γ)/(SNR + 1) for v.
    pub fn min_snr_weight(&self, t: usize, gamma: f64) -> f64 {
        let snr = self.snr(t);
        let clipped = snr.min(gamma);
        match self.prediction {
            PredictionTarget::Eps => clipped / snr,
            PredictionTarget::X0 => clipped,
            PredictionTarget::V => clipped / (snr + 1.0),
        }
    }

    /// Coefficients (on x̂0, on x_t) of the posterior mean of q(x_{t−1} | x_t, x0).
    pub fn posterior_mean_coefficients(&self, t: usize) -> (f64, f64) {
        let (ab, beta) = (self.alpha_bars[t], self.betas[t]);
        let ab_prev = if t == 0 { 1.0 } else { self.alpha_bars[t - 1] };
        ((ab_prev.sqrt() * beta / (1.0 - ab)), ((1.0 - beta).sqrt() * (1.0 - ab_prev) / (1.0 - ab)))
    }

    /// The posterior variance β̃_t = (1 − ᾱ_{t−1}) / (1 − ᾱ_t) · β_t (0 at t = 0).
    pub fn posterior_variance(&self, t: usize) -> f64 {
        let ab_prev = if t == 0 { 1.0 } else { self.alpha_bars[t - 1] };
        (1.0 - ab_prev) / (1.0 - self.alpha_bars[t]) * self.betas[t]
    }

    /// The posterior mean μ̃_t(x_t, x̂0) for one timestep shared by the batch.
    pub fn posterior_mean(&self, x0: Tensor<3>, x_t: Tensor<3>, t: usize) -> Tensor<3> {
        let (c0, ct) = self.posterior_mean_coefficients(t);
        x0 * c0 as f32 + x_t * ct as f32
    }

    /// One DDPM ancestral step (paper eq. 3, σ_t² = β_t): x_{t−1} = μ̃_t(x_t, x̂0) + √β_t z, with
    /// z = 0 at the last step. `z` is drawn only when needed.
    pub fn ddpm_step(&self, x_t: Tensor<3>, x0: Tensor<3>, t: usize, z: impl FnOnce() -> Tensor<3>) -> Tensor<3> {
        let mean = self.posterior_mean(x0, x_t, t);
        if t == 0 {
            mean
        } else {
            mean + z() * self.betas[t].sqrt() as f32
        }
    }

    /// One deterministic DDIM step (η = 0) to timestep `next` (`None` = the end: x̂0 itself):
    /// x_next = √ᾱ_next x̂0 + √(1 − ᾱ_next) ε̂. With `next` above the current step it is the
    /// reverse (inversion) step.
    pub fn ddim_step(&self, x0: Tensor<3>, eps: Tensor<3>, next: Option<usize>) -> Tensor<3> {
        match next {
            None => x0,
            Some(s) => {
                let ab = self.alpha_bars[s];
                x0 * ab.sqrt() as f32 + eps * (1.0 - ab).sqrt() as f32
            }
        }
    }

    /// The DDIM step from `t` to `next` with stochasticity η (Song et al. 2021, eq. 12):
    /// x_next = √ᾱ_n x̂0 + √(1 − ᾱ_n − σ²) ε̂ + σ z, σ = η √((1 − ᾱ_n)/(1 − ᾱ_t)) √(1 − ᾱ_t/ᾱ_n).
    /// η = 0 is [`Diffusion::ddim_step`]; η = 1 gives every jump the posterior variance of
    /// q(x_next | x_t, x0), so with one-step jumps it is DDPM with σ² = β̃_t. `z` is drawn only
    /// when σ > 0.
    pub fn ddim_step_eta(
        &self,
        x0: Tensor<3>,
        eps: Tensor<3>,
        t: usize,
        next: Option<usize>,
        eta: f64,
        z: impl FnOnce() -> Tensor<3>,
    ) -> Tensor<3> {
        match next {
            Some(s) if eta > 0.0 => {
                let (at, an) = (self.alpha_bars[t], self.alpha_bars[s]);
                let sigma = eta * ((1.0 - an) / (1.0 - at) * (1.0 - at / an)).max(0.0).sqrt();
                let direction = (1.0 - an - sigma * sigma).max(0.0).sqrt();
                x0 * an.sqrt() as f32 + eps * direction as f32 + z() * sigma as f32
            }
            _ => self.ddim_step(x0, eps, next),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, floats, plain, t3};

    fn config(prediction: PredictionTarget, schedule: BetaSchedule) -> DiffusionConfig {
        DiffusionConfig {
            steps: 1000,
            beta_start: 1e-4,
            beta_end: 0.02,
            schedule,
            prediction,
            noise_skip: false,
            detail_skip: 0.0,
        }
    }

    fn paper_schedule() -> Diffusion {
        Diffusion::new(&config(PredictionTarget::Eps, BetaSchedule::Linear))
    }

    fn sample_tensors(d: &Device) -> (Vec<f32>, Tensor<3>, Tensor<3>) {
        let x0_values: Vec<f32> = (0..24).map(|i| (i as f32 * 0.37).sin() * 2.0).collect();
        let eps_values: Vec<f32> = (0..24).map(|i| (i as f32 * 1.3).cos()).collect();
        let x0 = t3(&x0_values, [3, 2, 4], d);
        let eps = t3(&eps_values, [3, 2, 4], d);
        (x0_values, x0, eps)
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
    fn cosine_schedule_follows_its_closed_form() {
        let s = Diffusion::new(&config(PredictionTarget::Eps, BetaSchedule::Cosine));
        let f = |t: f64| ((t / 1000.0 + 0.008) / 1.008 * std::f64::consts::FRAC_PI_2).cos().powi(2);
        // ᾱ_t (index t, i.e. after t + 1 steps) = f(t + 1) / f(0) wherever β is not clipped.
        for t in [0usize, 10, 250, 500, 900] {
            let want = f(t as f64 + 1.0) / f(0.0);
            assert!((s.alpha_bars()[t] - want).abs() < 1e-12, "t = {t}: {} vs {want}", s.alpha_bars()[t]);
        }
        assert!(s.betas().iter().all(|&b| b > 0.0 && b <= 0.999));
        assert_eq!(s.betas()[999], 0.999);
        // Half-way, the cosine schedule keeps far more signal than the linear one.
        assert!(s.alpha_bars()[499] > 0.45 && paper_schedule().alpha_bars()[499] < 0.1);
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
    fn x0_from_eps_inverts_the_forward_noising() {
        let s = paper_schedule();
        let d = plain();
        let (x0_values, x0, eps) = sample_tensors(&d);
        let t = [0, 500, 999];
        let x_t = s.q_sample(x0, eps.clone(), &t);
        let back = floats(s.x0_from_eps(x_t, eps, &t));
        // At t = 999 the inverse multiplies f32 rounding by 1/√ᾱ ≈ 157.
        assert_close(&back, &x0_values, 2e-4);
    }

    /// Every conversion against the closed forms, for each target: interpreting the exact target
    /// gives back the x0 and ε that made x_t.
    #[test]
    fn conversions_between_eps_x0_and_v_agree_with_the_closed_forms() {
        let d = plain();
        let (x0_values, x0, eps) = sample_tensors(&d);
        let eps_values = floats(eps.clone());
        let t = [3, 400, 900];
        for prediction in [PredictionTarget::Eps, PredictionTarget::X0, PredictionTarget::V] {
            let s = Diffusion::new(&config(prediction, BetaSchedule::Linear));
            let x_t = s.q_sample(x0.clone(), eps.clone(), &t);
            let target = s.target(x0.clone(), eps.clone(), &t);
            let (x0_hat, eps_hat) = s.interpret(x_t.clone(), target.clone(), &t);
            assert_close(&floats(x0_hat), &x0_values, 3e-3);
            assert_close(&floats(eps_hat), &eps_values, 3e-3);
            if prediction == PredictionTarget::V {
                // v by hand: √ᾱ ε − √(1 − ᾱ) x0, element by element.
                let v = floats(target);
                for (i, value) in v.iter().enumerate() {
                    let ab = s.alpha_bars()[t[i / 8]];
                    let want = ab.sqrt() as f32 * eps_values[i] - (1.0 - ab).sqrt() as f32 * x0_values[i];
                    assert!((value - want).abs() < 1e-5, "v[{i}] = {value}, want {want}");
                }
            }
        }
    }

    #[test]
    fn the_noise_skip_adds_the_linear_denoiser_to_eps_only() {
        let d = plain();
        let (_, x0, eps) = sample_tensors(&d);
        let t = [3, 400, 900];
        let mut cfg = config(PredictionTarget::Eps, BetaSchedule::Linear);
        cfg.noise_skip = true;
        let s = Diffusion::new(&cfg);
        let x_t = s.q_sample(x0, eps, &t);
        let raw = Tensor::<3>::zeros([3, 2, 4], &d);
        let skip = floats(s.predicted_target(&x_t, raw.clone(), &t));
        let x_t_values = floats(x_t.clone());
        for (i, value) in skip.iter().enumerate() {
            let want = (1.0 - s.alpha_bars()[t[i / 8]]).sqrt() as f32 * x_t_values[i];
            assert!((value - want).abs() < 1e-6);
        }
        cfg.prediction = PredictionTarget::X0;
        let s = Diffusion::new(&cfg);
        assert_close(&floats(s.predicted_target(&x_t, raw, &t)), &[0.0; 24], 0.0);
    }

    #[test]
    fn the_detail_skip_hands_x_t_to_x0_hat_where_the_noise_is_below_the_detail() {
        let d = plain();
        let (x0_values, x0, eps) = sample_tensors(&d);
        let mut cfg = config(PredictionTarget::X0, BetaSchedule::Linear);
        cfg.detail_skip = 0.05;
        let s = Diffusion::new(&cfg);
        let t = [0, 30, 900];
        let x_t = s.q_sample(x0.clone(), eps, &t);
        let raw = Tensor::<3>::zeros([3, 2, 4], &d);
        let out = floats(s.predicted_target(&x_t, raw, &t));
        let x_t_values = floats(x_t.clone());
        for (i, value) in out.iter().enumerate() {
            let ab = s.alpha_bars()[t[i / 8]];
            let lambda = 0.0025 * ab / (0.0025 * ab + 1.0 - ab);
            let want = (lambda / ab.sqrt()) as f32 * x_t_values[i];
            assert!((value - want).abs() < 1e-6, "{i}: {value} against {want}");
        }
        // At t = 0 (σ 0.01 against a detail of 0.05) x̂0 is nearly x_t / √ᾱ itself, at t = 900
        // nearly the network's.
        let lambda = |t: usize| {
            let ab = s.alpha_bars()[t];
            0.0025 * ab / (0.0025 * ab + 1.0 - ab)
        };
        assert!(lambda(0) > 0.96 && lambda(900) < 1e-3, "{} {}", lambda(0), lambda(900));
        // The exact x0 target still comes back exactly through the blend.
        let raw_for_x0 = (x0.clone()
            - x_t.clone() * s.coefficient(&t, |ab| 0.0025 * ab / (0.0025 * ab + 1.0 - ab) / ab.sqrt(), &d))
            / s.coefficient(&t, |ab| 1.0 - 0.0025 * ab / (0.0025 * ab + 1.0 - ab), &d);
        let (x0_hat, _) = s.interpret(x_t, raw_for_x0, &t);
        assert_close(&floats(x0_hat), &x0_values, 1e-4);
        // Off by default, and for ε the skip is not read.
        let plain_x0 = Diffusion::new(&config(PredictionTarget::X0, BetaSchedule::Linear));
        let zeros = Tensor::<3>::zeros([3, 2, 4], &d);
        let x_t = plain_x0.q_sample(x0.clone(), Tensor::<3>::zeros([3, 2, 4], &d), &t);
        assert_close(&floats(plain_x0.predicted_target(&x_t, zeros.clone(), &t)), &[0.0; 24], 0.0);
        let mut eps_cfg = config(PredictionTarget::Eps, BetaSchedule::Linear);
        eps_cfg.detail_skip = 0.05;
        assert_close(&floats(Diffusion::new(&eps_cfg).predicted_target(&x_t, zeros, &t)), &[0.0; 24], 0.0);
    }

    #[test]
    fn min_snr_weights_are_the_same_x0_weight_in_every_space() {
        let t = 700;
        for (prediction, factor) in [(PredictionTarget::Eps, 0), (PredictionTarget::X0, 1), (PredictionTarget::V, 2)] {
            let s = Diffusion::new(&config(prediction, BetaSchedule::Linear));
            let snr = s.snr(t);
            // ‖ε̂ − ε‖² = SNR ‖x̂0 − x0‖² and ‖v̂ − v‖² = (SNR + 1) ‖x̂0 − x0‖².
            let to_x0 = [snr, 1.0, snr + 1.0][factor];
            let x0_weight = s.min_snr_weight(t, 5.0) * to_x0;
            assert!((x0_weight - snr.min(5.0)).abs() < 1e-12, "{prediction:?}");
            assert!((s.min_snr_weight(0, 5.0) * [s.snr(0), 1.0, s.snr(0) + 1.0][factor] - 5.0).abs() < 1e-9);
        }
    }

    #[test]
    fn ddpm_step_from_x0_equals_paper_eq_3_in_eps() {
        let s = paper_schedule();
        let d = plain();
        let (_, x0, eps) = sample_tensors(&d);
        let t = 420;
        let x_t = s.q_sample(x0, eps.clone(), &[t; 3]);
        let x0_hat = s.x0_from_eps(x_t.clone(), eps.clone(), &[t; 3]);
        let zero = || Tensor::<3>::zeros([3, 2, 4], &d);
        let ours = floats(s.ddpm_step(x_t.clone(), x0_hat, t, zero));
        let (b, ab) = (s.betas()[t], s.alpha_bars()[t]);
        let eq3 = floats((x_t - eps * (b / (1.0 - ab).sqrt()) as f32) * (1.0 / (1.0 - b).sqrt()) as f32);
        assert_close(&ours, &eq3, 1e-5);
        assert_eq!(s.posterior_variance(0), 0.0);
        let beta_tilde = (1.0 - s.alpha_bars()[t - 1]) / (1.0 - ab) * b;
        assert!((s.posterior_variance(t) - beta_tilde).abs() < 1e-15 && beta_tilde < b);
    }

    #[test]
    fn ddim_with_eta_one_over_one_step_is_the_posterior_and_eta_zero_is_plain_ddim() {
        let s = paper_schedule();
        let d = plain();
        let (_, x0, eps) = sample_tensors(&d);
        let (t, z_values) = (420, (0..24).map(|i| (i as f32 * 0.91).cos()).collect::<Vec<_>>());
        let x_t = s.q_sample(x0.clone(), eps.clone(), &[t; 3]);
        let z = || t3(&z_values, [3, 2, 4], &d);
        // One-step jump, η = 1: μ̃_t(x_t, x0) + √β̃_t z, the posterior q(x_{t−1} | x_t, x0).
        let ours = floats(s.ddim_step_eta(x0.clone(), eps.clone(), t, Some(t - 1), 1.0, z));
        let want = floats(s.posterior_mean(x0.clone(), x_t.clone(), t) + z() * s.posterior_variance(t).sqrt() as f32);
        assert_close(&ours, &want, 1e-5);
        // η = 0 draws nothing and is the deterministic step, also over a long jump.
        let never = || -> Tensor<3> { panic!("η = 0 draws no noise") };
        let plain_ddim = floats(s.ddim_step(x0.clone(), eps.clone(), Some(100)));
        assert_close(&floats(s.ddim_step_eta(x0.clone(), eps.clone(), t, Some(100), 0.0, never)), &plain_ddim, 0.0);
        // η > 0 over a long jump adds noise of σ = η √((1 − ᾱ_n)/(1 − ᾱ_t)) √(1 − ᾱ_t/ᾱ_n).
        let (at, an) = (s.alpha_bars()[t], s.alpha_bars()[100]);
        let sigma = 0.5 * ((1.0 - an) / (1.0 - at) * (1.0 - at / an)).sqrt();
        let noisy = floats(s.ddim_step_eta(x0.clone(), eps.clone(), t, Some(100), 0.5, z));
        let mean = floats(x0 * an.sqrt() as f32 + eps * (1.0 - an - sigma * sigma).sqrt() as f32);
        let want: Vec<f32> = mean.iter().zip(&z_values).map(|(m, z)| m + z * sigma as f32).collect();
        assert_close(&noisy, &want, 1e-5);
    }

    #[test]
    fn ddim_step_there_and_back_is_the_identity_for_exact_predictions() {
        let s = paper_schedule();
        let d = plain();
        let (x0_values, x0, eps) = sample_tensors(&d);
        // Up from x0 to step 600 (the reverse step) is q_sample with the same ε ...
        let x600 = s.ddim_step(x0.clone(), eps.clone(), Some(600));
        assert_close(&floats(x600.clone()), &floats(s.q_sample(x0, eps.clone(), &[600; 3])), 1e-6);
        // ... and down again with the exact ε gives x0 back, at the end x̂0 itself.
        let (x0_hat, eps_hat) = s.interpret(x600, eps, &[600; 3]);
        assert_close(&floats(x0_hat.clone()), &x0_values, 1e-4);
        assert_eq!(floats(s.ddim_step(x0_hat.clone(), eps_hat, None)), floats(x0_hat));
    }
}
