//! The denoiser: a 1-D U-Net over time whose channels are the motion features (paper §3.3).
//!
//! Encoder: an input conv, then per level `res_blocks` residual blocks (each followed by
//! self-attention on the attended levels) and a stride-2 downsample between levels; the lowest
//! level's blocks act as the bottleneck. Decoder: per level from the second-lowest up, nearest ×2
//! upsample + conv, concatenation with the encoder's output at that level, then residual blocks.
//! Outputs come from the decoder's last features: the diffusion's prediction target (ε, x0 or v;
//! the network knows nothing of the schedule) through GN → conv (zero-initialised; or GN → SiLU →
//! conv for older files), and, for the full model, the root r̂ and the contact probabilities f̂
//! (sigmoid) through their own small heads. Under `diffuse_root` the root channels are diffused
//! too: the root head's output is then the prediction on them, appended to the rotations'.

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Initializer, PaddingConfig1d};
use burn::prelude::*;
use burn::tensor::activation::sigmoid;

use crate::attention::AttentionBlock;
use crate::blocks::{conv3, Downsample, Head, ResBlock, Upsample};
use crate::config::ModelConfig;
use crate::conv::conv1d;
use crate::embedding::Conditioning;
use crate::norm::{group_norm_act, Activation};

/// What one forward pass predicts, all `[B, C, T]`.
#[derive(Debug, Clone)]
pub struct ModelOutput {
    /// The raw prediction on the diffused channels (`config.diffused_channels()`): what it means
    /// is the diffusion's choice (`Diffusion::interpret`).
    pub pred: Tensor<3>,
    /// Normalised root channels r̂ (`n_root`); `None` for the baselines, which have no heads.
    pub root: Option<Tensor<3>>,
    /// Contact probabilities f̂ in (0, 1) (`n_contact`); `None` for the baselines.
    pub contacts: Option<Tensor<3>>,
}

/// Whether a forward pass runs the root and contact heads. A sampler reads them only at its last
/// step (and path guidance at its own passes), so its other steps skip their convolutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heads {
    Predict,
    Skip,
}

/// The residual blocks of one level, each optionally followed by attention.
#[derive(Module, Debug)]
pub struct Level {
    blocks: Vec<ResBlock>,
    attention: Vec<AttentionBlock>,
}

impl Level {
    fn forward(&self, mut h: Tensor<3>, cond: &Tensor<2>) -> Tensor<3> {
        for (i, block) in self.blocks.iter().enumerate() {
            h = block.forward(h, cond.clone());
            if let Some(attn) = self.attention.get(i) {
                h = attn.forward(h);
            }
        }
        h
    }
}

/// The multi-task denoiser. Build with [`Model::new`]; all sizes come from the config.
#[derive(Module, Debug)]
pub struct Model {
    cond: Conditioning,
    input: Conv1d,
    encoder: Vec<Level>,
    downsample: Vec<Downsample>,
    /// Decoder levels from the second-lowest resolution up to the full one.
    decoder: Vec<Level>,
    upsample: Vec<Upsample>,
    out_norm: GroupNorm,
    out_conv: Conv1d,
    root_head: Option<Head>,
    contact_head: Option<Head>,
    /// GN → conv instead of GN → SiLU → conv (`NetConfig::linear_output`).
    linear_output: bool,
    /// The root head predicts the diffused root channels (`NetworkConfig::diffuse_root`).
    diffuse_root: bool,
    n_contents: usize,
    n_styles: usize,
    frame_multiple: usize,
}

impl Model {
    /// Builds the network the config's variant trains. Parameters are initialised lazily by
    /// burn; call [`crate::init_params`] right after seeding for a reproducible init.
    ///
    /// Panics if the config is invalid (`ModelConfig::validate` says why).
    pub fn new(config: &ModelConfig, device: &Device) -> Self {
        if let Err(e) = config.validate() {
            panic!("{e}");
        }
        let net = &config.network.net;
        let ch: Vec<usize> = net.channel_mult.iter().map(|m| m * net.base_channels).collect();
        let levels = ch.len();
        let n_in = config.diffused_channels();
        // Under `diffuse_root` the root head predicts the last channels; the conv the rest.
        let n_out = if config.network.diffuse_root { config.network.n_rot } else { n_in };
        let attended = |l: usize| net.attention_levels.contains(&l);
        let level = |l: usize, c_in: usize| {
            let blocks = (0..net.res_blocks)
                .map(|i| {
                    let c = if i == 0 { c_in } else { ch[l] };
                    ResBlock::new(c, ch[l], net.cond_dim, net.groups, device)
                })
                .collect();
            let attention = if attended(l) {
                (0..net.res_blocks).map(|_| AttentionBlock::new(ch[l], net.heads, net.groups, device)).collect()
            } else {
                vec![]
            };
            Level { blocks, attention }
        };

        let encoder = (0..levels).map(|l| level(l, if l == 0 { ch[0] } else { ch[l - 1] })).collect();
        let downsample = (0..levels - 1).map(|l| Downsample::new(ch[l], device)).collect();
        // Decoder level l reads the upsampled level l+1 concatenated with encoder level l.
        let decoder = (0..levels - 1).rev().map(|l| level(l, ch[l + 1] + ch[l])).collect();
        let upsample = (0..levels - 1).rev().map(|l| Upsample::new(ch[l + 1], device)).collect();

        let heads = config.has_heads();
        let head = |c_out: usize| heads.then(|| Head::new(ch[0], net.head_channels, c_out, net.groups, device));
        Self {
            cond: Conditioning::new(
                net.time_embed_dim,
                net.cond_dim,
                config.network.n_contents,
                config.network.n_styles,
                device,
            ),
            input: conv3(n_in, ch[0], device),
            encoder,
            downsample,
            decoder,
            upsample,
            out_norm: GroupNormConfig::new(net.groups, ch[0]).init(device),
            out_conv: if net.linear_output {
                Conv1dConfig::new(ch[0], n_out, 3)
                    .with_padding(PaddingConfig1d::Explicit(1, 1))
                    .with_initializer(Initializer::Zeros)
                    .init(device)
            } else {
                conv3(ch[0], n_out, device)
            },
            root_head: head(config.network.n_root),
            contact_head: head(config.network.n_contact),
            linear_output: net.linear_output,
            diffuse_root: config.network.diffuse_root,
            n_contents: config.network.n_contents,
            n_styles: config.network.n_styles,
            frame_multiple: 1 << (levels - 1),
        }
    }

    /// Predicts from label indices: `x_t [B, C, T]`, `t [B]` in `0..steps`, `content [B]` in
    /// `0..=n_contents` and `style [B]` in `0..=n_styles` (the last index is "none").
    pub fn forward(
        &self,
        x_t: Tensor<3>,
        t: Tensor<1, Int>,
        content: Tensor<1, Int>,
        style: Tensor<1, Int>,
    ) -> ModelOutput {
        let cond = self.cond.forward(t, content, style);
        self.forward_cond(x_t, cond, Heads::Predict)
    }

    /// Predicts from blended style-table rows (style mixing): `style_weights [B, n_styles + 1]`,
    /// e.g. `0.5·proud + 0.5·old`. A one-hot row equals [`Model::forward`] with that index.
    pub fn forward_with_style_weights(
        &self,
        x_t: Tensor<3>,
        t: Tensor<1, Int>,
        content: Tensor<1, Int>,
        style_weights: Tensor<2>,
    ) -> ModelOutput {
        self.forward_weighted(x_t, t, content, style_weights, Heads::Predict)
    }

    /// [`Model::forward_with_style_weights`], with the heads run or skipped (`contacts` is then
    /// `None`, and `root` too unless it is diffused).
    pub fn forward_weighted(
        &self,
        x_t: Tensor<3>,
        t: Tensor<1, Int>,
        content: Tensor<1, Int>,
        style_weights: Tensor<2>,
        heads: Heads,
    ) -> ModelOutput {
        let content_weights = one_hot(content, self.n_contents + 1);
        let cond = self.cond.forward_weighted(t, content_weights, style_weights);
        self.forward_cond(x_t, cond, heads)
    }

    /// The same network over another label vocabulary: new content `i` starts from old row
    /// `content_rows[i]`, and likewise for styles; each list ends with the row the new "none"
    /// takes (normally the old "none"). Everything but the two label tables is kept.
    pub fn remap_labels(self, content_rows: &[usize], style_rows: &[usize]) -> Self {
        assert!(!content_rows.is_empty() && !style_rows.is_empty(), "each vocabulary keeps its none row");
        Self {
            n_contents: content_rows.len() - 1,
            n_styles: style_rows.len() - 1,
            cond: self.cond.remap_labels(content_rows, style_rows),
            ..self
        }
    }

    /// The same network reading `n_root` more input channels, the root diffused beside the
    /// rotations (`NetworkConfig::diffuse_root`): the input conv gains zero weights for them, so
    /// the warm-started network first predicts exactly what it did, whatever the noisy root.
    pub fn with_diffused_root(self, n_root: usize) -> Self {
        assert!(!self.diffuse_root && self.root_head.is_some(), "a full model whose root is not diffused yet");
        let weight = self.input.weight.val();
        let [c_out, _, k] = weight.dims();
        let zeros = Tensor::<3>::zeros([c_out, n_root, k], &weight.device());
        let weight = Tensor::cat(vec![weight, zeros], 1).detach();
        let input = Conv1d { weight: burn::module::Param::from_tensor(weight), ..self.input };
        Self { input, diffuse_root: true, ..self }
    }

    /// The same network with its prediction negated (the output conv's weights and bias), for a
    /// warm start between the x0 and v targets: where the noise dominates, v = √ᾱ·ε − √(1−ᾱ)·x0
    /// is −x0, so an x0 network's output negated is already the v network's there (EDM's
    /// preconditioning with unit data deviation), and the other way round.
    pub fn with_negated_prediction(self) -> Self {
        let weight = self.out_conv.weight.val().neg().detach();
        let bias = self.out_conv.bias.map(|b| burn::module::Param::from_tensor(b.val().neg().detach()));
        let out_conv = Conv1d { weight: burn::module::Param::from_tensor(weight), bias, ..self.out_conv };
        Self { out_conv, ..self }
    }

    /// Label rows: `n_contents + 1` content rows and `n_styles + 1` style rows.
    pub fn label_rows(&self) -> (usize, usize) {
        (self.n_contents + 1, self.n_styles + 1)
    }

    fn forward_cond(&self, x_t: Tensor<3>, cond: Tensor<2>, heads: Heads) -> ModelOutput {
        let frames = x_t.dims()[2];
        assert!(
            frames.is_multiple_of(self.frame_multiple),
            "clip length {frames} is not a multiple of {}",
            self.frame_multiple
        );
        let mut h = conv1d(&self.input, x_t);
        let mut skips = Vec::with_capacity(self.encoder.len());
        for (l, level) in self.encoder.iter().enumerate() {
            h = level.forward(h, &cond);
            if let Some(down) = self.downsample.get(l) {
                skips.push(h.clone());
                h = down.forward(h);
            }
        }
        for (level, up) in self.decoder.iter().zip(&self.upsample) {
            let skip = skips.pop().expect("one skip per decoder level");
            h = Tensor::cat(vec![up.forward(h), skip], 1);
            h = level.forward(h, &cond);
        }
        let act = if self.linear_output { Activation::Identity } else { Activation::Silu };
        let mut pred = conv1d(&self.out_conv, group_norm_act(&self.out_norm, h.clone(), None, act));
        let wanted = heads == Heads::Predict;
        // A diffused root is part of the prediction, so its head runs at every step.
        let root = self.root_head.as_ref().filter(|_| wanted || self.diffuse_root).map(|head| head.forward(h.clone()));
        if let (true, Some(root)) = (self.diffuse_root, &root) {
            pred = Tensor::cat(vec![pred, root.clone()], 1);
        }
        let contacts = self.contact_head.as_ref().filter(|_| wanted).map(|head| sigmoid(head.forward(h)));
        ModelOutput { pred, root, contacts }
    }
}

/// `[B]` indices → `[B, n]` one-hot rows.
pub fn one_hot(indices: Tensor<1, Int>, n: usize) -> Tensor<2> {
    let device = indices.device();
    let b = indices.dims()[0];
    let columns = Tensor::<1, Int>::arange(0..n as i64, &device).unsqueeze_dim::<2>(0);
    indices.unsqueeze_dim::<2>(1).expand([b, n]).equal(columns.expand([b, n])).float()
}
