//! The loss terms of paper eqs. 4–11.
//!
//! Every squared norm ‖·‖² of the paper is taken as the **mean over elements** (over batch,
//! channels and frames), as PyTorch's `MSELoss` does: the terms then keep the same scale whatever
//! the channel count or clip length, so the paper's weights (1, …, 0.01) mean the same thing on
//! any skeleton. Terms are built per sample (`[B]`: the mean over that sample's elements) and
//! then averaged over the batch, optionally with per-sample weights (the ᾱ_t option); with equal
//! weights this is exactly the element mean.

use burn::prelude::*;

use crate::config::PhysicalForm;

/// Per-sample mean of `(a − b)²`: `[B, C, T]` → `[B]`.
pub fn per_sample_mse(a: Tensor<3>, b: Tensor<3>) -> Tensor<1> {
    per_sample_mean((a - b).square())
}

/// Per-sample mean over channels and frames: `[B, C, T]` → `[B]`.
pub fn per_sample_mean(x: Tensor<3>) -> Tensor<1> {
    let b = x.dims()[0];
    x.reshape([b as i64, -1]).mean_dim(1).reshape([b])
}

/// Batch mean of per-sample terms, weighted by `weights` (normalised to sum to 1) when given.
pub fn batch_mean(per_sample: Tensor<1>, weights: Option<Tensor<1>>) -> Tensor<1> {
    match weights {
        None => per_sample.mean(),
        Some(w) => (per_sample * w.clone()).sum() / w.sum(),
    }
}

/// First temporal difference `x[t] − x[t−1]`: `[B, C, T]` → `[B, C, T−1]`.
pub fn velocity(x: Tensor<3>) -> Tensor<3> {
    let t = x.dims()[2];
    x.clone().narrow(2, 1, t - 1) - x.narrow(2, 0, t - 1)
}

/// Second temporal difference `x[t] − 2x[t−1] + x[t−2]`: `[B, C, T]` → `[B, C, T−2]`.
pub fn acceleration(x: Tensor<3>) -> Tensor<3> {
    velocity(velocity(x))
}

/// L_vel per sample (eq. 9) on the predicted clean rotations `x0_hat`. `Literal` penalises
/// x̂0's velocity; `Matched` its difference from the data's velocity.
pub fn velocity_loss(x0_hat: Tensor<3>, x0: Tensor<3>, form: PhysicalForm) -> Tensor<1> {
    match form {
        PhysicalForm::Literal => per_sample_mean(velocity(x0_hat).square()),
        PhysicalForm::Matched => per_sample_mse(velocity(x0_hat), velocity(x0)),
    }
}

/// L_acc per sample (eq. 10), in the same two forms as [`velocity_loss`].
pub fn acceleration_loss(x0_hat: Tensor<3>, x0: Tensor<3>, form: PhysicalForm) -> Tensor<1> {
    match form {
        PhysicalForm::Literal => per_sample_mean(acceleration(x0_hat).square()),
        PhysicalForm::Matched => per_sample_mse(acceleration(x0_hat), acceleration(x0)),
    }
}

/// LSGAN discriminator loss: mean (D(real) − 1)² + mean D(fake)². The caller passes the score of
/// a *detached* fake so this loss reaches only D.
pub fn discriminator_loss(real_score: Tensor<3>, fake_score: Tensor<3>) -> Tensor<1> {
    (real_score - 1.0).square().mean() + fake_score.square().mean()
}

/// The generator's LSGAN term per sample: mean over the score map of (D(fake) − 1)².
pub fn generator_adv_loss(fake_score: Tensor<3>) -> Tensor<1> {
    per_sample_mean((fake_score - 1.0).square())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, floats, plain, t3};

    #[test]
    fn mse_is_an_element_mean_per_sample() {
        let d = plain();
        let a = t3(&[1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0, 0.0], [2, 2, 2], &d);
        let b = t3(&[0.0; 8], [2, 2, 2], &d);
        // Sample 0: (1 + 4 + 9 + 16) / 4 = 7.5; sample 1: 0.
        assert_close(&floats(per_sample_mse(a.clone(), b.clone())), &[7.5, 0.0], 1e-6);
        assert_close(&floats(batch_mean(per_sample_mse(a, b), None)), &[3.75], 1e-6);
    }

    #[test]
    fn weighted_batch_mean() {
        let d = plain();
        let per = Tensor::<1>::from_floats([1.0, 3.0], &d);
        let w = Tensor::<1>::from_floats([1.0, 3.0], &d);
        // (1·1 + 3·3) / (1 + 3) = 2.5.
        assert_close(&floats(batch_mean(per, Some(w))), &[2.5], 1e-6);
    }

    #[test]
    fn physical_terms_literal_and_matched() {
        let d = plain();
        // One sample, one channel: x̂0 = [0, 1, 3], x0 = [0, 1, 2].
        let x0_hat = t3(&[0.0, 1.0, 3.0], [1, 1, 3], &d);
        let x0 = t3(&[0.0, 1.0, 2.0], [1, 1, 3], &d);
        assert_close(&floats(velocity(x0_hat.clone())), &[1.0, 2.0], 0.0);
        assert_close(&floats(acceleration(x0_hat.clone())), &[1.0], 0.0);
        let lit = PhysicalForm::Literal;
        let mat = PhysicalForm::Matched;
        // Literal: (1² + 2²) / 2 = 2.5 and 1² = 1.
        assert_close(&floats(velocity_loss(x0_hat.clone(), x0.clone(), lit)), &[2.5], 1e-6);
        assert_close(&floats(acceleration_loss(x0_hat.clone(), x0.clone(), lit)), &[1.0], 1e-6);
        // Matched: velocities differ by [0, 1] → 0.5; accelerations by [1 − 0] → 1.
        assert_close(&floats(velocity_loss(x0_hat.clone(), x0.clone(), mat)), &[0.5], 1e-6);
        assert_close(&floats(acceleration_loss(x0_hat, x0, mat)), &[1.0], 1e-6);
    }

    #[test]
    fn lsgan_terms() {
        let d = plain();
        let real = t3(&[1.0, 0.0], [1, 1, 2], &d);
        let fake = t3(&[0.5, 0.5, 1.0, 3.0], [2, 1, 2], &d);
        // Real: ((1−1)² + (0−1)²)/2 = 0.5; fake: (0.25 + 0.25 + 1 + 9)/4 = 2.625.
        assert_close(&floats(discriminator_loss(real, fake.clone())), &[3.125], 1e-6);
        // Generator per sample: (0.25 + 0.25)/2 = 0.25 and (0 + 4)/2 = 2.
        assert_close(&floats(generator_adv_loss(fake)), &[0.25, 2.0], 1e-6);
    }
}
