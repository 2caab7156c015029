//! Convolutional building blocks of the 1-D U-Net. Tensors are `[B, C, T]`.

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig1d};
use burn::prelude::*;
use burn::tensor::activation::silu;

use crate::conv::conv1d;
use crate::norm::{group_norm_act, Activation};

/// A k=3, padding-1 convolution (keeps the length).
pub fn conv3(c_in: usize, c_out: usize, device: &Device) -> Conv1d {
    Conv1dConfig::new(c_in, c_out, 3).with_padding(PaddingConfig1d::Explicit(1, 1)).init(device)
}

/// Residual block: GN → SiLU → conv, then GN with a conditioning scale and shift
/// (`h·(1+scale) + shift`, "adaptive group norm" of Dhariwal & Nichol), SiLU → conv, plus a
/// 1×1-conv skip when the channel count changes.
#[derive(Module, Debug)]
pub struct ResBlock {
    norm1: GroupNorm,
    conv1: Conv1d,
    cond: Linear,
    norm2: GroupNorm,
    conv2: Conv1d,
    skip: Option<Conv1d>,
}

impl ResBlock {
    pub fn new(c_in: usize, c_out: usize, cond_dim: usize, groups: usize, device: &Device) -> Self {
        Self {
            norm1: GroupNormConfig::new(groups, c_in).init(device),
            conv1: conv3(c_in, c_out, device),
            cond: LinearConfig::new(cond_dim, 2 * c_out).init(device),
            norm2: GroupNormConfig::new(groups, c_out).init(device),
            conv2: conv3(c_out, c_out, device),
            skip: (c_in != c_out).then(|| Conv1dConfig::new(c_in, c_out, 1).init(device)),
        }
    }

    /// `x: [B, c_in, T]`, `cond: [B, cond_dim]` → `[B, c_out, T]`.
    pub fn forward(&self, x: Tensor<3>, cond: Tensor<2>) -> Tensor<3> {
        let h = conv1d(&self.conv1, group_norm_act(&self.norm1, x.clone(), None, Activation::Silu));
        let c_out = h.dims()[1];
        let ss = self.cond.forward(cond);
        let scale = ss.clone().narrow(1, 0, c_out);
        let shift = ss.narrow(1, c_out, c_out);
        let h = conv1d(&self.conv2, group_norm_act(&self.norm2, h, Some((scale, shift)), Activation::Silu));
        let skip = match &self.skip {
            Some(conv) => conv1d(conv, x),
            None => x,
        };
        h + skip
    }
}

/// Halves the length: a k=3 stride-2 convolution.
#[derive(Module, Debug)]
pub struct Downsample {
    conv: Conv1d,
}

impl Downsample {
    pub fn new(channels: usize, device: &Device) -> Self {
        Self {
            conv: Conv1dConfig::new(channels, channels, 3)
                .with_stride(2)
                .with_padding(PaddingConfig1d::Explicit(1, 1))
                .init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        conv1d(&self.conv, x)
    }
}

/// Doubles the length: nearest-neighbour repeat of every frame, then a k=3 convolution.
#[derive(Module, Debug)]
pub struct Upsample {
    conv: Conv1d,
}

impl Upsample {
    pub fn new(channels: usize, device: &Device) -> Self {
        Self { conv: conv3(channels, channels, device) }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        conv1d(&self.conv, upsample_nearest2(x))
    }
}

/// `[B, C, T] -> [B, C, 2T]` with frame `i` copied to `2i` and `2i + 1`.
pub fn upsample_nearest2(x: Tensor<3>) -> Tensor<3> {
    let [b, c, t] = x.dims();
    x.unsqueeze_dim::<4>(3).repeat_dim(3, 2).reshape([b, c, 2 * t])
}

/// A small output head on decoder features: GN → SiLU → conv → SiLU → conv.
#[derive(Module, Debug)]
pub struct Head {
    norm: GroupNorm,
    conv1: Conv1d,
    conv2: Conv1d,
}

impl Head {
    pub fn new(c_in: usize, hidden: usize, c_out: usize, groups: usize, device: &Device) -> Self {
        Self {
            norm: GroupNormConfig::new(groups, c_in).init(device),
            conv1: conv3(c_in, hidden, device),
            conv2: conv3(hidden, c_out, device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let h = conv1d(&self.conv1, group_norm_act(&self.norm, x, None, Activation::Silu));
        conv1d(&self.conv2, silu(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{autodiff, floats, t3};

    #[test]
    fn nearest_upsampling_repeats_each_frame() {
        let d = autodiff();
        let x = t3(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [1, 2, 3], &d);
        let up = floats(upsample_nearest2(x));
        assert_eq!(up, [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 5.0, 5.0, 6.0, 6.0]);
    }

    #[test]
    fn down_and_up_sampling_lengths() {
        let d = autodiff();
        let x = Tensor::<3>::zeros([2, 8, 32], &d);
        let down = Downsample::new(8, &d).forward(x.clone());
        assert_eq!(down.dims(), [2, 8, 16]);
        assert_eq!(Upsample::new(8, &d).forward(down).dims(), [2, 8, 32]);
        let block = ResBlock::new(8, 16, 12, 4, &d);
        let out = block.forward(x, Tensor::zeros([2, 12], &d));
        assert_eq!(out.dims(), [2, 16, 32]);
    }
}
