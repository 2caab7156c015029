//! What a sampler needs from a network: one prediction per step under given conditions. The
//! trait lets the sampler tests run on a toy ε-model with a closed form.

use burn::prelude::*;
use stylemotion_model::shards::forward_in_shards;
use stylemotion_model::{Heads, Model, ModelOutput};

/// Per-sample conditions: a content index (`n_contents` = "none") and a row of style weights over
/// the `n_styles + 1` style rows (one-hot for a single style; a blend for style mixing).
#[derive(Clone, Debug, PartialEq)]
pub struct Conditions {
    pub content: Vec<usize>,
    pub style_weights: Vec<Vec<f32>>,
}

impl Conditions {
    pub fn batch(&self) -> usize {
        self.content.len()
    }

    /// The same conditions for every one of `n` samples.
    pub fn repeat(content: usize, style_weights: Vec<f32>, n: usize) -> Self {
        Self { content: vec![content; n], style_weights: vec![style_weights; n] }
    }

    /// Content and style both "none": the unconditional model of classifier-free guidance.
    pub fn unconditional(&self, none_content: usize) -> Self {
        let rows = self.style_weights.first().map_or(0, Vec::len);
        let mut none_style = vec![0.0; rows];
        if let Some(last) = none_style.last_mut() {
            *last = 1.0;
        }
        Self::repeat(none_content, none_style, self.batch())
    }

    /// The same contents with style "none": the content-only branch of separated guidance.
    pub fn without_style(&self) -> Self {
        let mut out = self.clone();
        for row in &mut out.style_weights {
            row.iter_mut().for_each(|w| *w = 0.0);
            if let Some(last) = row.last_mut() {
                *last = 1.0;
            }
        }
        out
    }

    /// Samples `range` of the batch.
    pub fn range(&self, range: std::ops::Range<usize>) -> Self {
        Self { content: self.content[range.clone()].to_vec(), style_weights: self.style_weights[range].to_vec() }
    }

    /// `self` then `other`, as one batch.
    pub fn concat(&self, other: &Self) -> Self {
        let mut out = self.clone();
        out.content.extend_from_slice(&other.content);
        out.style_weights.extend(other.style_weights.iter().cloned());
        out
    }
}

/// A network that predicts from `x_t [B, C, T]` at one timestep `t` for every sample.
pub trait Denoiser {
    /// The prediction, with the root and contact heads run or skipped (`None` then).
    fn predict_with(&self, x_t: Tensor<3>, t: usize, cond: &Conditions, heads: Heads) -> ModelOutput;

    /// The prediction with the heads.
    fn predict(&self, x_t: Tensor<3>, t: usize, cond: &Conditions) -> ModelOutput {
        self.predict_with(x_t, t, cond, Heads::Predict)
    }

    /// The content index that means "none".
    fn none_content(&self) -> usize;
}

impl Denoiser for Model {
    fn predict_with(&self, x_t: Tensor<3>, t: usize, cond: &Conditions, heads: Heads) -> ModelOutput {
        let device = x_t.device();
        let b = cond.batch();
        let rows = cond.style_weights.first().map_or(0, Vec::len);
        let flat: Vec<f32> = cond.style_weights.iter().flatten().copied().collect();
        let style = Tensor::<2>::from_data(TensorData::new(flat, [b, rows]), &device);
        let content: Vec<i64> = cond.content.iter().map(|&c| c as i64).collect();
        let content = Tensor::<1, Int>::from_data(TensorData::new(content, [b]), &device);
        let t = Tensor::<1, Int>::from_data(TensorData::new(vec![t as i64; b], [b]), &device);
        if device.is_autodiff() {
            // Gradients through the network (path guidance) want one graph.
            return self.forward_weighted(x_t, t, content, style, heads);
        }
        forward_in_shards(b, |r| {
            let (start, len) = (r.start, r.len());
            self.forward_weighted(
                x_t.clone().narrow(0, start, len),
                t.clone().narrow(0, start, len),
                content.clone().narrow(0, start, len),
                style.clone().narrow(0, start, len),
                heads,
            )
        })
    }

    fn none_content(&self) -> usize {
        self.label_rows().0 - 1
    }
}
