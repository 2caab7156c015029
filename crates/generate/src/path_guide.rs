//! Transfer's kept root path as guidance: the full model's root is not a diffused channel but a
//! head that reads it off the rotations, so copying the input's root after the fact leaves legs
//! generated for another speed (their feet slide). At every reverse step this nudges x̂0 down
//! the gradient of ‖r̂(x_t) − r_input‖², the root head's disagreement with the kept path, so that
//! the rotations are generated for that path (reconstruction guidance, as GMD and OmniControl
//! steer motion towards spatial targets). The gradient runs through the network with x_t alone
//! tracked by autodiff (the weights are constants). Measured (docs/sampling.md): it lowers the
//! sliding little on the default model, so `transfer` leaves it off unless `--path-guidance`
//! asks for it.

use burn::prelude::*;
use stylemotion_data::representation::ROOT_CHANNELS;
use stylemotion_model::Model;

use crate::clip::Input;
use crate::denoiser::{Conditions, Denoiser};
use crate::model_file::Loaded;

/// The input's root path and the network to read r̂ with.
pub struct PathGuide<'a> {
    model: &'a Model,
    /// Normalised root channels of the input, `[1, 4, frames]` (padded like the diffused input).
    target: Tensor<3>,
    cond: Conditions,
    weight: f32,
}

impl<'a> PathGuide<'a> {
    /// `None` for the baselines, which have no root head to guide with.
    pub fn new(loaded: &'a Loaded, input: &Input, min_frames: usize, cond: &Conditions, weight: f32) -> Option<Self> {
        if loaded.config.network.variant != stylemotion_model::config::Variant::Full {
            return None;
        }
        let target = input.normalised_root(loaded, min_frames);
        Some(Self { model: &loaded.model, target, cond: cond.clone(), weight })
    }

    /// ‖r̂(x_t) − r_input‖² over the window starting at frame `start`: what the guidance lowers.
    pub fn disagreement(&self, start: usize, x_t: &Tensor<3>, t: usize) -> f32 {
        self.loss(start, x_t.clone(), t).into_scalar::<f32>()
    }

    fn loss(&self, start: usize, x_t: Tensor<3>, t: usize) -> Tensor<1> {
        let [b, _, frames] = x_t.dims();
        let root = self.model.predict(x_t, t, &self.cond).root.expect("a full model has a root head");
        let target = self.target.clone().slice([0..1, 0..ROOT_CHANNELS, start..start + frames]).repeat_dim(0, b);
        (root - target).powf_scalar(2.0).sum()
    }

    /// The correction of x̂0 for the window starting at frame `start`, at `(x_t, t)`.
    pub fn correction(&self, start: usize, x_t: &Tensor<3>, t: usize) -> Tensor<3> {
        let x = x_t.clone().autodiff().require_grad();
        let grads = self.loss(start, x.clone(), t).backward();
        let g = x.grad(&grads).expect("a gradient for x_t");
        (g * (-self.weight)).without_autodiff()
    }
}
