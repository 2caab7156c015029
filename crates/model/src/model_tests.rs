//! Tests of the network, the training step and model files, on the `tiny` preset.

use std::collections::HashMap;

use burn::module::{ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;
use burn::tensor::Distribution;

use crate::config::{ModelConfig, Variant};
use crate::discriminator::Discriminator;
use crate::io::{load_model, load_module, read_header, save_model, with_path_ids, FORMAT_VERSION};
use crate::step::{drop_conditions, Batch, StepLosses, Trainer};
use crate::testutil::{assert_close, autodiff, floats, ints, params, rng_lock, values};
use crate::unet::{one_hot, Heads, Model};
use crate::SplitMix64;

const N_ROT: usize = 12;
const N_CONTENTS: usize = 3;
const N_STYLES: usize = 4;

fn tiny() -> ModelConfig {
    ModelConfig::tiny(N_ROT, N_CONTENTS, N_STYLES)
}

/// A trainer with the stand-in skeleton that the geometric terms need.
fn new_trainer(config: &ModelConfig, device: &Device, seed: u64) -> Trainer {
    let mut trainer = Trainer::new(config, device, seed);
    trainer.body = Some(crate::geometric::Body::chain(config.network.n_rot));
    trainer
}

/// `tiny` with a randomly initialised output layer: the presets' zero-initialised one predicts
/// the same 0 for any input and label until trained.
fn random_output() -> ModelConfig {
    let mut config = tiny();
    config.network.net.linear_output = false;
    config
}

fn seeded_model(config: &ModelConfig, seed: u64, device: &Device) -> Model {
    crate::seeded_module(device, seed, || Model::new(config, device))
}

/// A reproducible synthetic batch of `b` windows of `frames` frames.
fn batch(config: &ModelConfig, b: usize, frames: usize, seed: u64, device: &Device) -> Batch {
    let normal = |c: usize| Tensor::<3>::random([b, c, frames], Distribution::Normal(0.0, 1.0), device);
    let (x, root, contacts) = crate::seeded(device, seed, || {
        let contacts = Tensor::<3>::random([b, config.network.n_contact, frames], Distribution::Bernoulli(0.5), device);
        (normal(config.network.n_rot), normal(config.network.n_root), contacts)
    });
    let mut rng = SplitMix64::new(seed);
    let content = (0..b).map(|_| rng.below(config.network.n_contents)).collect();
    let style = (0..b).map(|_| rng.below(config.network.n_styles)).collect();
    Batch::with_random_noise(config, x, root, contacts, content, style, &mut rng)
}

#[test]
fn parameter_counts_per_preset() {
    let _rng = rng_lock();
    // Bandai-Namco sizes: 21 joints × 6 = 126 rotation channels, 10 contents, 17 styles.
    let device = autodiff();
    let count = |name: &str| {
        let config = ModelConfig::preset(name, 126, 10, 17).unwrap();
        (Model::new(&config, &device).num_params(), Discriminator::new(&config, &device).num_params())
    };
    let (tiny, tiny_d) = count("tiny");
    let (cpu, cpu_d) = count("cpu");
    let (paper, paper_d) = count("paper");
    assert!(tiny + tiny_d < 100_000, "tiny: {tiny} + {tiny_d}");
    assert!((3_000_000..4_500_000).contains(&cpu), "cpu: {cpu}");
    assert!((18_000_000..24_000_000).contains(&paper), "paper: {paper}");
    // Exact counts, so that an accidental change of the architecture shows.
    assert_eq!((tiny, tiny_d), (40_182, 14_417));
    assert_eq!((cpu, cpu_d), (3_646_982, 149_825));
    assert_eq!((paper, paper_d), (21_436_934, 545_409));
}

#[test]
fn every_preset_and_variant_runs_forward() {
    let _rng = rng_lock();
    let device = Device::flex();
    for name in ["cpu", "paper"] {
        for variant in [Variant::Full, Variant::Ddpm, Variant::Findlay] {
            let config = ModelConfig::preset(name, 126, 10, 17).unwrap().with_variant(variant);
            let model = Model::new(&config, &device);
            let x = Tensor::<3>::zeros([1, config.diffused_channels(), 32], &device);
            let out = model.forward(x, ints(&[999], &device), ints(&[10], &device), ints(&[17], &device));
            assert_eq!(out.pred.dims(), [1, config.diffused_channels(), 32], "{name} {variant:?}");
            assert_eq!(out.root.is_some(), variant == Variant::Full);
            if config.training.terms.disc {
                let d = Discriminator::new(&config, &device);
                assert_eq!(d.forward(Tensor::zeros([1, 134, 32], &device)).dims(), [1, 1, 8]);
            }
        }
    }
}

#[test]
fn output_shapes_at_training_and_longer_lengths() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let model = seeded_model(&config, 1, &device);
    for frames in [32, 64, 8] {
        let x = Tensor::<3>::random([3, N_ROT, frames], Distribution::Normal(0.0, 1.0), &device);
        let out = model.forward(x, ints(&[0, 500, 999], &device), ints(&[0, 1, 3], &device), ints(&[4, 0, 2], &device));
        assert_eq!(out.pred.dims(), [3, N_ROT, frames]);
        assert_eq!(out.root.unwrap().dims(), [3, 4, frames]);
        let contacts = out.contacts.unwrap();
        assert_eq!(contacts.dims(), [3, 4, frames]);
        assert!(floats(contacts).iter().all(|&p| p > 0.0 && p < 1.0));
    }
    let disc = Discriminator::new(&config, &device);
    let scores = disc.forward(Tensor::zeros([2, config.disc_channels(), 32], &device));
    assert_eq!(scores.dims(), [2, 1, 8]);
}

#[test]
fn baselines_diffuse_root_and_contacts_and_have_no_heads() {
    let _rng = rng_lock();
    let device = autodiff();
    for variant in [Variant::Ddpm, Variant::Findlay] {
        let config = tiny().with_variant(variant);
        let model = seeded_model(&config, 1, &device);
        let x = Tensor::<3>::zeros([2, N_ROT + 8, 32], &device);
        let out = model.forward(x, ints(&[3, 4], &device), ints(&[0, 1], &device), ints(&[2, 3], &device));
        assert_eq!(out.pred.dims(), [2, N_ROT + 8, 32]);
        assert!(out.root.is_none() && out.contacts.is_none());
    }
    let full = Model::new(&tiny(), &device).num_params();
    let ddpm = Model::new(&tiny().with_variant(Variant::Ddpm), &device).num_params();
    let findlay = Model::new(&tiny().with_variant(Variant::Findlay), &device).num_params();
    assert!(findlay < ddpm && ddpm < full, "{findlay} {ddpm} {full}");
}

#[test]
#[should_panic(expected = "not a multiple of 2")]
fn refuses_lengths_the_u_net_cannot_halve() {
    let _rng = rng_lock();
    let device = autodiff();
    let model = seeded_model(&tiny(), 1, &device);
    let x = Tensor::<3>::zeros([1, N_ROT, 31], &device);
    model.forward(x, ints(&[0], &device), ints(&[0], &device), ints(&[0], &device));
}

#[test]
fn one_hot_style_weights_equal_the_index_and_blends_differ() {
    let _rng = rng_lock();
    let device = autodiff();
    let model = seeded_model(&random_output(), 2, &device);
    let x = Tensor::<3>::random([2, N_ROT, 16], Distribution::Normal(0.0, 1.0), &device);
    let t = ints(&[10, 700], &device);
    let content = ints(&[1, 2], &device);
    let by_index = model.forward(x.clone(), t.clone(), content.clone(), ints(&[3, 4], &device));
    let weights = one_hot(ints(&[3, 4], &device), N_STYLES + 1);
    let by_weights = model.forward_with_style_weights(x.clone(), t.clone(), content.clone(), weights);
    assert_close(&floats(by_index.pred.clone()), &floats(by_weights.pred), 1e-5);
    assert_close(&floats(by_index.root.unwrap()), &floats(by_weights.root.unwrap()), 1e-5);
    let blend = Tensor::<2>::from_floats([[0.0, 0.5, 0.0, 0.5, 0.0], [0.0, 0.5, 0.0, 0.5, 0.0]], &device);
    let mixed = model.forward_with_style_weights(x, t, content, blend);
    let diff: f32 = floats(mixed.pred).iter().zip(floats(by_index.pred)).map(|(a, b)| (a - b).abs()).sum();
    assert!(diff > 1e-3);
}

#[test]
fn skipping_the_heads_leaves_the_prediction_unchanged() {
    let _rng = rng_lock();
    let device = Device::flex();
    let model = seeded_model(&random_output(), 3, &device);
    let x = Tensor::<3>::random([2, N_ROT, 16], Distribution::Normal(0.0, 1.0), &device);
    let (t, content) = (ints(&[10, 700], &device), ints(&[1, 2], &device));
    let weights = one_hot(ints(&[3, 4], &device), N_STYLES + 1);
    let full = model.forward_weighted(x.clone(), t.clone(), content.clone(), weights.clone(), Heads::Predict);
    let bare = model.forward_weighted(x, t, content, weights, Heads::Skip);
    assert!(full.root.is_some() && full.contacts.is_some());
    assert!(bare.root.is_none() && bare.contacts.is_none());
    assert_eq!(floats(full.pred), floats(bare.pred));
}

/// The network sees (x_t, t, labels) only: the same weights give the same output whatever the
/// diffusion makes of it.
#[test]
fn the_network_output_does_not_depend_on_the_diffusion() {
    let _rng = rng_lock();
    let device = autodiff();
    let x0_model = tiny();
    let eps_model = tiny().with_prediction(crate::config::PredictionTarget::Eps);
    let (a, b) = (seeded_model(&x0_model, 9, &device), seeded_model(&eps_model, 9, &device));
    let x = Tensor::<3>::random([2, N_ROT, 32], Distribution::Normal(0.0, 1.0), &device);
    let labels = |v: &[i64]| ints(v, &device);
    let out = |m: &Model| floats(m.forward(x.clone(), labels(&[3, 900]), labels(&[0, 1]), labels(&[2, 3])).pred);
    assert_eq!(out(&a), out(&b));
}

/// The zero-initialised linear output predicts exactly 0 (the data mean, for x0) before training.
#[test]
fn the_linear_output_starts_at_zero() {
    let _rng = rng_lock();
    let device = autodiff();
    let model = seeded_model(&tiny(), 4, &device);
    let x = Tensor::<3>::random([2, N_ROT, 32], Distribution::Normal(0.0, 1.0), &device);
    let out = model.forward(x, ints(&[3, 900], &device), ints(&[0, 1], &device), ints(&[2, 3], &device));
    assert!(floats(out.pred).iter().all(|&v| v == 0.0));
}

#[test]
fn seeded_init_is_deterministic() {
    let _rng = rng_lock();
    let device = autodiff();
    let a = new_trainer(&tiny(), &device, 7);
    let b = new_trainer(&tiny(), &device, 7);
    let c = new_trainer(&tiny(), &device, 8);
    assert!(values(&a.model) == values(&b.model), "same seed, different model init");
    let disc = |t: &Trainer| values(t.disc.as_ref().unwrap());
    assert!(disc(&a) == disc(&b), "same seed, different discriminator init");
    assert!(values(&a.model) != values(&c.model), "different seeds, same init");
    assert!(disc(&a) != disc(&c));
}

#[test]
fn the_disc_step_leaves_the_generator_unchanged_and_vice_versa() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let mut trainer = new_trainer(&config, &device, 3);
    let batch = batch(&config, 4, 32, 11, &device);
    let prediction = trainer.predict(&batch, &batch.content, &batch.style);
    let model_before = params(&trainer.model);
    let disc_before = params(trainer.disc.as_ref().unwrap());

    let d_loss = trainer.disc_step(&prediction, &batch);
    assert!(d_loss > 0.0);
    assert!(params(&trainer.model) == model_before, "the D step moved the generator");
    let disc_after = params(trainer.disc.as_ref().unwrap());
    assert!(disc_after != disc_before, "the D step did not move D");

    let losses = trainer.generator_step(prediction, &batch);
    assert!(losses.adv > 0.0);
    assert!(params(trainer.disc.as_ref().unwrap()) == disc_after, "the G step moved D");
    assert!(params(&trainer.model) != model_before, "the G step did not move the generator");
    // The frozen copy of D used for L_adv left D trainable: the next D step moves it again.
    let prediction = trainer.predict(&batch, &batch.content, &batch.style);
    trainer.disc_step(&prediction, &batch);
    assert!(params(trainer.disc.as_ref().unwrap()) != disc_after, "D stopped learning");
    // The EMA took its first (d = 0.1) step towards the new weights.
    assert_eq!(trainer.ema.updates(), 1);
    assert!(params(trainer.ema.module()) != model_before);
}

#[test]
fn the_disc_loss_sends_no_gradient_to_the_generator() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let trainer = new_trainer(&config, &device, 3);
    let batch = batch(&config, 2, 32, 1, &device);
    let prediction = trainer.predict(&batch, &batch.content, &batch.style);
    let disc = trainer.disc.as_ref().unwrap();
    let real = Tensor::cat(vec![batch.x0.clone(), batch.root.clone(), batch.contacts.clone()], 1);
    let loss = crate::losses::discriminator_loss(disc.forward(real), disc.forward(prediction.fake.detach()));
    let grads = loss.backward();

    struct Count<'a>(&'a burn::tensor::Gradients, usize, usize);
    impl ModuleVisitor for Count<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            match param.val().grad(self.0) {
                Some(_) => self.1 += 1,
                None => self.2 += 1,
            }
        }
    }
    let mut generator = Count(&grads, 0, 0);
    trainer.model.visit(&mut generator);
    assert_eq!(generator.1, 0, "generator parameters got gradients from the D loss");
    let mut critic = Count(&grads, 0, 0);
    disc.visit(&mut critic);
    assert_eq!(critic.2, 0, "some discriminator parameters got no gradient");
}

#[test]
#[should_panic(expected = "batch: eps is [4, 12, 32], expected [4, 20, 32]")]
fn batches_that_do_not_fit_the_config_are_refused() {
    let _rng = rng_lock();
    let device = autodiff();
    let full = tiny();
    let ddpm = tiny().with_variant(Variant::Ddpm);
    let trainer = new_trainer(&ddpm, &device, 1);
    // ε drawn for the full model's 12 diffused channels, not the baseline's 20.
    let b = batch(&full, 4, 32, 1, &device);
    trainer.predict(&b, &b.content, &b.style);
}

fn losses_with(config: &ModelConfig) -> StepLosses {
    let device = autodiff();
    let mut trainer = new_trainer(config, &device, 5);
    let batch = batch(config, 4, 32, 9, &device);
    trainer.step(&batch, &mut SplitMix64::new(1))
}

fn assert_total(l: &StepLosses, config: &ModelConfig) {
    let w = &config.training.weights;
    let sum = w.noise as f32 * l.noise
        + w.foot as f32 * l.foot
        + w.root as f32 * l.root
        + w.vel as f32 * l.vel
        + w.acc as f32 * l.acc
        + w.adv as f32 * l.adv
        + w.position as f32 * l.position
        + w.joint_velocity as f32 * l.joint_velocity
        + w.foot_velocity as f32 * l.foot_velocity
        + w.joint_acceleration as f32 * l.joint_acceleration
        + w.planted_feet as f32 * l.planted_feet
        + w.joint_dynamics as f32 * l.joint_dynamics;
    assert!((sum - l.total).abs() <= 1e-4 * sum.abs().max(1.0), "{l:?}");
}

#[test]
fn full_model_computes_every_term() {
    let _rng = rng_lock();
    let mut config = tiny();
    // Off in the presets: switched on here so that the total is checked to carry it.
    config.training.weights.joint_acceleration = 50.0;
    config.training.weights.planted_feet = 2.0;
    config.training.weights.joint_dynamics = 0.5;
    let l = losses_with(&config);
    for (name, v) in [
        ("noise", l.noise),
        ("foot", l.foot),
        ("root", l.root),
        ("vel", l.vel),
        ("acc", l.acc),
        ("adv", l.adv),
        ("disc", l.disc),
        ("position", l.position),
        ("joint_velocity", l.joint_velocity),
        ("foot_velocity", l.foot_velocity),
        ("joint_acceleration", l.joint_acceleration),
        ("planted_feet", l.planted_feet),
        ("joint_dynamics", l.joint_dynamics),
    ] {
        assert!(v > 0.0 && v.is_finite(), "{name} = {v}");
    }
    assert_total(&l, &config);
}

#[test]
fn ablation_switches_zero_their_terms() {
    let _rng = rng_lock();
    let mut config = tiny();
    config.training.terms.foot = false;
    let l = losses_with(&config);
    assert!(l.foot == 0.0 && l.root > 0.0 && l.vel > 0.0 && l.adv > 0.0, "{l:?}");
    assert_total(&l, &config);

    let mut config = tiny();
    config.training.terms.root = false;
    let l = losses_with(&config);
    assert!(l.root == 0.0 && l.foot > 0.0, "{l:?}");
    assert_total(&l, &config);

    let mut config = tiny();
    config.training.terms.physical = false;
    let l = losses_with(&config);
    assert!(l.vel == 0.0 && l.acc == 0.0 && l.foot > 0.0 && l.adv > 0.0, "{l:?}");
    assert_total(&l, &config);

    let mut config = tiny();
    config.training.terms.geometric = false;
    let l = losses_with(&config);
    assert!(
        l.position == 0.0
            && l.joint_velocity == 0.0
            && l.foot_velocity == 0.0
            && l.joint_acceleration == 0.0
            && l.planted_feet == 0.0
            && l.joint_dynamics == 0.0
            && l.vel > 0.0,
        "{l:?}"
    );
    assert_total(&l, &config);

    let mut config = tiny();
    config.training.terms.disc = false;
    let device = autodiff();
    assert!(new_trainer(&config, &device, 1).disc.is_none());
    let l = losses_with(&config);
    assert!(l.adv == 0.0 && l.disc == 0.0 && l.vel > 0.0, "{l:?}");
    assert_total(&l, &config);
}

#[test]
fn baselines_train_their_own_terms_only() {
    let _rng = rng_lock();
    let config = tiny().with_variant(Variant::Ddpm);
    let l = losses_with(&config);
    assert!(l.noise > 0.0);
    assert_eq!(StepLosses { noise: l.noise, total: l.total, ..Default::default() }, l);
    assert!((l.total - l.noise).abs() < 1e-6);

    let config = tiny().with_variant(Variant::Findlay);
    let l = losses_with(&config);
    assert!(l.noise > 0.0 && l.adv > 0.0 && l.disc > 0.0, "{l:?}");
    assert!(l.foot == 0.0 && l.root == 0.0 && l.vel == 0.0 && l.acc == 0.0 && l.position == 0.0, "{l:?}");
    assert_total(&l, &config);
}

/// Min-SNR-γ on x0: the denoising term is Σ w_b L_b / Σ w_b with w_b = min(SNR_t, γ); uniform
/// gives the plain mean. Checked against the per-sample x0 errors of the same forward pass.
#[test]
fn the_denoising_weighting_is_the_normalised_min_snr_mean() {
    let _rng = rng_lock();
    let device = autodiff();
    let mut config = tiny();
    config.training.terms =
        crate::config::Terms { foot: false, root: false, physical: false, disc: false, geometric: false };
    let trainer = new_trainer(&config, &device, 5);
    let mut b = batch(&config, 4, 32, 9, &device);
    b.t = vec![0, 100, 500, 999];
    let p = trainer.predict(&b, &b.content, &b.style);
    let per = floats(crate::losses::per_sample_mse(p.target_hat.clone(), p.target.clone()));
    let w: Vec<f32> = b.t.iter().map(|&t| trainer.diffusion.snr(t).min(5.0) as f32).collect();
    let want = per.iter().zip(&w).map(|(l, w)| l * w).sum::<f32>() / w.iter().sum::<f32>();
    let mut trainer = trainer;
    let l = trainer.generator_step(p, &b);
    assert!((l.noise - want).abs() < 1e-5 * want.max(1.0), "{} vs {want}", l.noise);
    assert!((w[0] - 5.0).abs() < 1e-6 && w[3] < 1e-3);
}

#[test]
fn alpha_bar_weighting_changes_only_the_weighted_terms() {
    let _rng = rng_lock();
    // Under ε-prediction x̂0's error grows with t (×1/√ᾱ_t), so the ᾱ_t weighting lowers the
    // physical terms; under x0-prediction it need not.
    let eps = tiny().with_prediction(crate::config::PredictionTarget::Eps);
    let mut plain = eps.clone();
    plain.training.train.alpha_bar_weighting = false;
    let mut weighted = eps;
    weighted.training.train.alpha_bar_weighting = true;
    let a = losses_with(&plain);
    let b = losses_with(&weighted);
    assert_eq!((a.noise, a.foot, a.root, a.disc), (b.noise, b.foot, b.root, b.disc));
    assert!(b.vel < a.vel && b.acc < a.acc, "{a:?} {b:?}");
}

#[test]
fn the_fk_root_changes_only_the_geometric_terms() {
    let _rng = rng_lock();
    // The root head's r̂ of an untrained net is not the data's root, so the joints' height and
    // the feet's path differ between the two choices; no other term reads the choice.
    let mut predicted = random_output();
    predicted.training.weights.planted_feet = 2.0;
    let mut data = predicted.clone();
    data.training.fk_root = crate::config::FkRoot::Data;
    let (a, b) = (losses_with(&predicted), losses_with(&data));
    let same = |l: &StepLosses| (l.noise, l.foot, l.root, l.vel, l.acc);
    assert_eq!(same(&a), same(&b));
    let geometric = |l: &StepLosses| {
        [l.position, l.joint_velocity, l.foot_velocity, l.joint_acceleration, l.planted_feet, l.joint_dynamics]
    };
    assert!(geometric(&a).iter().zip(geometric(&b)).all(|(x, y)| *x != y), "{a:?} {b:?}");
    assert_total(&b, &data);
    // The stance root mixes the two: the data's planar path, the head's turn and height. The
    // joints' positions read only the height, so they are the head's; the feet's path is neither.
    let mut stance = predicted.clone();
    stance.training.fk_root = crate::config::FkRoot::Stance;
    let c = losses_with(&stance);
    assert_eq!(same(&a), same(&c));
    let positional = |l: &StepLosses| [l.position, l.joint_velocity, l.joint_acceleration, l.joint_dynamics];
    let feet = |l: &StepLosses| [l.foot_velocity, l.planted_feet];
    assert_eq!(positional(&a), positional(&c));
    assert!(positional(&b).iter().zip(positional(&c)).all(|(x, y)| *x != y), "{b:?} {c:?}");
    for other in [&a, &b] {
        assert!(feet(other).iter().zip(feet(&c)).all(|(x, y)| *x != y), "{other:?} {c:?}");
    }
    assert_total(&c, &stance);
}

#[test]
fn condition_dropout_rate() {
    let _rng = rng_lock();
    let config = tiny();
    let labels = vec![1usize; 20_000];
    let branches = |config: &ModelConfig| {
        let (c, s) = drop_conditions(config, &labels, &labels, &mut SplitMix64::new(3));
        assert!(c.iter().all(|&x| x == 1 || x == N_CONTENTS));
        let count = |cn: bool, sn: bool| {
            c.iter().zip(&s).filter(|(&a, &b)| (a == N_CONTENTS) == cn && (b == N_STYLES) == sn).count()
        };
        // (none, none), (content, none), (none, style), per 20 000.
        [count(true, true), count(false, true), count(true, false)]
    };
    // Independent drops at 0.1 only: 1 % unconditional, 9 % each one-sided.
    let mut independent = config.clone();
    independent.training.train.both_dropout = 0.0;
    let [both, content_only, style_only] = branches(&independent);
    assert!((120..280).contains(&both) && (1_600..2_000).contains(&content_only), "{both} {content_only}");
    assert!((1_600..2_000).contains(&style_only), "{style_only}");
    // The presets also drop both together at 0.1: 10.9 %, 8.1 %, 8.1 %.
    assert_eq!(config.training.train.both_dropout, 0.1);
    let [both, content_only, style_only] = branches(&config);
    assert!((1_980..2_380).contains(&both), "{both}");
    assert!(
        (1_420..1_820).contains(&content_only) && (1_420..1_820).contains(&style_only),
        "{content_only} {style_only}"
    );
    let mut off = config.clone();
    (off.training.train.cond_dropout, off.training.train.both_dropout) = (0.0, 0.0);
    let (c, _) = drop_conditions(&off, &labels, &labels, &mut SplitMix64::new(3));
    assert_eq!(c, labels);
}

#[test]
fn training_reduces_the_loss_on_a_fixed_batch() {
    let _rng = rng_lock();
    let device = autodiff();
    let mut config = tiny();
    config.training.train.lr = 2e-3;
    config.training.terms.disc = false;
    let mut trainer = new_trainer(&config, &device, 4);
    let mut fixed = batch(&config, 8, 32, 2, &device);
    fixed.t = vec![5, 50, 100, 150, 200, 250, 300, 350];
    let mut rng = SplitMix64::new(0);
    let first = trainer.step(&fixed, &mut rng);
    let mut last = first;
    for _ in 0..80 {
        last = trainer.step(&fixed, &mut rng);
    }
    assert!(last.noise < 0.7 * first.noise, "{first:?} → {last:?}");
    assert!(last.foot < first.foot && last.root < first.root, "{first:?} → {last:?}");
}

/// A scalar function of every output, with fixed random weights, for the gradient check.
fn probe_loss(model: &Model, x: Tensor<3>, probe: &[Tensor<3>; 3]) -> Tensor<1> {
    let device = x.device();
    let out = model.forward(x, ints(&[20, 600], &device), ints(&[0, 3], &device), ints(&[1, 4], &device));
    (out.pred * probe[0].clone()).sum()
        + (out.root.unwrap() * probe[1].clone()).sum()
        + (out.contacts.unwrap() * probe[2].clone()).sum()
}

/// Adds `h · v[id]` to every parameter.
struct Perturb<'a> {
    direction: &'a HashMap<ParamId, Tensor<1>>,
    h: f64,
}

impl ModuleMapper for Perturb<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let v = self.direction[&param.id].clone();
        let h = self.h;
        param.map(|p| {
            let shape = p.shape();
            p.clone() + v.reshape(shape).to_device(&p.device()) * h
        })
    }
}

#[test]
fn gradients_match_central_finite_differences() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let model = seeded_model(&config, 21, &device);
    let randn = |shape: [usize; 3]| Tensor::<3>::random(shape, Distribution::Normal(0.0, 1.0), &device);
    let probe = [randn([2, N_ROT, 8]), randn([2, 4, 8]), randn([2, 4, 8])];
    let x = randn([2, N_ROT, 8]);

    // Analytic: d loss / d x and d loss / dθ along a random direction v.
    let x_leaf = x.clone().require_grad();
    let loss = probe_loss(&model, x_leaf.clone(), &probe);
    let grads = loss.backward();
    let gx = floats(x_leaf.grad(&grads).unwrap());

    struct Directions(HashMap<ParamId, Tensor<1>>, Device);
    impl ModuleVisitor for Directions {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let n = param.shape().num_elements();
            self.0.insert(param.id, Tensor::random([n], Distribution::Normal(0.0, 1.0), &self.1));
        }
    }
    struct Dot<'a>(&'a HashMap<ParamId, Tensor<1>>, &'a burn::tensor::Gradients, f64, usize);
    impl ModuleVisitor for Dot<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let g = param.val().grad(self.1).expect("every parameter gets a gradient");
            let n = g.shape().num_elements();
            let g: Vec<f32> = floats(g.reshape([n]));
            let v: Vec<f32> = floats(self.0[&param.id].clone());
            self.2 += g.iter().zip(&v).map(|(a, b)| (*a as f64) * (*b as f64)).sum::<f64>();
            self.3 += 1;
        }
    }
    let mut dirs = Directions(HashMap::new(), Device::flex());
    model.visit(&mut dirs);
    let mut dot = Dot(&dirs.0, &grads, 0.0, 0);
    model.visit(&mut dot);
    assert!(dot.3 > 50, "visited {} parameters", dot.3);

    // Numeric, parameters: (L(θ + hv) − L(θ − hv)) / 2h.
    let h = 1e-3;
    let eval = |m: &Model, x: Tensor<3>| probe_loss(m, x, &probe).into_scalar::<f32>() as f64;
    let plus = model.clone().map(&mut Perturb { direction: &dirs.0, h });
    let minus = model.clone().map(&mut Perturb { direction: &dirs.0, h: -h });
    let numeric = (eval(&plus, x.clone()) - eval(&minus, x.clone())) / (2.0 * h);
    let rel = (numeric - dot.2).abs() / dot.2.abs().max(1e-3);
    eprintln!("directional derivative: analytic {} numeric {numeric} (relative error {rel:.2e})", dot.2);
    assert!(rel < 1e-2, "directional derivative: analytic {} numeric {numeric}", dot.2);

    // Numeric, inputs: a few single elements of x.
    let xv = floats(x.clone());
    for &i in &[0usize, 17, 50, 95, 150, 191] {
        let shifted = |d: f32| {
            let mut v = xv.clone();
            v[i] += d;
            Tensor::<3>::from_data(TensorData::new(v, [2, N_ROT, 8]), &device)
        };
        let hx = 1e-2f32;
        let numeric = (eval(&model, shifted(hx)) - eval(&model, shifted(-hx))) / (2.0 * hx as f64);
        let analytic = gx[i] as f64;
        assert!(
            (numeric - analytic).abs() < 2e-2 * analytic.abs().max(0.1),
            "x[{i}]: analytic {analytic} numeric {numeric}"
        );
    }
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("stylemotion-model-{}-{name}", std::process::id()))
}

#[test]
fn model_files_round_trip() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let model = seeded_model(&config, 1, &device);
    let path = temp_path("round-trip.smm");
    let extra = serde_json::json!({ "styles": ["angry", "proud"], "step": 12 });
    save_model(&path, &model, "ema", &config, extra.clone()).unwrap();

    let header = read_header(&path).unwrap();
    assert_eq!((header.version, header.kind.as_str()), (FORMAT_VERSION, "ema"));
    assert_eq!(header.extra, extra);
    let (loaded, _) = load_model(&path, "ema", &device).unwrap();
    // The file carries the weights with ids from their paths (`io::with_path_ids`).
    assert!(params(&loaded) == params(&with_path_ids(model.clone())), "loaded weights differ");
    let ids: std::collections::HashSet<_> = params(&loaded).iter().map(|(id, _)| *id).collect();
    assert_eq!(ids.len(), params(&loaded).len(), "every parameter has its own id");

    let other = seeded_model(&config, 99, &device);
    let (loaded, _) = load_module(&path, other, "ema", &config).unwrap();
    let x = Tensor::<3>::random([1, N_ROT, 32], Distribution::Normal(0.0, 1.0), &device);
    let run =
        |m: &Model| floats(m.forward(x.clone(), ints(&[3], &device), ints(&[0], &device), ints(&[1], &device)).pred);
    assert!(run(&loaded) == run(&model), "loaded model predicts differently");
    std::fs::remove_file(&path).unwrap();
}

/// One flipped byte anywhere (weights or header) is refused, with the reason.
#[test]
fn damaged_model_files_are_refused() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let model = seeded_model(&config, 1, &device);
    let path = temp_path("damaged.smm");
    save_model(&path, &model, "ema", &config, serde_json::json!({ "step": 3 })).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let newline = bytes.iter().position(|&b| b == b'\n').unwrap();
    // A byte in the middle of the weights, then a digit of the step in the header.
    let step_digit = bytes[..newline].windows(8).position(|w| w == b"\"step\":3").unwrap() + 7;
    for at in [newline + (bytes.len() - newline) / 2, step_digit] {
        let mut damaged = bytes.clone();
        damaged[at] ^= if at > newline { 0x10 } else { b'3' ^ b'4' };
        std::fs::write(&path, &damaged).unwrap();
        let e = load_model(&path, "ema", &device).unwrap_err().to_string();
        assert!(e.contains("damaged: the contents' checksum is"), "byte {at}: {e}");
    }
    // Cut short.
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    assert!(load_model(&path, "ema", &device).unwrap_err().to_string().contains("damaged"));
    std::fs::remove_file(&path).unwrap();
}

/// Rewrites the header of the model file at `path` as an older build wrote it: `edit` changes
/// the header without its checksum, which is sealed again only when `seal` (version 2 files);
/// returns the file's new bytes.
fn rewrite_header(path: &std::path::Path, seal: bool, edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let newline = bytes.iter().position(|&b| b == b'\n').unwrap();
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[..newline]).unwrap();
    header.as_object_mut().unwrap().remove("checksum");
    edit(&mut header);
    let body = &bytes[newline + 1..];
    let json = serde_json::to_vec(&header).unwrap();
    let mut out = if seal { crate::io::seal(&json, body) } else { json };
    out.push(b'\n');
    out.extend_from_slice(body);
    std::fs::write(path, &out).unwrap();
    out
}

/// A version 2 file of the `findlay` baseline written before the config's halves held its network
/// in `findlay_net`, next to the preset's unused one in `net`: it loads with the network it holds.
#[test]
fn findlay_model_files_with_the_old_network_field_load() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny().with_variant(Variant::Findlay);
    let model = seeded_model(&config, 1, &device);
    let path = temp_path("old-findlay.smm");
    save_model(&path, &model, "ema", &config, serde_json::json!({})).unwrap();
    rewrite_header(&path, true, |header| {
        header["config"]["findlay_net"] = header["config"]["net"].clone();
        header["config"]["net"] = serde_json::to_value(&tiny().network.net).unwrap();
    });
    let (loaded, header) = load_model(&path, "ema", &device).unwrap();
    assert_eq!(header.config, config);
    assert!(params(&loaded) == params(&with_path_ids(model.clone())), "loaded weights differ");
    std::fs::remove_file(&path).unwrap();
}

/// A version 1 file (no checksum, the noise skip in the network, no prediction target) loads as
/// the ε-model with the skip that it is; a version this build does not know is refused.
#[test]
fn version_one_model_files_load_as_eps_models() {
    let _rng = rng_lock();
    let device = autodiff();
    let mut config = tiny().with_prediction(crate::config::PredictionTarget::Eps);
    config.network.net.linear_output = false;
    let model = seeded_model(&config, 1, &device);
    let path = temp_path("version-one.smm");
    save_model(&path, &model, "ema", &config, serde_json::json!({})).unwrap();
    let old = rewrite_header(&path, false, |header| {
        header["version"] = 1.into();
        // Version 1 configs carried the barebone baseline's network too.
        header["config"]["findlay_net"] = header["config"]["net"].clone();
        for net in ["net", "findlay_net"] {
            let net = header["config"][net].as_object_mut().unwrap();
            net.remove("linear_output");
            net.insert("noise_skip".into(), true.into());
        }
        let diffusion = header["config"]["diffusion"].as_object_mut().unwrap();
        for field in ["schedule", "prediction", "noise_skip"] {
            diffusion.remove(field);
        }
    });
    let (loaded, header) = load_model(&path, "ema", &device).unwrap();
    assert_eq!(header.version, 1);
    assert_eq!(header.config, config);
    // The file carries the weights with ids from their paths (`io::with_path_ids`).
    assert!(params(&loaded) == params(&with_path_ids(model.clone())), "loaded weights differ");
    let mut future = old.clone();
    let at = future.windows(11).position(|w| w == b"\"version\":1").unwrap();
    future[at + 10] = b'9';
    std::fs::write(&path, &future).unwrap();
    let e = load_model(&path, "ema", &device).unwrap_err().to_string();
    assert!(e.contains("format version 9, this build reads versions 1 to 2"), "{e}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn model_files_refuse_mismatches_and_say_what_differs() {
    let _rng = rng_lock();
    let device = autodiff();
    let config = tiny();
    let model = seeded_model(&config, 1, &device);
    let path = temp_path("mismatch.smm");
    save_model(&path, &model, "model", &config, serde_json::Value::Null).unwrap();

    let mut wider = config.clone();
    wider.network.net.base_channels = 32;
    let err = load_module(&path, Model::new(&wider, &device), "model", &wider).unwrap_err().to_string();
    assert!(err.contains("network differs") && err.contains("net.base_channels: 32 != 16"), "{err}");
    // Another way of training the same network loads.
    let mut retrained = config.clone();
    retrained.training.train.lr = 1e-3;
    retrained.training.terms.disc = false;
    assert!(load_module(&path, Model::new(&retrained, &device), "model", &retrained).is_ok());

    let err = load_model(&path, "ema", &device).unwrap_err().to_string();
    assert!(err.contains("holds `model` weights, expected `ema`"), "{err}");

    // The same file with its version field changed.
    let bytes = std::fs::read(&path).unwrap();
    let text_end = bytes.iter().position(|&b| b == b'\n').unwrap();
    let header = String::from_utf8(bytes[..text_end].to_vec()).unwrap();
    let bumped = header.replace(&format!("\"version\":{FORMAT_VERSION}"), "\"version\":99");
    assert_ne!(bumped, header);
    let mut file = bumped.into_bytes();
    file.extend_from_slice(&bytes[text_end..]);
    std::fs::write(&path, file).unwrap();
    let err = load_model(&path, "model", &device).unwrap_err().to_string();
    assert!(err.contains("format version 99"), "{err}");

    std::fs::write(&path, b"garbage").unwrap();
    assert!(load_model(&path, "model", &device).is_err());
    std::fs::remove_file(&path).unwrap();
}

/// A step with the batch cut into 1, 2 and 3 shards: the same losses and the same updates,
/// up to float rounding, with every term on (discriminator, ᾱ_t weighting of the physical terms,
/// Min-SNR weighting of the denoising term, geometric terms). Adam's ε is made large so that an
/// update is proportional to the gradient (Adam's normalisation would turn the rounding of
/// near-zero gradients into steps of the full learning rate).
#[test]
fn sharded_steps_equal_the_whole_batch_step() {
    let _rng = rng_lock();
    let device = autodiff();
    let mut config = random_output();
    config.training.train.alpha_bar_weighting = true;
    config.training.train.denoise_weighting = crate::config::DenoiseWeighting::MinSnr;
    (config.training.train.lr, config.training.train.disc_lr, config.training.train.adam_eps) = (1e3, 1e3, 1e3);
    assert!(config.training.terms.disc && config.training.terms.geometric && config.training.terms.physical);
    let run = |shards: usize| {
        let mut trainer = new_trainer(&config, &device, 3);
        trainer.shards = shards;
        let start: Vec<Vec<f32>> =
            values(&trainer.model).into_iter().chain(values(trainer.disc.as_ref().unwrap())).collect();
        let b = batch(&config, 7, 32, 4, &device);
        let mut rng = SplitMix64::new(2);
        let losses = trainer.step(&b, &mut rng);
        let end = values(&trainer.model).into_iter().chain(values(trainer.disc.as_ref().unwrap()));
        let updates: Vec<f32> = end.zip(start).flat_map(|(e, s)| e.into_iter().zip(s).map(|(e, s)| e - s)).collect();
        (losses, updates)
    };
    let (whole, updates) = run(1);
    let largest = updates.iter().fold(0.0f32, |m, u| m.max(u.abs()));
    assert!(largest > 1e-3, "the steps moved the weights ({largest})");
    for shards in [2, 3] {
        let (losses, sharded_updates) = run(shards);
        let (a, b) = (serde_json::to_value(whole).unwrap(), serde_json::to_value(losses).unwrap());
        for (name, x) in a.as_object().unwrap() {
            let (x, y) = (x.as_f64().unwrap(), b[name].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-4 * x.abs().max(1e-3), "{shards} shards, {name}: {x} vs {y}");
        }
        assert_close(&sharded_updates, &updates, 1e-4 * largest);
    }
}

/// A forward pass cut into shards on two threads gives the whole batch's outputs: every layer
/// treats its samples independently.
#[test]
fn a_forward_in_shards_equals_the_whole_batch() {
    let _rng = rng_lock();
    let device = crate::testutil::plain();
    let config = random_output();
    let model = seeded_model(&config, 6, &device);
    let b = 20;
    let x = Tensor::<3>::random([b, N_ROT, 32], Distribution::Normal(0.0, 1.0), &device);
    let labels =
        |n: usize, k: usize| ints(&(0..b as i64).map(|i| i % (k as i64 + n as i64)).collect::<Vec<_>>(), &device);
    let (t, content, style) = (labels(0, 999), labels(1, N_CONTENTS), labels(1, N_STYLES));
    let whole = model.forward(x.clone(), t.clone(), content.clone(), style.clone());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let sharded = pool.install(|| {
        crate::shards::forward_in_shards(b, |r| {
            let n = |v: &Tensor<1, Int>| v.clone().narrow(0, r.start, r.len());
            model.forward(x.clone().narrow(0, r.start, r.len()), n(&t), n(&content), n(&style))
        })
    });
    assert_close(&floats(sharded.pred), &floats(whole.pred), 1e-5);
    assert_close(&floats(sharded.root.unwrap()), &floats(whole.root.unwrap()), 1e-5);
    assert_close(&floats(sharded.contacts.unwrap()), &floats(whole.contacts.unwrap()), 1e-5);
}

/// The warm start between the x0 and v targets negates the prediction and nothing else: the
/// heads read the same features.
#[test]
fn a_negated_prediction_is_the_same_network_with_its_output_sign_flipped() {
    let _rng = rng_lock();
    let device = Device::flex();
    let mut config = tiny();
    config.network.net.linear_output = false; // a random output layer, so the prediction is not 0
    let model = crate::seeded_module(&device, 4, || Model::new(&config, &device));
    let x = crate::seeded(&device, 5, || Tensor::<3>::random([2, N_ROT, 32], Distribution::Normal(0.0, 1.0), &device));
    let run =
        |m: &Model| m.forward(x.clone(), ints(&[3, 900], &device), ints(&[0, 1], &device), ints(&[2, 3], &device));
    let (before, after) = (run(&model), run(&model.clone().with_negated_prediction()));
    let pred = floats(before.pred);
    assert!(pred.iter().any(|v| v.abs() > 1e-3), "the prediction is not all zeros");
    assert_close(&floats(after.pred), &pred.iter().map(|v| -v).collect::<Vec<_>>(), 1e-6);
    assert_close(&floats(after.root.unwrap()), &floats(before.root.unwrap()), 1e-6);
    assert_close(&floats(after.contacts.unwrap()), &floats(before.contacts.unwrap()), 1e-6);
}
