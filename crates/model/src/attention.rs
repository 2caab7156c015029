//! Self-attention over time at the U-Net's low resolutions.

use burn::nn::attention::{MultiHeadAttention, MultiHeadAttentionConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear};
use burn::prelude::*;
use burn::tensor::activation::softmax;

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
        x + self.self_attention(h).swap_dims(1, 2)
    }

    /// burn's `MultiHeadAttention::forward` on `[B, T, C]` without masks or dropout, with the
    /// four projections applied to the frames as one `[B·T, C]` matrix: burn's `Linear` on a 3-D
    /// input runs one thin product per clip (`T` = 8 rows at the lowest level), which made
    /// attention a tenth of a sampling step on the CPU.
    fn self_attention(&self, h: Tensor<3>) -> Tensor<3> {
        let [batch, frames, channels] = h.dims();
        let heads = self.mha.n_heads;
        let per_head = channels / heads;
        let rows = h.reshape([batch * frames, channels]);
        let project =
            |linear: &Linear| linear.forward(rows.clone()).reshape([batch, frames, heads, per_head]).swap_dims(1, 2);
        let (query, key, value) = (project(&self.mha.query), project(&self.mha.key), project(&self.mha.value));
        let scores = query.matmul(key.transpose()).div_scalar((per_head as f32).sqrt());
        let context = softmax(scores, 3).matmul(value).swap_dims(1, 2).reshape([batch * frames, channels]);
        self.mha.output.forward(context).reshape([batch, frames, channels])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::attention::MhaInput;
    use burn::tensor::Distribution;

    #[test]
    fn self_attention_equals_burns_multi_head_attention() {
        let device = Device::flex();
        let (block, h) = crate::seeding::seeded(&device, 5, || {
            let block = AttentionBlock::new(16, 4, 4, &device);
            (block, Tensor::<3>::random([3, 8, 16], Distribution::Normal(0.0, 1.0), &device))
        });
        let ours = block.self_attention(h.clone()).into_data().try_to_vec::<f32>().unwrap();
        let burns = block.mha.forward(MhaInput::self_attn(h)).context.into_data().try_to_vec::<f32>().unwrap();
        let worst = ours.iter().zip(&burns).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(worst < 1e-5, "differs by {worst}");
    }
}
