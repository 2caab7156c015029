//! The evaluation classifier: a small 1-D convolutional network over a normalised window's
//! rotation and root channels, `[B, C, T]` → logits, with a penultimate feature vector for FID,
//! diversity and multimodality.
//!
//! Layers: three k-wide convolutions (the last two with stride 2), each followed by GroupNorm and
//! SiLU; a mean over time; a linear layer with SiLU (the features); a linear output layer.
//! GroupNorm normalises each sample on its own, so a window's features never depend on the
//! other windows of its batch (BatchNorm would make FID depend on the batch composition).

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig1d};
use burn::prelude::*;
use burn::tensor::activation::silu;
use serde::{Deserialize, Serialize};

/// Sizes of a classifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassifierConfig {
    /// Input channels: rotations + root.
    pub channels: usize,
    pub classes: usize,
    /// Channels of the first convolution; the later two have twice as many.
    pub width: usize,
    /// Length of the penultimate feature vector.
    pub features: usize,
    pub groups: usize,
    pub kernel: usize,
}

impl ClassifierConfig {
    /// The sizes used for the reported figures: small enough to train in minutes on two cores.
    pub fn standard(channels: usize, classes: usize) -> Self {
        Self { channels, classes, width: 64, features: 128, groups: 8, kernel: 5 }
    }
}

#[derive(Module, Debug)]
pub struct Classifier {
    conv1: Conv1d,
    norm1: GroupNorm,
    conv2: Conv1d,
    norm2: GroupNorm,
    conv3: Conv1d,
    norm3: GroupNorm,
    feature: Linear,
    out: Linear,
}

fn conv(c_in: usize, c_out: usize, k: usize, stride: usize, device: &Device) -> Conv1d {
    Conv1dConfig::new(c_in, c_out, k)
        .with_stride(stride)
        .with_padding(PaddingConfig1d::Explicit(k / 2, k / 2))
        .init(device)
}

impl Classifier {
    pub fn new(c: &ClassifierConfig, device: &Device) -> Self {
        let wide = 2 * c.width;
        Self {
            conv1: conv(c.channels, c.width, c.kernel, 1, device),
            norm1: GroupNormConfig::new(c.groups, c.width).init(device),
            conv2: conv(c.width, wide, c.kernel, 2, device),
            norm2: GroupNormConfig::new(c.groups, wide).init(device),
            conv3: conv(wide, wide, c.kernel, 2, device),
            norm3: GroupNormConfig::new(c.groups, wide).init(device),
            feature: LinearConfig::new(wide, c.features).init(device),
            out: LinearConfig::new(c.features, c.classes).init(device),
        }
    }

    /// `[B, channels, T]` → the penultimate features `[B, features]`.
    pub fn features(&self, x: Tensor<3>) -> Tensor<2> {
        let h = silu(self.norm1.forward(self.conv1.forward(x)));
        let h = silu(self.norm2.forward(self.conv2.forward(h)));
        let h = silu(self.norm3.forward(self.conv3.forward(h)));
        let [b, c, _] = h.dims();
        silu(self.feature.forward(h.mean_dim(2).reshape([b, c])))
    }

    /// Features `[B, features]` → logits `[B, classes]`.
    pub fn logits(&self, features: Tensor<2>) -> Tensor<2> {
        self.out.forward(features)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_batch_independence() {
        let device = Device::flex();
        let config = ClassifierConfig { channels: 6, classes: 3, width: 8, features: 16, groups: 4, kernel: 5 };
        let net = Classifier::new(&config, &device);
        let x = Tensor::<3>::random([4, 6, 32], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
        let f = net.features(x.clone());
        assert_eq!(f.dims(), [4, 16]);
        assert_eq!(net.logits(f.clone()).dims(), [4, 3]);
        // A window's features are the same alone as in a batch: no batch-dependent layer.
        let alone = net.features(x.slice([1..2, 0..6, 0..32]));
        let all: Vec<f32> = f.slice([1..2, 0..16]).into_data().try_into_vec().unwrap();
        let one: Vec<f32> = alone.into_data().try_into_vec().unwrap();
        for (a, b) in all.iter().zip(&one) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }
}
