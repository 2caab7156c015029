//! GroupNorm, the conditioning's scale and shift and SiLU as one operation with its own backward.
//!
//! Written with burn's tensor ops, `silu(GN(x)·(1 + scale) + shift)` is a dozen element-wise
//! operations forward (reshape, two means, subtract, square, sqrt, divide, γ, β, scale, shift,
//! sigmoid, multiply) and more backward, each a fresh single-threaded pass over the activations
//! with its own allocation: about a fifth of a training step on the CPU (docs/performance.md).
//! Here the forward is two passes (statistics, output) and the backward two (sums, input
//! gradient), parallel over the batch.
//!
//! [`group_norm_act`] takes this path on the flex device with f32 tensors, and burn's `GroupNorm`
//! followed by the same ops elsewhere (GPU backends fuse their own) or when [`set_norm_path`]
//! chose burn's, for comparisons.

use std::sync::atomic::{AtomicBool, Ordering};

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::autodiff::Autodiff;
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Backend, Dispatch, Flex, TensorMetadata};
use burn::nn::GroupNorm;
use burn::prelude::*;
use burn::tensor::activation::silu;
use burn::tensor::{DType, TensorData};
use rayon::prelude::*;

/// Which GroupNorm the network runs on the CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormPath {
    /// One fused operation with its own backward (the default).
    Fused,
    /// burn's `GroupNorm` and separate element-wise ops, for benchmarks against the old path.
    Burn,
}

impl NormPath {
    /// The name benchmarks print and parse.
    pub fn name(self) -> &'static str {
        match self {
            NormPath::Fused => "fused",
            NormPath::Burn => "burn",
        }
    }
}

impl std::str::FromStr for NormPath {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fused" => Ok(NormPath::Fused),
            "burn" => Ok(NormPath::Burn),
            other => Err(format!("unknown path `{other}` (fused, burn)")),
        }
    }
}

static BURN_NORM: AtomicBool = AtomicBool::new(false);

/// Chooses the GroupNorm for the whole process (benchmarks compare the two in one binary).
pub fn set_norm_path(path: NormPath) {
    BURN_NORM.store(path == NormPath::Burn, Ordering::Relaxed);
}

pub fn norm_path() -> NormPath {
    if BURN_NORM.load(Ordering::Relaxed) {
        NormPath::Burn
    } else {
        NormPath::Fused
    }
}

/// What follows the normalisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    Silu,
    Identity,
}

/// `act(norm(x) · (1 + scale) + shift)` for `x [B, C, T]`; `modulation` is `(scale, shift)`, each
/// `[B, C]`, or `None` for a plain GroupNorm.
pub fn group_norm_act(
    norm: &GroupNorm,
    x: Tensor<3>,
    modulation: Option<(Tensor<2>, Tensor<2>)>,
    act: Activation,
) -> Tensor<3> {
    group_norm_act_on(norm, x, modulation, act, norm_path())
}

/// [`group_norm_act`] on the given path (tests compare the two without touching the process's
/// choice).
fn group_norm_act_on(
    norm: &GroupNorm,
    x: Tensor<3>,
    modulation: Option<(Tensor<2>, Tensor<2>)>,
    act: Activation,
    path: NormPath,
) -> Tensor<3> {
    let fused = path == NormPath::Fused && x.device() == Device::flex() && x.dtype() == DType::F32;
    match (&norm.gamma, &norm.beta) {
        (Some(gamma), Some(beta)) if fused => {
            let [batch, channels, _] = x.dims();
            let (scale, shift) = match modulation {
                Some(pair) => pair,
                None => {
                    let zeros = Tensor::<2>::zeros([batch, channels], &x.device());
                    (zeros.clone(), zeros)
                }
            };
            let out = <Dispatch as FusedGroupNorm>::group_norm_act(
                x.into_dispatch(),
                gamma.val().into_dispatch(),
                beta.val().into_dispatch(),
                scale.into_dispatch(),
                shift.into_dispatch(),
                norm.num_groups,
                norm.epsilon as f32,
                act == Activation::Silu,
            );
            Tensor::from_dispatch(out)
        }
        _ => {
            let mut h = norm.forward(x);
            if let Some((scale, shift)) = modulation {
                h = h * (scale.unsqueeze_dim::<3>(2) + 1.0) + shift.unsqueeze_dim::<3>(2);
            }
            match act {
                Activation::Silu => silu(h),
                Activation::Identity => h,
            }
        }
    }
}

/// GroupNorm with γ, β, a per-clip scale and shift and an optional SiLU, as one operation.
#[backend_extension(Flex, Autodiff)]
pub trait FusedGroupNorm: Backend {
    /// `x [B, C, T]`, `gamma`/`beta [C]`, `scale`/`shift [B, C]` → `[B, C, T]`.
    #[allow(clippy::too_many_arguments)]
    fn group_norm_act(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        scale: FloatTensor<Self>,
        shift: FloatTensor<Self>,
        groups: usize,
        epsilon: f32,
        silu: bool,
    ) -> FloatTensor<Self>;
}

/// The forward and backward kernels of the fused GroupNorm on one backend.
pub trait GroupNormKernels: Backend {
    /// The output and the per-(clip, group) `[mean, 1/σ]` statistics `[B, G, 2]`.
    fn group_norm_act_forward(inputs: NormInputs<Self>, shape: NormShape) -> (FloatTensor<Self>, FloatTensor<Self>);

    /// Gradients of x, γ, β, scale and shift from the output gradient.
    fn group_norm_act_backward(
        inputs: NormInputs<Self>,
        stats: FloatTensor<Self>,
        output_grad: FloatTensor<Self>,
        shape: NormShape,
    ) -> [FloatTensor<Self>; 5];
}

/// The tensors one fused GroupNorm reads.
#[derive(Debug, Clone)]
pub struct NormInputs<B: Backend> {
    pub x: FloatTensor<B>,
    pub gamma: FloatTensor<B>,
    pub beta: FloatTensor<B>,
    pub scale: FloatTensor<B>,
    pub shift: FloatTensor<B>,
}

/// Groups, ε and the activation of one fused GroupNorm.
#[derive(Debug, Clone, Copy)]
pub struct NormShape {
    pub groups: usize,
    pub epsilon: f32,
    pub silu: bool,
}

impl FusedGroupNorm for Flex {
    fn group_norm_act(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        scale: FloatTensor<Self>,
        shift: FloatTensor<Self>,
        groups: usize,
        epsilon: f32,
        silu: bool,
    ) -> FloatTensor<Self> {
        let inputs = NormInputs { x, gamma, beta, scale, shift };
        Self::group_norm_act_forward(inputs, NormShape { groups, epsilon, silu }).0
    }
}

impl<B: GroupNormKernels, C: CheckpointStrategy> FusedGroupNorm for Autodiff<B, C> {
    fn group_norm_act(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        scale: FloatTensor<Self>,
        shift: FloatTensor<Self>,
        groups: usize,
        epsilon: f32,
        silu: bool,
    ) -> FloatTensor<Self> {
        let shape = NormShape { groups, epsilon, silu };
        let nodes = [x.node(), gamma.node(), beta.node(), scale.node(), shift.node()];
        let inputs = NormInputs {
            x: x.into_primitive(),
            gamma: gamma.into_primitive(),
            beta: beta.into_primitive(),
            scale: scale.into_primitive(),
            shift: shift.into_primitive(),
        };
        match GroupNormBackward.prepare::<C>(nodes).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let (out, stats) = B::group_norm_act_forward(inputs.clone(), shape);
                prep.finish((inputs, stats, shape), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::group_norm_act_forward(inputs, shape).0),
        }
    }
}

#[derive(Debug)]
struct GroupNormBackward;

impl<B: GroupNormKernels> Backward<B, 5> for GroupNormBackward {
    type State = (NormInputs<B>, FloatTensor<B>, NormShape);

    fn backward(self, ops: Ops<Self::State, 5>, grads: &mut Gradients, _checkpointer: &mut Checkpointer) {
        let grad = grads.consume::<B>(&ops.node);
        let (inputs, stats, shape) = ops.state;
        let input_grads = B::group_norm_act_backward(inputs, stats, grad, shape);
        for (node, g) in ops.parents.into_iter().zip(input_grads) {
            if let Some(node) = node {
                grads.register::<B>(node.id, g);
            }
        }
    }
}

/// Sizes of one call, read off `x [B, C, T]`.
#[derive(Clone, Copy)]
struct Dims {
    batch: usize,
    channels: usize,
    frames: usize,
    groups: usize,
}

impl Dims {
    fn of(x: &FloatTensor<Flex>, groups: usize) -> Self {
        let [batch, channels, frames] = x.shape().dims::<3>();
        assert!(groups > 0 && channels.is_multiple_of(groups), "{channels} channels in {groups} groups");
        Self { batch, channels, frames, groups }
    }

    /// Channels per group.
    fn per_group(&self) -> usize {
        self.channels / self.groups
    }
}

/// `t` as a slice; `t` must be contiguous (`to_contiguous` copies only when it is not).
fn slice(t: &FloatTensor<Flex>) -> &[f32] {
    t.as_slice::<f32>().expect("a contiguous f32 tensor")
}

fn tensor(values: Vec<f32>, shape: impl Into<Shape>) -> FloatTensor<Flex> {
    burn::backend::flex::FlexTensor::from_data(TensorData::new(values, shape.into()))
}

/// The logistic function through [`exp`].
#[inline(always)]
fn sigmoid(u: f32) -> f32 {
    1.0 / (1.0 + exp(-u))
}

/// `e^x` to about 1e-7 relative error, branch-free so that loops over it vectorise (the
/// library's `expf` is a scalar call and was a quarter of this operation's time): `2^n · e^f`
/// with `n = round(x / ln 2)`, `f = x − n ln 2` in ±ln 2 / 2 (ln 2 split in two for exactness)
/// and `e^f` by its Taylor series to degree 7 (truncation error below 1e-8 there). Inputs are
/// clamped to where `e^x` is a normal f32.
#[inline(always)]
fn exp(x: f32) -> f32 {
    let x = clamp_exponent(x);
    let shifted = x * std::f32::consts::LOG2_E + ROUND;
    let n = shifted - ROUND;
    let f = x - n * LN2_HI - n * LN2_LO;
    let mut p = 1.0 / 5040.0;
    for c in [1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0] {
        p = p * f + c;
    }
    p * two_to(shifted)
}

/// ln 2 split in two for an exact `x − n ln 2`.
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// Adding 1.5 · 2^23 rounds to the nearest integer in plain SSE2 arithmetic and leaves that
/// integer in the low mantissa bits (`round`/`floor` are library calls on the baseline x86-64
/// target, and a float-to-int cast checks for overflow), so 2^n is built from the bits.
const ROUND: f32 = 12_582_912.0;

/// `x` clamped to where `e^x` is a normal f32.
#[inline(always)]
fn clamp_exponent(x: f32) -> f32 {
    // max/min rather than clamp: they compile to single min/max instructions, clamp's NaN
    // handling to compares and blends.
    #[allow(clippy::manual_clamp)]
    x.max(-87.0).min(88.0)
}

/// 2^n from `shifted = x·log2(e) + ROUND`, whose low mantissa bits hold n.
#[inline(always)]
fn two_to(shifted: f32) -> f32 {
    f32::from_bits(shifted.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(127) << 23)
}

/// [`exp`] with fused multiply-adds, and its polynomial by Estrin's scheme (three dependent
/// steps instead of Horner's seven), for the AVX2 + FMA build: the same approximation, rounded
/// differently (within the same 3e-7, tested). On this project's CPU it runs SiLU in 0.6 of the
/// time of the Horner form.
#[inline(always)]
fn exp_fused(x: f32) -> f32 {
    let x = clamp_exponent(x);
    let shifted = x.mul_add(std::f32::consts::LOG2_E, ROUND);
    let n = shifted - ROUND;
    let f = (-n).mul_add(LN2_LO, (-n).mul_add(LN2_HI, x));
    let (f2, f4) = (f * f, f * f * f * f);
    let low = f2.mul_add(f.mul_add(1.0 / 6.0, 0.5), f + 1.0);
    let high = f2.mul_add(f.mul_add(1.0 / 5040.0, 1.0 / 720.0), f.mul_add(1.0 / 120.0, 1.0 / 24.0));
    f4.mul_add(high, low) * two_to(shifted)
}

/// The tensors every pass reads, contiguous.
struct Loaded {
    x: FloatTensor<Flex>,
    gamma: FloatTensor<Flex>,
    beta: FloatTensor<Flex>,
    scale: FloatTensor<Flex>,
    shift: FloatTensor<Flex>,
}

impl Loaded {
    fn new(inputs: &NormInputs<Flex>) -> Self {
        Self {
            x: inputs.x.to_contiguous(),
            gamma: inputs.gamma.to_contiguous(),
            beta: inputs.beta.to_contiguous(),
            scale: inputs.scale.to_contiguous(),
            shift: inputs.shift.to_contiguous(),
        }
    }

    fn slices(&self) -> Slices<'_> {
        Slices {
            x: slice(&self.x),
            gamma: slice(&self.gamma),
            beta: slice(&self.beta),
            scale: slice(&self.scale),
            shift: slice(&self.shift),
        }
    }
}

#[derive(Clone, Copy)]
struct Slices<'a> {
    x: &'a [f32],
    gamma: &'a [f32],
    beta: &'a [f32],
    scale: &'a [f32],
    shift: &'a [f32],
}

impl GroupNormKernels for Flex {
    fn group_norm_act_forward(inputs: NormInputs<Self>, shape: NormShape) -> (FloatTensor<Self>, FloatTensor<Self>) {
        let dims = Dims::of(&inputs.x, shape.groups);
        let loaded = Loaded::new(&inputs);
        let v = loaded.slices();
        let clip_len = dims.channels * dims.frames;
        let mut out = vec![0.0f32; v.x.len()];
        let mut stats = vec![0.0f32; dims.batch * dims.groups * 2];
        let avx2 = crate::simd::avx2_fma();
        out.par_chunks_mut(clip_len).zip(stats.par_chunks_mut(dims.groups * 2)).enumerate().for_each(
            |(b, (out, stats))| {
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: the CPU has AVX2 and FMA.
                    return unsafe { forward_clip_avx2(v, dims, shape, b, out, stats) };
                }
                forward_clip::<false>(v, dims, shape, b, out, stats)
            },
        );
        (tensor(out, [dims.batch, dims.channels, dims.frames]), tensor(stats, [dims.batch, dims.groups, 2]))
    }

    fn group_norm_act_backward(
        inputs: NormInputs<Self>,
        stats: FloatTensor<Self>,
        output_grad: FloatTensor<Self>,
        shape: NormShape,
    ) -> [FloatTensor<Self>; 5] {
        let dims = Dims::of(&inputs.x, shape.groups);
        let loaded = Loaded::new(&inputs);
        let v = loaded.slices();
        let (stats, dy) = (stats.to_contiguous(), output_grad.to_contiguous());
        let (stats, dy) = (slice(&stats), slice(&dy));
        let (clip_len, channels, frames) = (dims.channels * dims.frames, dims.channels, dims.frames);
        let mut dx = vec![0.0f32; v.x.len()];
        // Per clip: d scale, d shift, and the clip's share of d γ and d β.
        let mut per_clip = vec![0.0f32; dims.batch * channels * 4];
        dx.par_chunks_mut(clip_len).zip(per_clip.par_chunks_mut(channels * 4)).enumerate().for_each(
            |(b, (dx, sums))| {
                let x = &v.x[b * clip_len..(b + 1) * clip_len];
                let dy = &dy[b * clip_len..(b + 1) * clip_len];
                let (d_scale, rest) = sums.split_at_mut(channels);
                let (d_shift, rest) = rest.split_at_mut(channels);
                let (d_gamma, d_beta) = rest.split_at_mut(channels);
                // dx first holds d n̂ (the gradient of the normalised value), then the input gradient.
                let mut group_sums = vec![[0.0f64; 2]; dims.groups];
                for c in 0..channels {
                    let g = c / dims.per_group();
                    let (mean, rstd) = (stats[(b * dims.groups + g) * 2], stats[(b * dims.groups + g) * 2 + 1]);
                    let (gamma, beta) = (v.gamma[c], v.beta[c]);
                    let gain = 1.0 + v.scale[b * channels + c];
                    let row = Row { mean, rstd, gamma, beta, gain, shift: v.shift[b * channels + c], silu: shape.silu };
                    let rows = c * frames..(c + 1) * frames;
                    // Σ du and Σ du·n̂ over the row, du the gradient before γ, β and the modulation.
                    let (s_du, s_du_n) = row.backward(&x[rows.clone()], &dy[rows.clone()], &mut dx[rows]);
                    d_scale[c] = gamma * s_du_n + beta * s_du;
                    d_shift[c] = s_du;
                    d_gamma[c] = gain * s_du_n;
                    d_beta[c] = gain * s_du;
                    group_sums[g][0] += (gamma * gain * s_du) as f64;
                    group_sums[g][1] += (gamma * gain * s_du_n) as f64;
                }
                let count = (dims.per_group() * frames) as f64;
                for c in 0..channels {
                    let g = c / dims.per_group();
                    let (mean, rstd) = (stats[(b * dims.groups + g) * 2], stats[(b * dims.groups + g) * 2 + 1]);
                    let mean_dn = (group_sums[g][0] / count) as f32;
                    let mean_dn_n = (group_sums[g][1] / count) as f32;
                    let rows = c * frames..(c + 1) * frames;
                    for (d, &xi) in dx[rows.clone()].iter_mut().zip(&x[rows]) {
                        let n = (xi - mean) * rstd;
                        *d = rstd * (*d - mean_dn - n * mean_dn_n);
                    }
                }
            },
        );
        let mut d_gamma = vec![0.0f32; channels];
        let mut d_beta = vec![0.0f32; channels];
        let mut d_scale = Vec::with_capacity(dims.batch * channels);
        let mut d_shift = Vec::with_capacity(dims.batch * channels);
        for sums in per_clip.chunks(channels * 4) {
            d_scale.extend_from_slice(&sums[..channels]);
            d_shift.extend_from_slice(&sums[channels..2 * channels]);
            for c in 0..channels {
                d_gamma[c] += sums[2 * channels + c];
                d_beta[c] += sums[3 * channels + c];
            }
        }
        [
            tensor(dx, [dims.batch, channels, frames]),
            tensor(d_gamma, [channels]),
            tensor(d_beta, [channels]),
            tensor(d_scale, [dims.batch, channels]),
            tensor(d_shift, [dims.batch, channels]),
        ]
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forward_clip_avx2(v: Slices, dims: Dims, shape: NormShape, b: usize, out: &mut [f32], stats: &mut [f32]) {
    forward_clip::<true>(v, dims, shape, b, out, stats)
}

/// Clip `b` of the forward pass: its groups' `[mean, 1/σ]` into `stats`, its output into `out`.
/// Inlined into the baseline build and, with `FUSED` (SiLU by [`exp_fused`]), into the AVX2 +
/// FMA one ([`crate::simd`]); without FMA hardware `mul_add` would be a library call.
#[inline(always)]
fn forward_clip<const FUSED: bool>(
    v: Slices,
    dims: Dims,
    shape: NormShape,
    b: usize,
    out: &mut [f32],
    stats: &mut [f32],
) {
    let clip_len = dims.channels * dims.frames;
    let x = &v.x[b * clip_len..(b + 1) * clip_len];
    for g in 0..dims.groups {
        let span = g * dims.per_group() * dims.frames..(g + 1) * dims.per_group() * dims.frames;
        let (mean, rstd) = moments(&x[span], shape.epsilon);
        stats[2 * g] = mean;
        stats[2 * g + 1] = rstd;
    }
    for c in 0..dims.channels {
        let g = c / dims.per_group();
        let (mean, rstd) = (stats[2 * g], stats[2 * g + 1]);
        let gain = v.gamma[c] * rstd * (1.0 + v.scale[b * dims.channels + c]);
        let offset = (v.beta[c] - v.gamma[c] * rstd * mean) * (1.0 + v.scale[b * dims.channels + c])
            + v.shift[b * dims.channels + c];
        let rows = c * dims.frames..(c + 1) * dims.frames;
        if shape.silu {
            for (o, &xi) in out[rows.clone()].iter_mut().zip(&x[rows]) {
                let u = xi * gain + offset;
                *o = if FUSED { u / (1.0 + exp_fused(-u)) } else { u * sigmoid(u) };
            }
        } else {
            for (o, &xi) in out[rows.clone()].iter_mut().zip(&x[rows]) {
                *o = xi * gain + offset;
            }
        }
    }
}

/// Mean and 1/σ of one group's values (two passes, the variance biased as GroupNorm's).
#[inline(always)]
fn moments(values: &[f32], epsilon: f32) -> (f32, f32) {
    let n = values.len() as f64;
    let mean = lane_sum(values, |v| v) / n;
    let m = mean as f32;
    let var = lane_sum(values, |v| (v - m) * (v - m)) / n;
    (m, (1.0 / (var + epsilon as f64).sqrt()) as f32)
}

/// Lanes of the sums below: independent accumulators that the compiler keeps in one vector
/// register (a single running sum is a serial chain it may not reorder).
const LANES: usize = 8;

/// `Σ f(v)` over `values`, in [`LANES`] f32 partial sums added in f64.
#[inline(always)]
fn lane_sum(values: &[f32], f: impl Fn(f32) -> f32) -> f64 {
    let mut acc = [0.0f32; LANES];
    let chunks = values.chunks_exact(LANES);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (a, &v) in acc.iter_mut().zip(chunk) {
            *a += f(v);
        }
    }
    acc.iter().map(|&a| a as f64).sum::<f64>() + rest.iter().map(|&v| f(v) as f64).sum::<f64>()
}

/// One channel of one clip in the backward pass: its group's statistics, γ, β, the clip's
/// scale and shift, and whether SiLU follows.
struct Row {
    mean: f32,
    rstd: f32,
    gamma: f32,
    beta: f32,
    gain: f32,
    shift: f32,
    silu: bool,
}

impl Row {
    /// The gradient `du` of the modulated value `u = (n̂γ + β)·gain + shift` from the output's,
    /// for frame values `x` and output gradients `dy`.
    #[inline(always)]
    fn du_silu(&self, x: f32, dy: f32) -> (f32, f32) {
        let n = (x - self.mean) * self.rstd;
        let u = (n * self.gamma + self.beta) * self.gain + self.shift;
        let s = sigmoid(u);
        (dy * s * (1.0 + u * (1.0 - s)), n)
    }

    /// [`Row::du_silu`] without the SiLU: the output gradient itself.
    #[inline(always)]
    fn du_identity(&self, x: f32, dy: f32) -> (f32, f32) {
        (dy, (x - self.mean) * self.rstd)
    }

    /// Writes `d n̂ = du·gain·γ` for each frame into `dn` and returns `(Σ du, Σ du·n̂)`.
    fn backward(&self, x: &[f32], dy: &[f32], dn: &mut [f32]) -> (f32, f32) {
        // One loop per activation, so that neither has a branch inside.
        if self.silu {
            self.backward_with(x, dy, dn, Row::du_silu)
        } else {
            self.backward_with(x, dy, dn, Row::du_identity)
        }
    }

    #[inline(always)]
    fn backward_with(
        &self,
        x: &[f32],
        dy: &[f32],
        dn: &mut [f32],
        du_of: fn(&Row, f32, f32) -> (f32, f32),
    ) -> (f32, f32) {
        let to_dn = self.gain * self.gamma;
        let (mut s_du, mut s_du_n) = ([0.0f32; LANES], [0.0f32; LANES]);
        let whole = x.len() / LANES * LANES;
        for start in (0..whole).step_by(LANES) {
            for l in 0..LANES {
                let (du, n) = du_of(self, x[start + l], dy[start + l]);
                s_du[l] += du;
                s_du_n[l] += du * n;
                dn[start + l] = du * to_dn;
            }
        }
        let (mut a, mut b) = (s_du.iter().sum::<f32>(), s_du_n.iter().sum::<f32>());
        for i in whole..x.len() {
            let (du, n) = du_of(self, x[i], dy[i]);
            a += du;
            b += du * n;
            dn[i] = du * to_dn;
        }
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::GroupNormConfig;
    use burn::tensor::Distribution;

    fn max_abs_diff(a: Tensor<3>, b: Tensor<3>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    /// Values and every gradient of the fused op against burn's GroupNorm and element-wise ops,
    /// with and without modulation and SiLU.
    #[test]
    fn the_fast_exponential_is_exact_to_float_precision() {
        let mut worst = 0.0f64;
        for i in -8700..=8800 {
            let x = i as f32 / 100.0;
            let (ours, exact) = (exp(x) as f64, (x as f64).exp());
            worst = worst.max((ours - exact).abs() / exact);
        }
        assert!(worst < 3e-7, "largest relative error {worst}");
        assert_eq!(exp(-200.0), exp(-87.0));
        let fused = (-8700..=8800)
            .map(|i| i as f32 / 100.0)
            .map(|x| ((exp_fused(x) as f64) - (x as f64).exp()).abs() / (x as f64).exp())
            .fold(0.0, f64::max);
        assert!(fused < 3e-7, "fused form: largest relative error {fused}");
        assert!(sigmoid(-200.0) < 1e-37 && sigmoid(200.0) == 1.0 && sigmoid(0.0) == 0.5);
    }

    #[test]
    fn values_and_gradients_equal_burns_ops() {
        let device = Device::flex().autodiff();
        for (batch, channels, frames, groups, modulated, act) in [
            (3, 8, 5, 4, true, Activation::Silu),
            (2, 16, 32, 16, false, Activation::Silu),
            (4, 6, 7, 2, false, Activation::Identity),
            (1, 12, 16, 3, true, Activation::Identity),
        ] {
            let mut norm = GroupNormConfig::new(groups, channels).init(&device);
            let gamma = Tensor::<1>::random([channels], Distribution::Normal(1.0, 0.3), &device);
            let beta = Tensor::<1>::random([channels], Distribution::Normal(0.0, 0.3), &device);
            norm.gamma = Some(burn::module::Param::from_tensor(gamma));
            norm.beta = Some(burn::module::Param::from_tensor(beta));
            let x =
                Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.5, 2.0), &device).require_grad();
            let scale = Tensor::<2>::random([batch, channels], Distribution::Normal(0.0, 0.5), &device).require_grad();
            let shift = Tensor::<2>::random([batch, channels], Distribution::Normal(0.0, 0.5), &device).require_grad();
            let weights = Tensor::<3>::random([batch, channels, frames], Distribution::Normal(0.0, 1.0), &device);
            let run = |path| {
                let modulation = modulated.then(|| (scale.clone(), shift.clone()));
                let y = group_norm_act_on(&norm, x.clone(), modulation, act, path);
                let grads = (y.clone() * weights.clone()).sum().backward();
                let gamma = norm.gamma.as_ref().unwrap().val().grad(&grads).unwrap();
                let beta = norm.beta.as_ref().unwrap().val().grad(&grads).unwrap();
                let mut all = vec![y.detach(), x.grad(&grads).unwrap(), gamma.unsqueeze::<3>(), beta.unsqueeze::<3>()];
                if modulated {
                    all.push(scale.grad(&grads).unwrap().unsqueeze::<3>());
                    all.push(shift.grad(&grads).unwrap().unsqueeze::<3>());
                }
                all
            };
            let (fused, reference) = (run(NormPath::Fused), run(NormPath::Burn));
            for (i, (f, r)) in fused.into_iter().zip(reference).enumerate() {
                let scale_of = r.clone().abs().max().into_scalar::<f32>().max(1.0);
                let diff = max_abs_diff(f, r);
                assert!(diff <= 1e-4 * scale_of, "case {batch}x{channels}x{frames}/{groups}, output {i}: {diff}");
            }
        }
    }

    /// Without autodiff the fused op is the forward kernel alone.
    #[test]
    fn inference_runs_the_forward_kernel() {
        let device = Device::flex();
        let norm = GroupNormConfig::new(2, 4).init(&device);
        let x = Tensor::<3>::random([2, 4, 6], Distribution::Normal(0.0, 1.0), &device);
        let fused = group_norm_act_on(&norm, x.clone(), None, Activation::Silu, NormPath::Fused);
        let reference = group_norm_act_on(&norm, x, None, Activation::Silu, NormPath::Burn);
        assert!(max_abs_diff(fused, reference) < 1e-5);
    }
}
