//! Self-attention over time at the U-Net's low resolutions.

use burn::nn::attention::{MhaInput, MultiHeadAttention, MultiHeadAttentionConfig};
use burn::nn::{GroupNorm, GroupNormConfig};
use burn::prelude::*;

use crate::norm::{group_norm_act, Activation};

/// GN → multi-head self-attention over frames → residual add. `[B, C, T] -> [B, C, T]`.
#[derive(Module, Debug)]
pub struct AttentionBlock {
    norm: GroupNorm,
    mha: MultiHeadAttention,
}

impl AttentionBlock {
    pub fn new(channels: usize, heads: usize, groups: usize, device: &Device) -> Self {
        Self {
            norm: GroupNormConfig::new(groups, channels).init(device),
            // burn's default attention dropout is 0.1; the model has no dropout anywhere.
            mha: MultiHeadAttentionConfig::new(channels, heads).with_dropout(0.0).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let h = group_norm_act(&self.norm, x.clone(), None, Activation::Identity).swap_dims(1, 2);
        let h = self.mha.forward(MhaInput::self_attn(h)).context;
        x + h.swap_dims(1, 2)
    }
}
