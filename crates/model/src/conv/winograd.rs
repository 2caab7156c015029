//! The kernel-3, stride-1 conv1d forward by Winograd's minimal filtering F(4, 3): half the
//! multiplications of the direct product.
//!
//! Four output frames of a 3-tap filter need 12 multiply-adds per channel pair directly; F(4, 3)
//! gets them from 6 (Lavin & Gray 2016, "Fast Algorithms for Convolutional Neural Networks"):
//! each 6-frame input tile `d` and each filter `g` are transformed (`Bᵀd`, `Gg`), multiplied
//! element by element, and transformed back (`Aᵀ[…]`). Summed over input channels, the
//! element-wise products become six matrix products, one per transformed position ξ:
//! `M_ξ[C_out × tiles] = U_ξ[C_out × C_in] · V_ξ[C_in × tiles]`. Most of the U-Net's
//! multiply-adds are in such convolutions, so this halves the bulk of a forward pass's work; the
//! transforms are a few additions per value. In f32 the results differ from the direct product by
//! float rounding only (the conv tests hold both to 1e-4 of burn's `Conv1d`).

use std::cell::RefCell;
use std::mem::MaybeUninit;

use rayon::prelude::*;

use super::forward::{gemm_parallelism, Conv1dShape};
use super::layout::{resized, transpose, transpose_uninit, uninit_vec};

/// Output frames per tile.
const OUT: usize = 4;
/// Input frames per tile (OUT + 3 − 1), and transformed positions.
const TILE: usize = 6;

/// Input transform Bᵀd, written out: the matrix
/// `[[4, 0, −5, 0, 1, 0], [0, −4, −4, 1, 1, 0], [0, 4, −4, −1, 1, 0], [0, −2, −1, 2, 1, 0],
/// [0, 2, −1, −2, 1, 0], [0, 4, 0, −5, 0, 1]]` has 20 zeros that a loop over it would multiply.
#[inline(always)]
fn input_transform(d: [f32; TILE]) -> [f32; TILE] {
    let (a, b) = (d[4] - 4.0 * d[2], d[3] - 4.0 * d[1]);
    let (c, e) = (d[4] - d[2], 2.0 * (d[3] - d[1]));
    [4.0 * d[0] - 5.0 * d[2] + d[4], a + b, a - b, c + e, c - e, 4.0 * d[1] - 5.0 * d[3] + d[5]]
}
/// Filter transform G.
const G: [[f32; 3]; TILE] = [
    [1.0 / 4.0, 0.0, 0.0],
    [-1.0 / 6.0, -1.0 / 6.0, -1.0 / 6.0],
    [-1.0 / 6.0, 1.0 / 6.0, -1.0 / 6.0],
    [1.0 / 24.0, 1.0 / 12.0, 1.0 / 6.0],
    [1.0 / 24.0, -1.0 / 12.0, 1.0 / 6.0],
    [0.0, 0.0, 1.0],
];
/// Output transform Aᵀp, written out: the matrix
/// `[[1, 1, 1, 1, 1, 0], [0, 1, −1, 2, −2, 0], [0, 1, 1, 4, 4, 0], [0, 1, −1, 8, −8, 1]]`.
#[inline(always)]
fn output_transform(p: [f32; TILE]) -> [f32; OUT] {
    let (a, b) = (p[1] + p[2], p[1] - p[2]);
    let (c, d) = (p[3] + p[4], p[3] - p[4]);
    [p[0] + a + c, b + 2.0 * d, a + 4.0 * c, b + 8.0 * d + p[5]]
}

thread_local! {
    /// The transformed filters, inputs and products of the last call on this thread (see
    /// `forward::SCRATCH` for why buffers are kept).
    static SCRATCH: RefCell<[Vec<f32>; 3]> = const { RefCell::new([Vec::new(), Vec::new(), Vec::new()]) };
}

/// Whether [`conv1d_f32`] computes this convolution.
pub fn applies(s: &Conv1dShape) -> bool {
    s.kernel == 3 && s.stride == 1 && s.out_frames() >= OUT
}

/// `y [B, C_out, T'] = conv1d(x [B, C_in, T], weight [C_out, C_in, 3]) + bias`, stride 1, for
/// shapes where [`applies`] holds.
pub fn conv1d_f32(x: &[f32], weight: &[f32], bias: &[f32], s: Conv1dShape) -> Vec<f32> {
    debug_assert!(applies(&s));
    SCRATCH.with(|scratch| {
        let [u, v, m] = &mut *scratch.borrow_mut();
        conv1d_with(x, weight, bias, s, u, v, m)
    })
}

fn conv1d_with(
    x: &[f32],
    weight: &[f32],
    bias: &[f32],
    s: Conv1dShape,
    u: &mut Vec<f32>,
    v: &mut Vec<f32>,
    m: &mut Vec<f32>,
) -> Vec<f32> {
    let Conv1dShape { batch, c_in, frames, c_out, .. } = s;
    let out_frames = s.out_frames();
    let tiles = out_frames.div_ceil(OUT);
    let columns = batch * tiles;

    // U_ξ = G g for every (output, input) channel pair: `[ξ][C_out][C_in]`.
    let u = resized(u, TILE * c_out * c_in);
    for (pair, g) in weight.chunks_exact(3).enumerate() {
        for (xi, row) in G.iter().enumerate() {
            u[xi * c_out * c_in + pair] = row[0] * g[0] + row[1] * g[1] + row[2] * g[2];
        }
    }

    // V_ξ = Bᵀ d for every tile and input channel: `[clip, tile][ξ][C_in]`, so that each clip
    // owns one contiguous chunk.
    let v = resized(v, columns * TILE * c_in);
    let kernels = Kernels::detect();
    v.par_chunks_mut(tiles * TILE * c_in)
        .zip(x.par_chunks(c_in * frames))
        .for_each(|(v, clip)| kernels.input(clip, v, s, tiles));

    // M_ξ = U_ξ · V_ξ: `[clip, tile][ξ][C_out]`.
    let m = resized(m, columns * TILE * c_out);
    for xi in 0..TILE {
        // SAFETY: dst element (o, n) is `m[n·6·C_out + ξ·C_out + o]`, lhs (o, c) is
        // `u[ξ·C_out·C_in + o·C_in + c]`, rhs (c, n) is `v[n·6·C_in + ξ·C_in + c]`: all inside
        // their buffers for o < C_out, c < C_in, n < columns.
        unsafe {
            gemm::gemm(
                c_out,
                columns,
                c_in,
                m.as_mut_ptr().add(xi * c_out),
                (TILE * c_out) as isize,
                1,
                false,
                u.as_ptr().add(xi * c_out * c_in),
                1,
                c_in as isize,
                v.as_ptr().add(xi * c_in),
                (TILE * c_in) as isize,
                1,
                0.0,
                1.0,
                false,
                false,
                false,
                gemm_parallelism(c_out * columns * c_in),
            );
        }
    }

    // y = Aᵀ M + bias, the last tile cut at T'.
    uninit_vec(batch * c_out * out_frames, |y| {
        y.par_chunks_mut(c_out * out_frames)
            .zip(m.par_chunks(tiles * TILE * c_out))
            .for_each(|(y, m)| kernels.output(m, bias, y, s, tiles));
    })
}

/// The per-clip transforms, compiled twice: for the baseline x86-64 target and for AVX2 + FMA,
/// chosen at run time ([`crate::simd`]).
#[derive(Clone, Copy)]
struct Kernels {
    avx2: bool,
}

impl Kernels {
    fn detect() -> Self {
        Self { avx2: crate::simd::avx2_fma() }
    }

    fn input(self, clip: &[f32], v: &mut [f32], s: Conv1dShape, tiles: usize) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked in `detect`).
            return unsafe { input_clip_avx2(clip, v, s, tiles) };
        }
        input_clip(clip, v, s, tiles)
    }

    fn output(self, m: &[f32], bias: &[f32], y: &mut [MaybeUninit<f32>], s: Conv1dShape, tiles: usize) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: as in `input`.
            return unsafe { output_clip_avx2(m, bias, y, s, tiles) };
        }
        output_clip(m, bias, y, s, tiles)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn input_clip_avx2(clip: &[f32], v: &mut [f32], s: Conv1dShape, tiles: usize) {
    input_clip(clip, v, s, tiles)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn output_clip_avx2(m: &[f32], bias: &[f32], y: &mut [MaybeUninit<f32>], s: Conv1dShape, tiles: usize) {
    output_clip(m, bias, y, s, tiles)
}

/// One clip's V: the clip channels-last with its padding (`[4·tiles + 2, C_in]`, small enough to
/// stay in the L1 cache), then each tile's six frames transformed along the channels, so that
/// every load and store of the transform is contiguous.
#[inline(always)]
fn input_clip(clip: &[f32], v: &mut [f32], s: Conv1dShape, tiles: usize) {
    let (c_in, frames, padding) = (s.c_in, s.frames, s.padding);
    let mut seq = vec![0.0f32; (tiles * OUT + 2) * c_in];
    transpose(clip, c_in, frames, &mut seq[padding * c_in..]);
    for (tile, v) in v.chunks_exact_mut(TILE * c_in).enumerate() {
        let d = &seq[tile * OUT * c_in..(tile * OUT + TILE) * c_in];
        let [d0, d1, d2, d3, d4, d5] = six(d, c_in);
        let (v0, rest) = v.split_at_mut(c_in);
        let (v1, rest) = rest.split_at_mut(c_in);
        let (v2, rest) = rest.split_at_mut(c_in);
        let (v3, rest) = rest.split_at_mut(c_in);
        let (v4, v5) = rest.split_at_mut(c_in);
        for c in 0..c_in {
            let t = input_transform([d0[c], d1[c], d2[c], d3[c], d4[c], d5[c]]);
            (v0[c], v1[c], v2[c], v3[c], v4[c], v5[c]) = (t[0], t[1], t[2], t[3], t[4], t[5]);
        }
    }
}

/// One clip's output: each tile's four frames transformed back along the channels into a
/// channels-last block, then written out `[C_out, T']` with the bias.
#[inline(always)]
fn output_clip(m: &[f32], bias: &[f32], y: &mut [MaybeUninit<f32>], s: Conv1dShape, tiles: usize) {
    let (c_out, out_frames) = (s.c_out, s.out_frames());
    let mut frames = vec![0.0f32; tiles * OUT * c_out];
    for (p, out) in m.chunks_exact(TILE * c_out).zip(frames.chunks_exact_mut(OUT * c_out)) {
        let [p0, p1, p2, p3, p4, p5] = six(p, c_out);
        let (y0, rest) = out.split_at_mut(c_out);
        let (y1, rest) = rest.split_at_mut(c_out);
        let (y2, y3) = rest.split_at_mut(c_out);
        for o in 0..c_out {
            let t = output_transform([p0[o], p1[o], p2[o], p3[o], p4[o], p5[o]]);
            (y0[o], y1[o], y2[o], y3[o]) = (t[0], t[1], t[2], t[3]);
        }
    }
    transpose_uninit(&frames[..out_frames * c_out], out_frames, c_out, bias, y);
}

/// The six consecutive `n`-long rows of `rows`.
#[inline(always)]
fn six(rows: &[f32], n: usize) -> [&[f32]; TILE] {
    std::array::from_fn(|i| &rows[i * n..(i + 1) * n])
}
