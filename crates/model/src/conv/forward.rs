//! The conv1d forward on the CPU as one matrix product over the whole batch, with no im2col copy.
//!
//! flex's own conv1d runs one `[C_out × K·C_in] · [K·C_in × tile]` product per clip and tile
//! (N = 32 frames at most), after a layout copy and an im2col per tile, and scatters the results
//! back: in sampling about half of its time went to the thin products' overheads, the copies and
//! the scatter (docs/performance.md). Here the input is laid out once channels-last, with each
//! clip's padding frames in place, as one long `[B·S, C_in]` sequence (S = the clip's padded
//! length, rounded up to the stride). The `K` frames an output frame reads are then `K·C_in`
//! consecutive values, so the im2col matrix is a strided view of that buffer (row stride
//! `stride·C_in`), and the whole batch is one GEMM `[C_out × K·C_in] · [K·C_in × B·S/stride]`.
//! The few columns whose window straddles two clips are computed and dropped (2 of 34 at 32
//! frames, kernel 3).

use std::cell::RefCell;

use rayon::prelude::*;

use super::layout::{resized, transpose, transpose_uninit, uninit_vec};

thread_local! {
    /// The channels-last input and the product of the last call on this thread, kept: fresh
    /// buffers of this size are new pages from the kernel on every call, and their page faults
    /// cost more than the copies themselves (one level-0 conv of a 32-clip shard: 4.5 ms with
    /// fresh buffers, 1.9 ms with kept ones, on this project's 2-core machine).
    static SCRATCH: RefCell<(Vec<f32>, Vec<f32>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Sizes of one conv1d call.
#[derive(Clone, Copy, Debug)]
pub struct Conv1dShape {
    pub batch: usize,
    pub c_in: usize,
    pub frames: usize,
    pub c_out: usize,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
}

impl Conv1dShape {
    /// Output frames per clip.
    pub fn out_frames(&self) -> usize {
        (self.frames + 2 * self.padding - self.kernel) / self.stride + 1
    }

    /// Frames per clip in the channels-last buffer: the padded clip, rounded up to a multiple of
    /// the stride so that every clip's first window starts on a product column.
    fn span(&self) -> usize {
        (self.frames + 2 * self.padding).div_ceil(self.stride) * self.stride
    }
}

/// `y [B, C_out, T'] = conv1d(x [B, C_in, T], weight [C_out, C_in, K]) + bias [C_out]`, all
/// row-major.
pub fn conv1d_f32(x: &[f32], weight: &[f32], bias: &[f32], s: Conv1dShape) -> Vec<f32> {
    SCRATCH.with(|scratch| {
        let (seq, product) = &mut *scratch.borrow_mut();
        conv1d_with(x, weight, bias, s, seq, product)
    })
}

fn conv1d_with(
    x: &[f32],
    weight: &[f32],
    bias: &[f32],
    s: Conv1dShape,
    seq: &mut Vec<f32>,
    product: &mut Vec<f32>,
) -> Vec<f32> {
    let Conv1dShape { batch, c_in, frames, c_out, kernel, stride, padding } = s;
    debug_assert_eq!(x.len(), batch * c_in * frames);
    debug_assert_eq!(weight.len(), c_out * c_in * kernel);
    debug_assert_eq!(bias.len(), c_out);
    let (span, out_frames) = (s.span(), s.out_frames());
    let depth = kernel * c_in;

    // Channels-last, padding frames left at zero.
    let seq = resized(seq, batch * span * c_in);
    seq.par_chunks_mut(span * c_in).zip(x.par_chunks(c_in * frames)).for_each(|(dst, src)| {
        dst[..padding * c_in].fill(0.0);
        dst[(padding + frames) * c_in..].fill(0.0);
        transpose(src, c_in, frames, &mut dst[padding * c_in..]);
    });
    // Weights tap-major along the depth, to match the view's `K` consecutive frames.
    let mut w = vec![0.0f32; c_out * depth];
    for (o, taps) in weight.chunks_exact(c_in * kernel).enumerate() {
        for c in 0..c_in {
            for k in 0..kernel {
                w[o * depth + k * c_in + c] = taps[c * kernel + k];
            }
        }
    }

    // Columns whose window lies inside the buffer; those straddling two clips are dropped below.
    let columns = (batch * span - kernel) / stride + 1;
    // Column-major (`[columns, C_out]` in memory), the layout the GEMM's kernels write fastest
    // (85 against 74 GFLOP/s on one core at these sizes).
    let product = resized(product, c_out * columns);
    // SAFETY: dst element (o, n) is `product[n·C_out + o]`; lhs `c_out × depth` row-major; rhs
    // element (j, n) is `seq[n·stride·C_in + j]`, and the last column's window ends at
    // `((columns − 1)·stride + K)·C_in ≤ B·S·C_in`, inside `seq`.
    unsafe {
        gemm::gemm(
            c_out,
            columns,
            depth,
            product.as_mut_ptr(),
            c_out as isize,
            1,
            false,
            w.as_ptr(),
            1,
            depth as isize,
            seq.as_ptr(),
            (stride * c_in) as isize,
            1,
            0.0,
            1.0,
            false,
            false,
            false,
            gemm_parallelism(c_out * columns * depth),
        );
    }

    let per_clip = span / stride;
    uninit_vec(batch * c_out * out_frames, |y| {
        y.par_chunks_mut(c_out * out_frames).enumerate().for_each(|(b, clip)| {
            let first = b * per_clip * c_out;
            transpose_uninit(&product[first..first + out_frames * c_out], out_frames, c_out, bias, clip);
        });
    })
}

/// The products are split over the thread pool (one thread inside a shard) when they are large
/// enough to pay for it, as flex's own matmul does.
pub(super) fn gemm_parallelism(multiply_adds: usize) -> gemm::Parallelism {
    if multiply_adds >= 1 << 18 {
        gemm::Parallelism::Rayon(0)
    } else {
        gemm::Parallelism::None
    }
}
