//! Tests of the root diffused with the rotations (`NetworkConfig::diffuse_root`), on `tiny`.

use burn::prelude::*;
use burn::tensor::Distribution;

use crate::config::{ModelConfig, PredictionTarget};
use crate::step::{Batch, Trainer};
use crate::testutil::{assert_close, autodiff, floats, ints, rng_lock};
use crate::unet::{one_hot, Heads, Model};
use crate::SplitMix64;

const N_ROT: usize = 12;

/// `tiny` with a randomly initialised output layer, so that every output depends on the input.
fn tiny(diffuse_root: bool) -> ModelConfig {
    let mut config = ModelConfig::tiny(N_ROT, 3, 4);
    config.network.net.linear_output = false;
    config.network.diffuse_root = diffuse_root;
    config
}

fn normal(shape: [usize; 3], device: &Device) -> Tensor<3> {
    Tensor::random(shape, Distribution::Normal(0.0, 1.0), device)
}

#[test]
fn the_diffused_root_is_the_root_heads_prediction_at_every_step() {
    let _rng = rng_lock();
    let device = Device::flex();
    let config = tiny(true);
    assert_eq!(config.diffused_channels(), N_ROT + 4);
    let model = crate::seeded_module(&device, 2, || Model::new(&config, &device));
    let x = normal([2, N_ROT + 4, 16], &device);
    let weights = one_hot(ints(&[1, 4], &device), 5);
    let run = |heads| {
        model.forward_weighted(x.clone(), ints(&[5, 800], &device), ints(&[0, 2], &device), weights.clone(), heads)
    };
    let (full, bare) = (run(Heads::Predict), run(Heads::Skip));
    assert_eq!(full.pred.dims(), [2, N_ROT + 4, 16]);
    let root = floats(full.root.expect("a root"));
    assert_eq!(floats(full.pred.clone().narrow(1, N_ROT, 4)), root);
    // The sampler's inner steps skip the contact head but still need the root's prediction.
    assert!(bare.contacts.is_none());
    assert_eq!(floats(bare.pred), floats(full.pred));
    assert_eq!(floats(bare.root.expect("a diffused root even when the heads are skipped")), root);
}

#[test]
fn the_root_is_diffused_only_as_an_x0_prediction_of_the_full_model() {
    let refused = |config: ModelConfig| config.validate().expect_err("refused").to_string();
    let eps = tiny(true).with_prediction(PredictionTarget::Eps);
    assert!(refused(eps).contains("diffuse_root needs"));
    let ddpm = tiny(true).with_variant(crate::config::Variant::Ddpm);
    assert!(refused(ddpm).contains("diffuse_root needs"));
    assert!(tiny(true).validate().is_ok());
}

#[test]
fn configs_without_a_diffused_root_serialise_as_before() {
    assert!(!tiny(false).to_toml().contains("diffuse_root"));
    let text = tiny(true).to_toml();
    assert!(text.contains("diffuse_root = true"), "{text}");
    assert_eq!(ModelConfig::from_toml(&text).unwrap(), tiny(true));
}

/// A warm start from a model whose root was not diffused predicts what that model did, whatever
/// the noisy root beside the rotations.
#[test]
fn widening_the_input_keeps_every_prediction() {
    let _rng = rng_lock();
    let device = Device::flex();
    let plain = crate::seeded_module(&device, 7, || Model::new(&tiny(false), &device));
    let widened = plain.clone().with_diffused_root(4);
    let x = normal([2, N_ROT, 32], &device);
    let root = normal([2, 4, 32], &device);
    let (t, content, style) = (ints(&[3, 900], &device), ints(&[0, 1], &device), ints(&[2, 3], &device));
    let before = plain.forward(x.clone(), t.clone(), content.clone(), style.clone());
    let after = widened.forward(Tensor::cat(vec![x, root], 1), t, content, style);
    let expected = Tensor::cat(vec![before.pred, before.root.unwrap()], 1);
    assert_close(&floats(after.pred), &floats(expected), 1e-5);
    assert_close(&floats(after.contacts.unwrap()), &floats(before.contacts.unwrap()), 1e-5);
}

/// The denoising term covers the root channels: a step on a batch whose only difference is the
/// root moves the noise term, and every term of the full model is still computed.
#[test]
fn training_denoises_the_root_with_the_rotations() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny(true);
    let losses = |root_scale: f32| {
        let mut trainer = Trainer::new(&config, &device, 5);
        trainer.body = Some(crate::geometric::Body::chain(N_ROT));
        let (x0, root, contacts) = crate::seeded(&device, 9, || {
            let contacts = Tensor::<3>::random([4, 4, 32], Distribution::Bernoulli(0.5), &device);
            (normal([4, N_ROT, 32], &device), normal([4, 4, 32], &device), contacts)
        });
        let mut rng = SplitMix64::new(3);
        let batch = Batch::with_random_noise(
            &config,
            x0,
            root * root_scale,
            contacts,
            vec![0, 1, 2, 0],
            vec![0, 1, 2, 3],
            &mut rng,
        );
        assert_eq!(batch.eps.dims(), [4, N_ROT + 4, 32]);
        trainer.step(&batch, &mut SplitMix64::new(1))
    };
    let (a, b) = (losses(1.0), losses(3.0));
    for (name, v) in [("noise", a.noise), ("root", a.root), ("foot", a.foot), ("position", a.position)] {
        assert!(v > 0.0 && v.is_finite(), "{name} = {v}");
    }
    assert!(b.noise > a.noise * 1.05, "the root's scale reaches the denoising term: {} vs {}", a.noise, b.noise);
}
