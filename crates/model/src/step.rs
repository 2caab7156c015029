//! One training step of the multi-task DDPM (paper eq. 11): the discriminator step, then the
//! generator step, each with its own Adam.
//!
//! Order within a step ([`Trainer::step`]): condition dropout → noise the clean clip → one
//! generator forward, read by the diffusion as its target and as x̂0 ([`Trainer::predict`]) → if
//! the discriminator is on, D learns real vs the *detached* fake and takes its Adam step
//! ([`Trainer::disc_step`]) → the generator's terms, L_adv scored by the updated D, the geometric
//! terms through forward kinematics, one backward of the weighted sum of which only the
//! generator's gradients are applied, EMA update ([`Trainer::generator_step`]).

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;

use crate::config::{DenoiseWeighting, ModelConfig};
use crate::diffusion::Diffusion;
use crate::discriminator::Discriminator;
use crate::ema::{init_params, Ema};
use crate::geometric::{geometric_losses, Body};
use crate::losses::{
    acceleration_loss, batch_mean, discriminator_loss, generator_adv_loss, per_sample_mse, velocity_loss,
};
use crate::rng::SplitMix64;
use crate::unet::{Model, ModelOutput};

/// One batch of training windows, all on the training (autodiff) device, `[B, C, T]`.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Normalised joint rotations x0, `[B, n_rot, T]`.
    pub x0: Tensor<3>,
    /// Normalised root channels r, `[B, n_root, T]`.
    pub root: Tensor<3>,
    /// Foot contacts f in {0, 1}, `[B, n_contact, T]`.
    pub contacts: Tensor<3>,
    /// Content label per window, `0..n_contents`.
    pub content: Vec<usize>,
    /// Style label per window, `0..n_styles`.
    pub style: Vec<usize>,
    /// Diffusion step per window, `0..steps`.
    pub t: Vec<usize>,
    /// The noise ε, `[B, config.diffused_channels(), T]`.
    pub eps: Tensor<3>,
}

impl Batch {
    /// A batch from data tensors, with t drawn uniformly from `rng` and ε ~ N(0, I) from the
    /// device's generator (seed it with `Device::seed` for reproducible noise).
    pub fn with_random_noise(
        config: &ModelConfig,
        x0: Tensor<3>,
        root: Tensor<3>,
        contacts: Tensor<3>,
        content: Vec<usize>,
        style: Vec<usize>,
        rng: &mut SplitMix64,
    ) -> Self {
        let [b, _, frames] = x0.dims();
        let t = (0..b).map(|_| rng.below(config.diffusion.steps)).collect();
        let eps = Tensor::random(
            [b, config.diffused_channels(), frames],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &x0.device(),
        );
        Self { x0, root, contacts, content, style, t, eps }
    }
}

impl Batch {
    /// Panics with a clear message when the batch does not fit the config.
    pub fn check(&self, config: &ModelConfig) {
        let [b, c, frames] = self.x0.dims();
        let want = |name: &str, got: [usize; 3], channels: usize| {
            assert!(got == [b, channels, frames], "batch: {name} is {got:?}, expected [{b}, {channels}, {frames}]");
        };
        assert_eq!(c, config.n_rot, "batch: x0 has {c} channels, config n_rot is {}", config.n_rot);
        want("root", self.root.dims(), config.n_root);
        want("contacts", self.contacts.dims(), config.n_contact);
        want("eps", self.eps.dims(), config.diffused_channels());
        for (name, labels) in [("content", &self.content), ("style", &self.style), ("t", &self.t)] {
            assert_eq!(labels.len(), b, "batch: {} {name} values for {b} windows", labels.len());
        }
        assert!(self.content.iter().all(|&c| c < config.n_contents), "batch: content label out of range");
        assert!(self.style.iter().all(|&s| s < config.n_styles), "batch: style label out of range");
        assert!(self.t.iter().all(|&t| t < config.diffusion.steps), "batch: t out of range");
    }
}

/// Every term of one step as f32 for logging; a term that is switched off is 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepLosses {
    pub noise: f32,
    pub foot: f32,
    pub root: f32,
    pub vel: f32,
    pub acc: f32,
    /// The generator's LSGAN term ‖D(x̂0, r̂, f̂) − 1‖².
    pub adv: f32,
    /// The discriminator's own LSGAN loss (before its step).
    pub disc: f32,
    /// Joint positions through forward kinematics (m²).
    #[serde(default)]
    pub position: f32,
    /// Joint velocities (m² per frame²).
    #[serde(default)]
    pub joint_velocity: f32,
    /// Foot velocity under the data's contacts (m² per frame²).
    #[serde(default)]
    pub foot_velocity: f32,
    /// The weighted sum the generator minimised.
    pub total: f32,
}

/// The model, the discriminator, both optimisers and the EMA: what a training run updates.
pub struct Trainer {
    pub config: ModelConfig,
    pub diffusion: Diffusion,
    pub model: Model,
    /// `None` when the discriminator is switched off.
    pub disc: Option<Discriminator>,
    pub opt_model: ModuleOptimizer,
    pub opt_disc: Option<ModuleOptimizer>,
    pub ema: Ema<Model>,
    /// Steps taken so far.
    pub steps: u64,
    /// The skeleton for the geometric terms; they need it when `config.terms.geometric` is on.
    pub body: Option<Body>,
}

/// Adam with the config's β1, β2 and ε (burn's default ε of 1e-5 is never used).
pub fn adam(config: &ModelConfig) -> ModuleOptimizer {
    let tc = &config.train;
    AdamConfig::new()
        .with_beta_1(tc.adam_beta1 as f32)
        .with_beta_2(tc.adam_beta2 as f32)
        .with_epsilon(tc.adam_eps as f32)
        .init()
}

impl Trainer {
    /// Seeds `device` and initialises the model, then the discriminator, in that order.
    /// `device` must have autodiff enabled (`Device::flex().autodiff()`).
    pub fn new(config: &ModelConfig, device: &Device, seed: u64) -> Self {
        assert!(device.is_autodiff(), "training needs an autodiff device");
        device.seed(seed);
        let model = Model::new(config, device);
        init_params(&model);
        let disc = config.terms.disc.then(|| {
            let d = Discriminator::new(config, device);
            init_params(&d);
            d
        });
        Self {
            config: config.clone(),
            diffusion: Diffusion::new(&config.diffusion),
            ema: Ema::new(&model, config.train.ema_decay),
            model,
            opt_disc: disc.as_ref().map(|_| adam(config)),
            disc,
            opt_model: adam(config),
            steps: 0,
            body: None,
        }
    }

    /// One step on `batch`; `rng` drives condition dropout.
    pub fn step(&mut self, batch: &Batch, rng: &mut SplitMix64) -> StepLosses {
        let (content, style) = drop_conditions(&self.config, &batch.content, &batch.style, rng);
        let prediction = self.predict(batch, &content, &style);
        let disc = self.disc_step(&prediction, batch);
        let mut losses = self.generator_step(prediction, batch);
        losses.disc = disc;
        losses
    }

    /// The generator's forward pass on `batch` with the given (already dropped-out) labels.
    pub fn predict(&self, batch: &Batch, content: &[usize], style: &[usize]) -> Prediction {
        let cfg = &self.config;
        batch.check(cfg);
        let device = batch.x0.device();
        let ints = |v: &[usize]| {
            let v: Vec<i64> = v.iter().map(|&x| x as i64).collect();
            Tensor::<1, Int>::from_ints(v.as_slice(), &device)
        };
        let clean = if cfg.has_heads() {
            batch.x0.clone()
        } else {
            Tensor::cat(vec![batch.x0.clone(), batch.root.clone(), batch.contacts.clone() * 2.0 - 1.0], 1)
        };
        let x_t = self.diffusion.q_sample(clean.clone(), batch.eps.clone(), &batch.t);
        let output = self.model.forward(x_t.clone(), ints(&batch.t), ints(content), ints(style));
        let target_hat = self.diffusion.predicted_target(&x_t, output.pred.clone(), &batch.t);
        let target = self.diffusion.target(clean, batch.eps.clone(), &batch.t);
        let (x0_hat, _) = self.diffusion.from_target(x_t, target_hat.clone(), &batch.t);
        let fake = match (&output.root, &output.contacts) {
            (Some(r), Some(f)) => Tensor::cat(vec![x0_hat.clone().narrow(1, 0, cfg.n_rot), r.clone(), f.clone()], 1),
            // Baselines: the diffused tensor already holds root and ±1 contacts.
            _ => {
                let n = cfg.n_rot + cfg.n_root;
                let f = (x0_hat.clone().narrow(1, n, cfg.n_contact) + 1.0) / 2.0;
                Tensor::cat(vec![x0_hat.clone().narrow(1, 0, n), f], 1)
            }
        };
        Prediction { output, target_hat, target, x0_hat, fake }
    }

    /// The discriminator's LSGAN step on real data vs the detached fake; returns its loss
    /// (0 when the discriminator is off). Touches only the discriminator and its optimiser.
    pub fn disc_step(&mut self, prediction: &Prediction, batch: &Batch) -> f32 {
        let (Some(disc), Some(opt)) = (self.disc.take(), self.opt_disc.as_mut()) else {
            return 0.0;
        };
        let real = Tensor::cat(vec![batch.x0.clone(), batch.root.clone(), batch.contacts.clone()], 1);
        let loss = discriminator_loss(disc.forward(real), disc.forward(prediction.fake.clone().detach()));
        let value = scalar(&loss);
        let grads = GradientsParams::from_grads(loss.backward(), &disc);
        self.disc = Some(opt.step(self.config.train.disc_lr, disc, grads));
        value
    }

    /// The generator's step: every switched-on term of eq. 11, one backward, an Adam step on
    /// the model only, then the EMA update. `disc` in the result is left 0.
    pub fn generator_step(&mut self, prediction: Prediction, batch: &Batch) -> StepLosses {
        let cfg = &self.config;
        let w = &cfg.weights;
        let Prediction { output, target_hat, target, x0_hat, fake } = prediction;
        let rot_hat = x0_hat.narrow(1, 0, cfg.n_rot);
        let device = batch.x0.device();
        let weights = cfg.train.alpha_bar_weighting.then(|| self.diffusion.alpha_bar_tensor(&batch.t, &device));
        let denoise_weights = match cfg.train.denoise_weighting {
            DenoiseWeighting::Uniform => None,
            DenoiseWeighting::AlphaBar => Some(self.diffusion.alpha_bar_tensor(&batch.t, &device)),
            DenoiseWeighting::MinSnr => {
                let gamma = cfg.train.min_snr_gamma;
                Some(self.diffusion.per_sample(&batch.t, |t| self.diffusion.min_snr_weight(t, gamma), &device))
            }
        };

        // Terms are read back together after the backward pass: one device sync per step.
        let mut logged: Vec<(Term, Tensor<1>)> = Vec::new();
        let l_noise = batch_mean(per_sample_mse(target_hat, target), denoise_weights);
        logged.push((Term::Noise, l_noise.clone()));
        let mut total = l_noise * w.noise;

        if let (true, Some(contacts_hat)) = (cfg.terms.foot, output.contacts) {
            let l = batch_mean(per_sample_mse(contacts_hat, batch.contacts.clone()), None);
            logged.push((Term::Foot, l.clone()));
            total = total + l * w.foot;
        }
        let root_hat = output.root;
        if let (true, Some(root_hat)) = (cfg.terms.root, root_hat.clone()) {
            let l = batch_mean(per_sample_mse(root_hat, batch.root.clone()), None);
            logged.push((Term::Root, l.clone()));
            total = total + l * w.root;
        }
        if cfg.terms.physical {
            let form = cfg.physical_form;
            let vel = batch_mean(velocity_loss(rot_hat.clone(), batch.x0.clone(), form), weights.clone());
            let acc = batch_mean(acceleration_loss(rot_hat.clone(), batch.x0.clone(), form), weights.clone());
            logged.push((Term::Vel, vel.clone()));
            logged.push((Term::Acc, acc.clone()));
            total = total + vel * w.vel + acc * w.acc;
        }
        if cfg.terms.geometric {
            let body = self.body.as_ref().expect("the geometric terms need the skeleton (set Trainer::body)");
            let root_for_feet = root_hat.unwrap_or_else(|| batch.root.clone());
            let g = geometric_losses(
                body,
                rot_hat.clone(),
                batch.x0.clone(),
                batch.root.clone(),
                root_for_feet,
                batch.contacts.clone(),
            );
            for (term, per_sample, weight) in [
                (Term::Position, g.position, w.position),
                (Term::JointVelocity, g.velocity, w.joint_velocity),
                (Term::FootVelocity, g.foot, w.foot_velocity),
            ] {
                let l = batch_mean(per_sample, weights.clone());
                logged.push((term, l.clone()));
                total = total + l * weight;
            }
        }
        if let Some(disc) = &self.disc {
            // A copy of D that tracks no weight gradients: L_adv reaches the generator through
            // D's input, and D's own step has already been taken.
            let frozen = disc.clone().no_grad();
            let adv = batch_mean(generator_adv_loss(frozen.forward(fake)), weights);
            logged.push((Term::Adv, adv.clone()));
            total = total + adv * w.adv;
        }
        logged.push((Term::Total, total.clone()));

        let grads = GradientsParams::from_grads(total.backward(), &self.model);
        self.model = self.opt_model.step(cfg.train.lr, self.model.clone(), grads);
        self.ema.update(&self.model);
        self.steps += 1;

        let values = Tensor::cat(logged.iter().map(|(_, t)| t.clone().detach()).collect(), 0);
        let values = values.into_data().try_into_vec::<f32>().expect("f32 losses");
        let mut losses = StepLosses::default();
        for ((term, _), value) in logged.iter().zip(values) {
            *match term {
                Term::Noise => &mut losses.noise,
                Term::Foot => &mut losses.foot,
                Term::Root => &mut losses.root,
                Term::Vel => &mut losses.vel,
                Term::Acc => &mut losses.acc,
                Term::Adv => &mut losses.adv,
                Term::Position => &mut losses.position,
                Term::JointVelocity => &mut losses.joint_velocity,
                Term::FootVelocity => &mut losses.foot_velocity,
                Term::Total => &mut losses.total,
            } = value;
        }
        losses
    }
}

/// The logged terms of a generator step.
#[derive(Debug, Clone, Copy)]
enum Term {
    Noise,
    Foot,
    Root,
    Vel,
    Acc,
    Adv,
    Position,
    JointVelocity,
    FootVelocity,
    Total,
}

/// The generator's forward pass, kept for the discriminator and generator steps.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub output: ModelOutput,
    /// The network's prediction read as the diffusion's target (ε̂, x̂0 or v̂; noise skip added).
    pub target_hat: Tensor<3>,
    /// What `target_hat` should be: ε, x0 or v of the clean clip.
    pub target: Tensor<3>,
    /// x̂0 on the diffused channels.
    pub x0_hat: Tensor<3>,
    /// D's input for the generated clip: `[x̂0 rotations; r̂; f̂]`, `[B, n_rot + 8, T]`.
    pub fake: Tensor<3>,
}

/// Replaces both labels of a sample by "none" (the extra table row) with probability
/// `both_dropout`, then each content and, independently, each style label with probability
/// `cond_dropout`. With `both_dropout` 0 no draw is made for it, so older runs draw as before.
pub fn drop_conditions(
    config: &ModelConfig,
    content: &[usize],
    style: &[usize],
    rng: &mut SplitMix64,
) -> (Vec<usize>, Vec<usize>) {
    let (p, both) = (config.train.cond_dropout, config.train.both_dropout);
    let (none_c, none_s) = (config.n_contents, config.n_styles);
    let together: Vec<bool> = content.iter().map(|_| both > 0.0 && rng.uniform() < both).collect();
    let mut drop = |labels: &[usize], none: usize| -> Vec<usize> {
        labels.iter().zip(&together).map(|(&l, &t)| if t || rng.uniform() < p { none } else { l }).collect()
    };
    let content = drop(content, none_c);
    let style = drop(style, none_s);
    (content, style)
}

fn scalar(t: &Tensor<1>) -> f32 {
    t.clone().into_scalar::<f32>()
}
