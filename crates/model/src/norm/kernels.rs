//! The flex kernels of GroupNorm + scale/shift + activation: the forward's statistics and output
//! passes and the backward's sums and input gradient, parallel over the batch.

use burn::backend::tensor::FloatTensor;
use burn::backend::Flex;
use rayon::prelude::*;

use super::exp::{exp_fused, sigmoid};
use super::{slice, tensor, Dims, GroupNormKernels, NormInputs, NormShape};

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
