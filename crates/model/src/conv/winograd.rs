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

use rayon::prelude::*;

use super::forward::{gemm_parallelism, resized, uninit_vec, Conv1dShape};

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
    let Conv1dShape { batch, c_in, frames, c_out, padding, .. } = s;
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
    v.par_chunks_mut(tiles * TILE * c_in).zip(x.par_chunks(c_in * frames)).for_each(|(v, clip)| {
        for (c, row) in clip.chunks_exact(frames).enumerate() {
            for tile in 0..tiles {
                let d = input_transform(input_tile(row, (tile * OUT) as isize - padding as isize));
                let at = tile * TILE * c_in + c;
                for (xi, d) in d.into_iter().enumerate() {
                    v[at + xi * c_in] = d;
                }
            }
        }
    });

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
        y.par_chunks_mut(c_out * out_frames).zip(m.par_chunks(tiles * TILE * c_out)).for_each(|(y, m)| {
            for tile in 0..tiles {
                let first = tile * OUT;
                let count = OUT.min(out_frames - first);
                let products = &m[tile * TILE * c_out..(tile + 1) * TILE * c_out];
                for o in 0..c_out {
                    let p = output_transform(std::array::from_fn(|xi| products[xi * c_out + o]));
                    let row = &mut y[o * out_frames + first..o * out_frames + first + count];
                    for (out, p) in row.iter_mut().zip(p) {
                        out.write(p + bias[o]);
                    }
                }
            }
        });
    })
}

/// The six input frames of a tile starting at frame `start` of `row`, zero outside it (the
/// padding, and past the end when the last tile runs over).
fn input_tile(row: &[f32], start: isize) -> [f32; TILE] {
    if start >= 0 && start as usize + TILE <= row.len() {
        let s = start as usize;
        return std::array::from_fn(|i| row[s + i]);
    }
    std::array::from_fn(|i| {
        let t = start + i as isize;
        if t >= 0 && (t as usize) < row.len() {
            row[t as usize]
        } else {
            0.0
        }
    })
}
