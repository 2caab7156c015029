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

use crate::config::{DenoiseWeighting, FkRoot, ModelConfig};
use crate::diffusion::Diffusion;
use crate::discriminator::Discriminator;
use crate::ema::{init_params, Ema};
use crate::geometric::{geometric_losses, Body};
use crate::losses::{
    acceleration_loss, batch_mean, discriminator_loss, generator_adv_loss, per_sample_mse, velocity_loss,
};
use crate::unet::{Model, ModelOutput};
use crate::SplitMix64;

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
        let t = (0..b).map(|_| rng.below(config.network.diffusion.steps)).collect();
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
        assert_eq!(c, config.network.n_rot, "batch: x0 has {c} channels, config n_rot is {}", config.network.n_rot);
        want("root", self.root.dims(), config.network.n_root);
        want("contacts", self.contacts.dims(), config.network.n_contact);
        want("eps", self.eps.dims(), config.diffused_channels());
        for (name, labels) in [("content", &self.content), ("style", &self.style), ("t", &self.t)] {
            assert_eq!(labels.len(), b, "batch: {} {name} values for {b} windows", labels.len());
        }
        assert!(self.content.iter().all(|&c| c < config.network.n_contents), "batch: content label out of range");
        assert!(self.style.iter().all(|&s| s < config.network.n_styles), "batch: style label out of range");
        assert!(self.t.iter().all(|&t| t < config.network.diffusion.steps), "batch: t out of range");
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
    /// Joint accelerations through forward kinematics (m² per frame⁴).
    #[serde(default)]
    pub joint_acceleration: f32,
    /// The foot velocity error's norm under the data's contacts (metres per frame).
    #[serde(default)]
    pub planted_feet: f32,
    /// Squared error of the log of each joint's mean speed, acceleration and jerk over the window.
    #[serde(default)]
    pub joint_dynamics: f32,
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
    /// Shards of each batch run in parallel (`shards.rs`); 1 runs the whole batch at once. The
    /// result is the same up to float rounding.
    pub shards: usize,
}

/// Adam with the config's β1, β2 and ε (burn's default ε of 1e-5 is never used).
pub fn adam(config: &ModelConfig) -> ModuleOptimizer {
    let tc = &config.training.train;
    AdamConfig::new()
        .with_beta_1(tc.adam_beta1 as f32)
        .with_beta_2(tc.adam_beta2 as f32)
        .with_epsilon(tc.adam_eps as f32)
        .init()
}

impl Trainer {
    /// Seeds `device` and initialises the model, then the discriminator, in that order (under
    /// [`crate::seeded`]'s lock, so parallel threads cannot interleave their draws).
    /// `device` must have autodiff enabled (`Device::flex().autodiff()`).
    pub fn new(config: &ModelConfig, device: &Device, seed: u64) -> Self {
        assert!(device.is_autodiff(), "training needs an autodiff device");
        let (model, disc) = crate::seeded(device, seed, || {
            let model = Model::new(config, device);
            init_params(&model);
            let disc = config.training.terms.disc.then(|| {
                let d = Discriminator::new(config, device);
                init_params(&d);
                d
            });
            (model, disc)
        });
        Self {
            config: config.clone(),
            diffusion: Diffusion::new(&config.network.diffusion),
            ema: Ema::new(&model, config.training.train.ema_decay),
            model,
            opt_disc: disc.as_ref().map(|_| adam(config)),
            disc,
            opt_model: adam(config),
            steps: 0,
            body: None,
            shards: 1,
        }
    }

    /// One step on `batch`; `rng` drives condition dropout.
    pub fn step(&mut self, batch: &Batch, rng: &mut SplitMix64) -> StepLosses {
        let (content, style) = drop_conditions(&self.config, &batch.content, &batch.style, rng);
        // A batch cut into shards that step on their own threads (`Trainer::sharded_step`).
        if self.shards > 1 && batch.content.len() > 1 {
            return self.sharded_step(batch, &content, &style);
        }
        let prediction = self.predict(batch, &content, &style);
        let disc = self.disc_step(&prediction, batch);
        let mut losses = self.generator_step(prediction, batch);
        losses.disc = disc;
        losses
    }

    /// The generator's forward pass on `batch` with the given (already dropped-out) labels.
    pub fn predict(&self, batch: &Batch, content: &[usize], style: &[usize]) -> Prediction {
        predict(&self.context(), &self.model, batch, content, style)
    }

    /// What the generator's terms read besides the prediction and the batch.
    pub(crate) fn context(&self) -> StepContext<'_> {
        StepContext { config: &self.config, diffusion: &self.diffusion, body: self.body.as_ref() }
    }

    /// The discriminator's LSGAN step on real data vs the detached fake; returns its loss
    /// (0 when the discriminator is off). Touches only the discriminator and its optimiser.
    pub fn disc_step(&mut self, prediction: &Prediction, batch: &Batch) -> f32 {
        let lr = self.config.training.train.disc_lr * self.lr_scale();
        let (Some(disc), Some(opt)) = (self.disc.take(), self.opt_disc.as_mut()) else {
            return 0.0;
        };
        let real = Tensor::cat(vec![batch.x0.clone(), batch.root.clone(), batch.contacts.clone()], 1);
        let loss = discriminator_loss(disc.forward(real), disc.forward(prediction.fake.clone().detach()));
        let value = scalar(&loss);
        let grads = GradientsParams::from_grads(loss.backward(), &disc);
        self.disc = Some(opt.step(lr, disc, grads));
        value
    }

    /// The generator's step: every switched-on term of eq. 11, one backward, an Adam step on
    /// the model only, then the EMA update. `disc` in the result is left 0.
    pub fn generator_step(&mut self, prediction: Prediction, batch: &Batch) -> StepLosses {
        let frozen = self.disc.as_ref().map(|d| d.clone().no_grad());
        let logged = self.context().generator_terms(prediction, batch, frozen.as_ref(), Reduction::Mean);
        let total = logged.last().expect("the total is logged last").1.clone();
        let grads = GradientsParams::from_grads(total.backward(), &self.model);
        self.apply(grads);
        let values = Tensor::cat(logged.iter().map(|(_, t)| t.clone().detach()).collect(), 0);
        let values = values.into_data().try_into_vec::<f32>().expect("f32 losses");
        StepLosses::from_terms(logged.iter().map(|(term, _)| *term).zip(values))
    }

    /// The factor on both learning rates for the next update (the config's `lr_decay`).
    pub fn lr_scale(&self) -> f64 {
        self.config.training.train.lr_decay.map_or(1.0, |d| d.scale(self.steps))
    }

    /// The generator's Adam step on `grads`, then the EMA update.
    pub(crate) fn apply(&mut self, grads: GradientsParams) {
        let lr = self.config.training.train.lr * self.lr_scale();
        self.model = self.opt_model.step(lr, self.model.clone(), grads);
        self.ema.update(&self.model);
        self.steps += 1;
    }
}

/// What the generator's forward pass and terms read: the config, the diffusion and the skeleton.
/// Shared by the shards of a batch, each on its own thread.
#[derive(Clone, Copy)]
pub(crate) struct StepContext<'a> {
    pub config: &'a ModelConfig,
    pub diffusion: &'a Diffusion,
    pub body: Option<&'a Body>,
}

/// The generator's forward pass on `batch` with `model` and the given (already dropped-out)
/// labels.
pub(crate) fn predict(
    context: &StepContext,
    model: &Model,
    batch: &Batch,
    content: &[usize],
    style: &[usize],
) -> Prediction {
    let (cfg, diffusion) = (context.config, context.diffusion);
    batch.check(cfg);
    let device = batch.x0.device();
    let ints = |v: &[usize]| {
        let v: Vec<i64> = v.iter().map(|&x| x as i64).collect();
        Tensor::<1, Int>::from_ints(v.as_slice(), &device)
    };
    let clean = if cfg.network.diffuse_root {
        Tensor::cat(vec![batch.x0.clone(), batch.root.clone()], 1)
    } else if cfg.has_heads() {
        batch.x0.clone()
    } else {
        Tensor::cat(vec![batch.x0.clone(), batch.root.clone(), batch.contacts.clone() * 2.0 - 1.0], 1)
    };
    let x_t = diffusion.q_sample(clean.clone(), batch.eps.clone(), &batch.t);
    let output = model.forward(x_t.clone(), ints(&batch.t), ints(content), ints(style));
    let target_hat = diffusion.predicted_target(&x_t, output.pred.clone(), &batch.t);
    let target = diffusion.target(clean, batch.eps.clone(), &batch.t);
    let (x0_hat, _) = diffusion.from_target(x_t, target_hat.clone(), &batch.t);
    let fake = match (&output.root, &output.contacts) {
        (Some(r), Some(f)) => {
            Tensor::cat(vec![x0_hat.clone().narrow(1, 0, cfg.network.n_rot), r.clone(), f.clone()], 1)
        }
        // Baselines: the diffused tensor already holds root and ±1 contacts.
        _ => {
            let n = cfg.network.n_rot + cfg.network.n_root;
            let f = (x0_hat.clone().narrow(1, n, cfg.network.n_contact) + 1.0) / 2.0;
            Tensor::cat(vec![x0_hat.clone().narrow(1, 0, n), f], 1)
        }
    };
    Prediction { output, target_hat, target, x0_hat, fake }
}

/// How a generator term's per-sample values become the batch's loss, or one shard's share of it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Reduction {
    /// The whole batch: the (weighted) mean over its samples.
    Mean,
    /// One shard of a batch: its samples' (weighted) sum over the whole batch's denominators, so
    /// that the shards' shares add up to the batch's mean.
    Share(Denominators),
}

/// The whole batch's denominator for each kind of term weighting.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Denominators {
    /// Unweighted terms: the number of samples.
    samples: f32,
    /// The ᾱ_t-weighted physical, geometric and adversarial terms: Σ ᾱ_t.
    physical: f32,
    /// The denoising term: Σ of its weighting.
    denoise: f32,
}

/// One weighting of the per-sample terms: the weights (`None`: all equal) and, for a shard, the
/// whole batch's denominator.
struct Weighting {
    weights: Option<Tensor<1>>,
    denominator: Option<f32>,
}

impl Weighting {
    fn reduce(&self, per_sample: Tensor<1>) -> Tensor<1> {
        match (self.denominator, &self.weights) {
            (None, weights) => batch_mean(per_sample, weights.clone()),
            (Some(d), None) => per_sample.sum() / d,
            (Some(d), Some(w)) => (per_sample * w.clone()).sum() / d,
        }
    }
}

impl StepContext<'_> {
    /// Per-sample denoising weights as host values, `None` for uniform.
    fn denoise_weight(&self, t: usize) -> Option<f64> {
        match self.config.training.train.denoise_weighting {
            DenoiseWeighting::Uniform => None,
            DenoiseWeighting::AlphaBar => Some(self.diffusion.alpha_bars()[t]),
            DenoiseWeighting::MinSnr => {
                Some(self.diffusion.min_snr_weight(t, self.config.training.train.min_snr_gamma))
            }
        }
    }

    /// The denominators of the whole batch whose steps are `t`.
    pub fn denominators(&self, t: &[usize]) -> Denominators {
        let sum = |f: &dyn Fn(usize) -> f64| t.iter().map(|&i| f(i) as f32 as f64).sum::<f64>() as f32;
        let samples = t.len() as f32;
        Denominators {
            samples,
            physical: if self.config.training.train.alpha_bar_weighting {
                sum(&|i| self.diffusion.alpha_bars()[i])
            } else {
                samples
            },
            denoise: match self.config.training.train.denoise_weighting {
                DenoiseWeighting::Uniform => samples,
                _ => sum(&|i| self.denoise_weight(i).expect("a weighted denoising term")),
            },
        }
    }

    /// Every switched-on term of eq. 11 on `batch` (a whole batch, or a shard of one under
    /// [`Reduction::Share`]), the weighted total last. L_adv is scored by `frozen`, a copy of D
    /// that tracks no weight gradients.
    pub fn generator_terms(
        &self,
        prediction: Prediction,
        batch: &Batch,
        frozen: Option<&Discriminator>,
        reduction: Reduction,
    ) -> Vec<(Term, Tensor<1>)> {
        let cfg = self.config;
        let w = &cfg.training.weights;
        let Prediction { output, target_hat, target, x0_hat, fake } = prediction;
        let rot_hat = x0_hat.narrow(1, 0, cfg.network.n_rot);
        let device = batch.x0.device();
        let shares = match reduction {
            Reduction::Mean => None,
            Reduction::Share(d) => Some(d),
        };
        let plain = Weighting { weights: None, denominator: shares.map(|d| d.samples) };
        let physical = Weighting {
            weights: cfg.training.train.alpha_bar_weighting.then(|| self.diffusion.alpha_bar_tensor(&batch.t, &device)),
            denominator: shares.map(|d| d.physical),
        };
        let denoise = Weighting {
            weights: (cfg.training.train.denoise_weighting != DenoiseWeighting::Uniform)
                .then(|| self.diffusion.per_sample(&batch.t, |t| self.denoise_weight(t).expect("weighted"), &device)),
            denominator: shares.map(|d| d.denoise),
        };

        // Terms are read back together after the backward pass: one device sync per step.
        let mut logged: Vec<(Term, Tensor<1>)> = Vec::new();
        let l_noise = denoise.reduce(per_sample_mse(target_hat, target));
        logged.push((Term::Noise, l_noise.clone()));
        let mut total = l_noise * w.noise;

        if let (true, Some(contacts_hat)) = (cfg.training.terms.foot, output.contacts) {
            let l = plain.reduce(per_sample_mse(contacts_hat, batch.contacts.clone()));
            logged.push((Term::Foot, l.clone()));
            total = total + l * w.foot;
        }
        let root_hat = output.root;
        if let (true, Some(root_hat)) = (cfg.training.terms.root, root_hat.clone()) {
            let l = plain.reduce(per_sample_mse(root_hat, batch.root.clone()));
            logged.push((Term::Root, l.clone()));
            total = total + l * w.root;
        }
        if cfg.training.terms.physical {
            let form = cfg.training.physical_form;
            let vel = physical.reduce(velocity_loss(rot_hat.clone(), batch.x0.clone(), form));
            let acc = physical.reduce(acceleration_loss(rot_hat.clone(), batch.x0.clone(), form));
            logged.push((Term::Vel, vel.clone()));
            logged.push((Term::Acc, acc.clone()));
            total = total + vel * w.vel + acc * w.acc;
        }
        if cfg.training.terms.geometric {
            let body = self.body.expect("the geometric terms need the skeleton (set Trainer::body)");
            let root_for_fk = match (cfg.training.fk_root, root_hat) {
                (FkRoot::Predicted, Some(root_hat)) => root_hat,
                // (vx, vz) from the data, (ω, height) from the head.
                (FkRoot::Stance, Some(root_hat)) => {
                    Tensor::cat(vec![batch.root.clone().narrow(1, 0, 2), root_hat.narrow(1, 2, 2)], 1)
                }
                _ => batch.root.clone(),
            };
            let g = geometric_losses(
                body,
                rot_hat.clone(),
                batch.x0.clone(),
                batch.root.clone(),
                root_for_fk,
                batch.contacts.clone(),
            );
            for (term, per_sample, weight) in [
                (Term::Position, g.position, w.position),
                (Term::JointVelocity, g.velocity, w.joint_velocity),
                (Term::FootVelocity, g.foot, w.foot_velocity),
                (Term::JointAcceleration, g.acceleration, w.joint_acceleration),
                (Term::PlantedFeet, g.planted, w.planted_feet),
                (Term::JointDynamics, g.dynamics, w.joint_dynamics),
            ] {
                let l = physical.reduce(per_sample);
                logged.push((term, l.clone()));
                total = total + l * weight;
            }
        }
        if let Some(frozen) = frozen {
            // L_adv reaches the generator through D's input; D's own step has already been taken.
            let adv = physical.reduce(generator_adv_loss(frozen.forward(fake)));
            logged.push((Term::Adv, adv.clone()));
            total = total + adv * w.adv;
        }
        logged.push((Term::Total, total));
        logged
    }
}

impl StepLosses {
    /// The logged terms by name; a term that is not there stays 0.
    pub(crate) fn from_terms(terms: impl IntoIterator<Item = (Term, f32)>) -> Self {
        let mut losses = StepLosses::default();
        for (term, value) in terms {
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
                Term::JointAcceleration => &mut losses.joint_acceleration,
                Term::PlantedFeet => &mut losses.planted_feet,
                Term::JointDynamics => &mut losses.joint_dynamics,
                Term::Total => &mut losses.total,
            } = value;
        }
        losses
    }
}

/// The logged terms of a generator step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Term {
    Noise,
    Foot,
    Root,
    Vel,
    Acc,
    Adv,
    Position,
    JointVelocity,
    FootVelocity,
    JointAcceleration,
    PlantedFeet,
    JointDynamics,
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
    let (p, both) = (config.training.train.cond_dropout, config.training.train.both_dropout);
    let (none_c, none_s) = (config.network.n_contents, config.network.n_styles);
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
