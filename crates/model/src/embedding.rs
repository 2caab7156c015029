//! The conditioning vector: timestep features through an MLP, plus content and style embeddings.
//!
//! Content and style tables have one extra "none" row (index `n_contents` / `n_styles`) that
//! condition dropout trains, so classifier-free guidance can ask for "no label". Rows can also
//! be blended with weights, which is how style mixing feeds the network.

use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::silu;

/// Sinusoidal features of integer timesteps, `[B] -> [B, dim]`: `[sin(t f_i), cos(t f_i)]` with
/// `f_i = 10000^(-i / (dim/2))`, as in the Transformer and DDPM.
pub fn timestep_features(t: Tensor<1, Int>, dim: usize) -> Tensor<2> {
    let half = dim / 2;
    let device = t.device();
    let freqs: Vec<f32> = (0..half).map(|i| (-(10000f64.ln()) * i as f64 / half as f64).exp() as f32).collect();
    let freqs = Tensor::<1>::from_floats(freqs.as_slice(), &device).unsqueeze_dim::<2>(0);
    let angles = t.float().unsqueeze_dim::<2>(1).mul(freqs);
    Tensor::cat(vec![angles.clone().sin(), angles.cos()], 1)
}

/// Time MLP and label tables; its output goes (after SiLU) into every residual block.
#[derive(Module, Debug)]
pub struct Conditioning {
    time_in: Linear,
    time_out: Linear,
    content: Embedding,
    style: Embedding,
    time_embed_dim: usize,
}

impl Conditioning {
    pub fn new(time_embed_dim: usize, cond_dim: usize, n_contents: usize, n_styles: usize, device: &Device) -> Self {
        Self {
            time_in: LinearConfig::new(time_embed_dim, cond_dim).init(device),
            time_out: LinearConfig::new(cond_dim, cond_dim).init(device),
            content: EmbeddingConfig::new(n_contents + 1, cond_dim).init(device),
            style: EmbeddingConfig::new(n_styles + 1, cond_dim).init(device),
            time_embed_dim,
        }
    }

    /// Conditioning from label indices (`n_contents` / `n_styles` mean "none"): `[B, cond_dim]`.
    pub fn forward(&self, t: Tensor<1, Int>, content: Tensor<1, Int>, style: Tensor<1, Int>) -> Tensor<2> {
        let c = self.content.weight.val().select(0, content);
        let s = self.style.weight.val().select(0, style);
        self.combine(t, c, s)
    }

    /// Conditioning from blends of table rows: `content_weights` is `[B, n_contents + 1]`,
    /// `style_weights` `[B, n_styles + 1]`; a one-hot row gives the same as `forward`.
    pub fn forward_weighted(
        &self,
        t: Tensor<1, Int>,
        content_weights: Tensor<2>,
        style_weights: Tensor<2>,
    ) -> Tensor<2> {
        let c = content_weights.matmul(self.content.weight.val());
        let s = style_weights.matmul(self.style.weight.val());
        self.combine(t, c, s)
    }

    /// The same conditioning over another label vocabulary: new row `i` of each table is old row
    /// `rows[i]` (the last entry is the new "none" row). Used to warm-start a model on a dataset
    /// that gained (or lost) labels.
    pub fn remap_labels(self, content_rows: &[usize], style_rows: &[usize]) -> Self {
        let remap = |table: Embedding, rows: &[usize]| {
            let device = table.weight.device();
            let rows: Vec<i64> = rows.iter().map(|&r| r as i64).collect();
            let weight = table.weight.val().select(0, Tensor::<1, Int>::from_ints(rows.as_slice(), &device)).detach();
            Embedding { weight: burn::module::Param::from_tensor(weight) }
        };
        Self { content: remap(self.content, content_rows), style: remap(self.style, style_rows), ..self }
    }

    fn combine(&self, t: Tensor<1, Int>, content: Tensor<2>, style: Tensor<2>) -> Tensor<2> {
        let time = timestep_features(t, self.time_embed_dim);
        let time = self.time_out.forward(silu(self.time_in.forward(time)));
        silu(time + content + style)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, floats, plain};

    #[test]
    fn sinusoidal_features_by_hand() {
        let d = plain();
        let f = floats(timestep_features(Tensor::from_ints([0, 1, 100], &d), 4));
        // dim 4: frequencies 1 and 10000^(-1/2) = 0.01; layout [sin f0, sin f1, cos f0, cos f1].
        let expect = [
            0.0,
            0.0,
            1.0,
            1.0, //
            1f32.sin(),
            0.01f32.sin(),
            1f32.cos(),
            0.01f32.cos(), //
            100f32.sin(),
            1f32.sin(),
            100f32.cos(),
            1f32.cos(),
        ];
        assert_close(&f, &expect, 1e-5);
    }
}
