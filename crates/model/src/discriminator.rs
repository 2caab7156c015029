//! The discriminator D(x, r, f) of the global guidance (paper eq. 10), trained as an LSGAN.
//!
//! It reads rotations, root and contacts concatenated on channels, `[B, n_rot + 8, T]`, and
//! returns a score per stretch of frames, `[B, 1, T / 2^down]` (a 1-D PatchGAN). It is
//! unconditional, as the paper's D(x0, r, f) is: it judges whether the separately predicted parts
//! fit together into a natural clip, not whether the clip has the right labels. It has no
//! normalisation layers, so a sample's score never depends on the rest of its batch.

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::PaddingConfig1d;
use burn::prelude::*;
use burn::tensor::activation::leaky_relu;

use crate::blocks::conv3;
use crate::config::ModelConfig;
use crate::conv::conv1d;

const SLOPE: f64 = 0.2;

#[derive(Module, Debug)]
pub struct Discriminator {
    input: Conv1d,
    down: Vec<Conv1d>,
    output: Conv1d,
}

impl Discriminator {
    /// Channels `c, 2c, 4c, …`: a k=3 conv, then `down` k=3 stride-2 convs, each followed by
    /// LeakyReLU(0.2), then a k=3 conv to one score channel.
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        let c = config.training.disc.channels;
        let down = (0..config.training.disc.down)
            .map(|i| {
                Conv1dConfig::new(c << i, c << (i + 1), 3)
                    .with_stride(2)
                    .with_padding(PaddingConfig1d::Explicit(1, 1))
                    .init(device)
            })
            .collect();
        Self {
            input: conv3(config.disc_channels(), c, device),
            down,
            output: conv3(c << config.training.disc.down, 1, device),
        }
    }

    /// `[B, n_rot + n_root + n_contact, T]` → scores `[B, 1, T / 2^down]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let mut h = leaky_relu(conv1d(&self.input, x), SLOPE);
        for conv in &self.down {
            h = leaky_relu(conv1d(conv, h), SLOPE);
        }
        conv1d(&self.output, h)
    }
}
