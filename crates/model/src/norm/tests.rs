//! The kernels against burn's own ops, and the fast exponential against the library's.

use super::exp::{exp, exp_fused, sigmoid};
use super::*;
use burn::nn::GroupNormConfig;
use burn::tensor::Distribution;

fn max_abs_diff(a: Tensor<3>, b: Tensor<3>) -> f32 {
    (a - b).abs().max().into_scalar::<f32>()
}

/// Values and every gradient of the fused op against burn's GroupNorm and element-wise ops,
/// with and without modulation and SiLU.
#[test]
fn the_fast_exponential_is_exact_to_float_precision() {
    let mut worst = 0.0f64;
    for i in -8700..=8800 {
        let x = i as f32 / 100.0;
        let (ours, exact) = (exp(x) as f64, (x as f64).exp());
        worst = worst.max((ours - exact).abs() / exact);
    }
    assert!(worst < 3e-7, "largest relative error {worst}");
    assert_eq!(exp(-200.0), exp(-87.0));
    let fused = (-8700..=8800)
        .map(|i| i as f32 / 100.0)
        .map(|x| ((exp_fused(x) as f64) - (x as f64).exp()).abs() / (x as f64).exp())
        .fold(0.0, f64::max);
    assert!(fused < 3e-7, "fused form: largest relative error {fused}");
    assert!(sigmoid(-200.0) < 1e-37 && sigmoid(200.0) == 1.0 && sigmoid(0.0) == 0.5);
}

#[test]
fn values_and_gradients_equal_burns_ops() {
    let device = Device::flex().autodiff();
    for (batch, channels, frames, groups, modulated, act) in [
        (3, 8, 5, 4, true, Activation::Silu),
        (2, 16, 32, 16, false, Activation::Silu),
        (4, 6, 7, 2, false, Activation::Identity),
        (1, 12, 16, 3, true, Activation::Identity),
    ] {
        let mut norm = GroupNormConfig::new(groups, channels).init(&device);
        let gamma = Tensor::<1>::random([channels], Distribution::Normal(1.0, 0.3), &device);
        let beta = Tensor::<1>::random([channels], Distribution::Normal(0.0, 0.3), &device);
        norm.gamma = Some(burn::module::Param::from_tensor(gamma));
        norm.beta = Some(burn::module::Param::from_tensor(beta));
        let x = Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.5, 2.0), &device).require_grad();
        let scale = Tensor::<2>::random([batch, channels], Distribution::Normal(0.0, 0.5), &device).require_grad();
        let shift = Tensor::<2>::random([batch, channels], Distribution::Normal(0.0, 0.5), &device).require_grad();
        let weights = Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.0, 1.0), &device);
        let run = |path| {
            let modulation = modulated.then(|| (scale.clone(), shift.clone()));
            let y = group_norm_act_on(&norm, x.clone(), modulation, act, path);
            let grads = (y.clone() * weights.clone()).sum().backward();
            let gamma = norm.gamma.as_ref().unwrap().val().grad(&grads).unwrap();
            let beta = norm.beta.as_ref().unwrap().val().grad(&grads).unwrap();
            let mut all = vec![y.detach(), x.grad(&grads).unwrap(), gamma.unsqueeze::<3>(), beta.unsqueeze::<3>()];
            if modulated {
                all.push(scale.grad(&grads).unwrap().unsqueeze::<3>());
                all.push(shift.grad(&grads).unwrap().unsqueeze::<3>());
            }
            all
        };
        let (fused, reference) = (run(NormPath::Fused), run(NormPath::Burn));
        for (i, (f, r)) in fused.into_iter().zip(reference).enumerate() {
            let scale_of = r.clone().abs().max().into_scalar::<f32>().max(1.0);
            let diff = max_abs_diff(f, r);
            assert!(diff <= 1e-4 * scale_of, "case {batch}x{channels}x{frames}/{groups}, output {i}: {diff}");
        }
    }
}

/// Without autodiff the fused op is the forward kernel alone.
#[test]
fn inference_runs_the_forward_kernel() {
    let device = Device::flex();
    let norm = GroupNormConfig::new(2, 4).init(&device);
    let x = Tensor::<3>::random([2, 4, 6], Distribution::Normal(0.0, 1.0), &device);
    let fused = group_norm_act_on(&norm, x.clone(), None, Activation::Silu, NormPath::Fused);
    let reference = group_norm_act_on(&norm, x, None, Activation::Silu, NormPath::Burn);
    assert!(max_abs_diff(fused, reference) < 1e-5);
}
