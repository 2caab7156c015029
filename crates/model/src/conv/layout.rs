//! Buffers and layout changes shared by the conv kernels.

use std::mem::MaybeUninit;

/// The first `len` values of `buffer`, grown where it is shorter: stale values from the last
/// call, for buffers that are written in full.
pub(super) fn resized(buffer: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if buffer.len() < len {
        buffer.resize(len, 0.0);
    }
    &mut buffer[..len]
}

/// A vector of `len` values that `fill` writes, every one of them, without zeroing it first.
pub(super) fn uninit_vec(len: usize, fill: impl FnOnce(&mut [MaybeUninit<f32>])) -> Vec<f32> {
    let mut out = Vec::with_capacity(len);
    fill(&mut out.spare_capacity_mut()[..len]);
    // SAFETY: `fill` wrote all `len` values (each caller's loops cover the whole output).
    unsafe { out.set_len(len) };
    out
}

/// Edge of the square blocks the transposes move through a small array (8 × 8 floats: whole
/// cache lines read and written, where element by element every store or every load would
/// stride across the matrix).
const BLOCK: usize = 8;

/// `dst[j·rows + i] = src[i·cols + j]` for the `rows × cols` row-major `src`.
#[inline(always)]
pub(super) fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    transpose_with(src, rows, cols, |j, i, values| {
        dst[j * rows + i..j * rows + i + values.len()].copy_from_slice(values)
    });
}

/// [`transpose`] into an output not yet written, adding `offset[j]` to output row `j`.
#[inline(always)]
pub(super) fn transpose_uninit(src: &[f32], rows: usize, cols: usize, offset: &[f32], dst: &mut [MaybeUninit<f32>]) {
    transpose_with(src, rows, cols, |j, i, values| {
        for (d, &v) in dst[j * rows + i..j * rows + i + values.len()].iter_mut().zip(values) {
            d.write(v + offset[j]);
        }
    });
}

/// The transpose by blocks; `store(j, i, values)` writes `values` to output row `j` from column
/// `i` on (one block row).
#[inline(always)]
fn transpose_with(src: &[f32], rows: usize, cols: usize, mut store: impl FnMut(usize, usize, &[f32])) {
    for i0 in (0..rows).step_by(BLOCK) {
        let ni = BLOCK.min(rows - i0);
        for j0 in (0..cols).step_by(BLOCK) {
            let nj = BLOCK.min(cols - j0);
            let mut block = [[0.0f32; BLOCK]; BLOCK];
            for di in 0..ni {
                let row = &src[(i0 + di) * cols + j0..(i0 + di) * cols + j0 + nj];
                for (dj, &v) in row.iter().enumerate() {
                    block[dj][di] = v;
                }
            }
            for (dj, column) in block.iter().enumerate().take(nj) {
                store(j0 + dj, i0, &column[..ni]);
            }
        }
    }
}
