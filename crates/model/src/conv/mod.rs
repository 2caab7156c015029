//! The network's 1-D convolutions on the CPU: forward and weight gradient as matrix products over
//! the whole batch.
//!
//! burn's flex backend has no weight-gradient kernel of its own: the generic
//! `conv1d_weight_backward` runs a convolution with batch and channels swapped, which flex executes
//! as one thin `[C_out × B·T] · [B·T × 3]` product per input channel, about three quarters of the
//! U-Net's conv time (docs/performance.md). Here the forward is Winograd's F(4, 3) for the
//! kernel-3 stride-1 convolutions (`winograd`, half the multiply-adds) and one product over an
//! im2col view of the input elsewhere (`forward`, no copy), the input gradient flex's transposed
//! convolution, and the weight gradient PyTorch's form:
//! `dW[C_out, K·C_in] = dY[C_out, B·T'] · im2col(x)[B·T', K·C_in]`, one GEMM.
//!
//! [`conv1d`] takes this path on the flex device and burn's `Conv1d::forward` elsewhere (GPU
//! backends have their own kernels) or when [`set_conv_path`] chose burn's, for comparisons.

mod forward;
mod layout;
mod winograd;

use std::sync::atomic::{AtomicU8, Ordering};

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::autodiff::Autodiff;
use burn::backend::ops::{ConvOptions, ModuleOps};
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Backend, Dispatch, Flex, TensorMetadata};
use burn::nn::conv::Conv1d;
use burn::nn::PaddingConfig1d;
use burn::prelude::*;
use burn::tensor::{DType, Slice, TensorData};

use forward::Conv1dShape;

/// Which convolution the network runs on the CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConvPath {
    /// Winograd F(4, 3) for kernel-3 stride-1 convolutions, the one-GEMM forward for the rest,
    /// the one-GEMM weight gradient (the default).
    Winograd,
    /// The one-GEMM forward everywhere and the one-GEMM weight gradient.
    Gemm,
    /// burn's `Conv1d` as it is, for benchmarks against the old path.
    Burn,
}

impl ConvPath {
    /// The name benchmarks print and parse.
    pub fn name(self) -> &'static str {
        match self {
            ConvPath::Winograd => "winograd",
            ConvPath::Gemm => "gemm",
            ConvPath::Burn => "burn",
        }
    }
}

impl std::str::FromStr for ConvPath {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "winograd" => Ok(ConvPath::Winograd),
            "gemm" => Ok(ConvPath::Gemm),
            "burn" => Ok(ConvPath::Burn),
            other => Err(format!("unknown path `{other}` (winograd, gemm, burn)")),
        }
    }
}

/// The paths, indexed by [`CONV_PATH`].
const PATHS: [ConvPath; 3] = [ConvPath::Winograd, ConvPath::Gemm, ConvPath::Burn];

static CONV_PATH: AtomicU8 = AtomicU8::new(0);

/// Chooses the convolution for the whole process (benchmarks compare them in one binary).
pub fn set_conv_path(path: ConvPath) {
    let index = PATHS.iter().position(|&p| p == path).expect("every path is listed");
    CONV_PATH.store(index as u8, Ordering::Relaxed);
}

pub fn conv_path() -> ConvPath {
    PATHS[CONV_PATH.load(Ordering::Relaxed) as usize]
}

/// `conv.forward(x)`, with the one-GEMM weight gradient where it applies: the flex device, a
/// bias, no groups or dilation, symmetric padding.
pub fn conv1d(conv: &Conv1d, x: Tensor<3>) -> Tensor<3> {
    conv1d_on(conv, x, conv_path())
}

/// [`conv1d`] on the given path (tests compare the two without touching the process's choice).
fn conv1d_on(conv: &Conv1d, x: Tensor<3>, path: ConvPath) -> Tensor<3> {
    let padding = match &conv.padding {
        PaddingConfig1d::Explicit(a, b) if a == b => Some(*a),
        PaddingConfig1d::Valid => Some(0),
        _ => None,
    };
    let applies = path != ConvPath::Burn && conv.groups == 1 && conv.dilation == 1 && x.device() == Device::flex();
    match (applies, padding, &conv.bias) {
        (true, Some(padding), Some(bias)) => {
            let out = <Dispatch as GemmConv>::conv1d_gemm(
                x.into_dispatch(),
                conv.weight.val().into_dispatch(),
                bias.val().into_dispatch(),
                ConvSettings { stride: conv.stride, padding, winograd: path == ConvPath::Winograd },
            );
            Tensor::from_dispatch(out)
        }
        _ => conv.forward(x),
    }
}

/// A biased conv1d whose autodiff backward computes the weight gradient as one GEMM.
#[backend_extension(Flex, Autodiff)]
pub trait GemmConv: Backend {
    /// `x [B, C_in, T]`, `weight [C_out, C_in, K]`, `bias [C_out]` → `[B, C_out, T']`.
    fn conv1d_gemm(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        settings: ConvSettings,
    ) -> FloatTensor<Self>;
}

/// Stride and symmetric padding of one convolution, and whether its forward may use Winograd's
/// F(4, 3) (where it applies: kernel 3, stride 1).
#[derive(Clone, Copy, Debug)]
pub struct ConvSettings {
    pub stride: usize,
    pub padding: usize,
    pub winograd: bool,
}

impl ConvSettings {
    /// burn's options for the same convolution.
    fn options(self) -> ConvOptions<1> {
        ConvOptions::new([self.stride], [self.padding], [1], 1)
    }
}

/// The forward kernel of [`GemmConv`] on one backend.
pub trait ConvKernels: Backend {
    /// The same signature as [`GemmConv::conv1d_gemm`].
    fn conv1d_forward(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        settings: ConvSettings,
    ) -> FloatTensor<Self>;
}

impl ConvKernels for Flex {
    fn conv1d_forward(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        settings: ConvSettings,
    ) -> FloatTensor<Self> {
        if x.dtype() != DType::F32 {
            return Flex::conv1d(x, weight, Some(bias), settings.options());
        }
        let [batch, c_in, frames] = x.shape().dims::<3>();
        let [c_out, _, kernel] = weight.shape().dims::<3>();
        let (stride, padding) = (settings.stride, settings.padding);
        let shape = Conv1dShape { batch, c_in, frames, c_out, kernel, stride, padding };
        let (x, weight, bias) = (x.to_contiguous(), weight.to_contiguous(), bias.to_contiguous());
        let (x, weight, bias) = (slice(&x), slice(&weight), slice(&bias));
        let y = if settings.winograd && winograd::applies(&shape) {
            winograd::conv1d_f32(x, weight, bias, shape)
        } else {
            forward::conv1d_f32(x, weight, bias, shape)
        };
        let data = TensorData::new(y, Shape::new([batch, c_out, shape.out_frames()]));
        burn::backend::flex::FlexTensor::from_data(data)
    }
}

/// `t` as a slice; `t` must be contiguous.
fn slice(t: &FloatTensor<Flex>) -> &[f32] {
    t.as_slice::<f32>().expect("a contiguous f32 tensor")
}

impl GemmConv for Flex {
    fn conv1d_gemm(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        settings: ConvSettings,
    ) -> FloatTensor<Self> {
        Self::conv1d_forward(x, weight, bias, settings)
    }
}

impl<B: ConvKernels, C: CheckpointStrategy> GemmConv for Autodiff<B, C> {
    fn conv1d_gemm(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
        settings: ConvSettings,
    ) -> FloatTensor<Self> {
        match Conv1dGemmBackward.prepare::<C>([x.node(), weight.node(), bias.node()]).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let (x, weight, bias) = (x.into_primitive(), weight.into_primitive(), bias.into_primitive());
                let out = B::conv1d_forward(x.clone(), weight.clone(), bias, settings);
                prep.finish((x, weight, settings), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::conv1d_forward(
                x.into_primitive(),
                weight.into_primitive(),
                bias.into_primitive(),
                settings,
            )),
        }
    }
}

#[derive(Debug)]
struct Conv1dGemmBackward;

impl<B: ConvKernels> Backward<B, 3> for Conv1dGemmBackward {
    /// The forward's input, weight and settings.
    type State = (FloatTensor<B>, FloatTensor<B>, ConvSettings);

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _checkpointer: &mut Checkpointer) {
        let [node_x, node_weight, node_bias] = ops.parents;
        let grad = grads.consume::<B>(&ops.node);
        let (x, weight, settings) = ops.state;
        if let Some(node) = node_x {
            grads.register::<B>(node.id, input_grad::<B>(&x, weight.clone(), grad.clone(), settings));
        }
        if let Some(node) = node_weight {
            let kernel = weight.shape().dims::<3>()[2];
            grads.register::<B>(
                node.id,
                weight_grad_gemm::<B>(x, grad.clone(), kernel, settings.stride, settings.padding),
            );
        }
        if let Some(node) = node_bias {
            let c_out = grad.shape().dims::<3>()[1];
            let db = B::float_sum_dim(B::float_sum_dim(grad, 0), 2);
            grads.register::<B>(node.id, B::float_reshape(db, Shape::new([c_out])));
        }
    }
}

/// `dX [B, C_in, T]` of a conv1d from its output gradient `dY [B, C_out, T']`. For stride 1 it is
/// itself a stride-1 convolution: of dY with the kernel flipped in time and its channel axes
/// swapped, padded `K − 1 − p`, which the forward kernels run (Winograd's F(4, 3) for kernel 3,
/// where `settings` allows it); otherwise flex's transposed convolution.
fn input_grad<B: ConvKernels>(
    x: &FloatTensor<B>,
    weight: FloatTensor<B>,
    output_grad: FloatTensor<B>,
    settings: ConvSettings,
) -> FloatTensor<B> {
    let [_, c_in, kernel] = weight.shape().dims::<3>();
    if !(settings.winograd && settings.stride == 1 && settings.padding < kernel) {
        return B::conv1d_x_backward(x.clone(), weight, output_grad, settings.options());
    }
    let flipped = B::float_flip(B::float_swap_dims(weight, 0, 1), &[2]);
    let zero = B::float_zeros(Shape::new([c_in]), &output_grad.device(), output_grad.dtype().into());
    let transposed = ConvSettings { stride: 1, padding: kernel - 1 - settings.padding, winograd: true };
    B::conv1d_forward(output_grad, flipped, zero, transposed)
}

/// `dW [C_out, C_in, K]` of a conv1d from its input `x [B, C_in, T]` and output gradient
/// `dY [B, C_out, T']`, as one product `dY[C_out, B·T'] · cols[B·T', K·C_in]`, where row `(b, t)`
/// of `cols` holds the `K` input frames (tap-major) that output frame `t` of clip `b` saw.
pub fn weight_grad_gemm<B: Backend>(
    x: FloatTensor<B>,
    output_grad: FloatTensor<B>,
    kernel: usize,
    stride: usize,
    padding: usize,
) -> FloatTensor<B> {
    let [batch, c_in, frames] = x.shape().dims::<3>();
    let [_, c_out, out_frames] = output_grad.shape().dims::<3>();
    // Frames before channels, so that each tap is a slice along frames of a [B, T, C] tensor.
    let mut xt = B::float_swap_dims(x, 1, 2);
    if padding > 0 {
        let zeros = B::float_zeros(Shape::new([batch, padding, c_in]), &xt.device(), xt.dtype().into());
        xt = B::float_cat(vec![zeros.clone(), xt, zeros], 1);
    }
    debug_assert!(frames + 2 * padding >= (out_frames - 1) * stride + kernel);
    let taps = (0..kernel)
        .map(|k| {
            let end = k + stride * (out_frames - 1) + 1;
            let along = Slice::new(k as isize, Some(end as isize), stride as isize);
            B::float_slice(xt.clone(), &[Slice::full(), along, Slice::full()])
        })
        .collect();
    let cols = B::float_reshape(B::float_cat(taps, 2), Shape::new([batch * out_frames, kernel * c_in]));
    let dy = B::float_reshape(B::float_swap_dims(output_grad, 0, 1), Shape::new([c_out, batch * out_frames]));
    let dw = B::float_reshape(B::float_matmul(dy, cols), Shape::new([c_out, kernel, c_in]));
    B::float_swap_dims(dw, 1, 2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::conv::Conv1dConfig;
    use burn::tensor::Distribution;

    /// Values and all three gradients of [`conv1d`] against burn's `Conv1d` on the same weights.
    fn compare(c_in: usize, c_out: usize, kernel: usize, stride: usize, padding: usize, batch: usize, frames: usize) {
        let device = Device::flex().autodiff();
        device.seed(7);
        let pad = if padding > 0 { PaddingConfig1d::Explicit(padding, padding) } else { PaddingConfig1d::Valid };
        let conv = Conv1dConfig::new(c_in, c_out, kernel).with_stride(stride).with_padding(pad).init(&device);
        let x = Tensor::<3>::random([batch, c_in, frames], Distribution::Normal(0.0, 1.0), &device).require_grad();
        let out_dims = conv.forward(x.clone().detach()).dims();
        let g = Tensor::<3>::random(out_dims, Distribution::Normal(0.0, 1.0), &device);
        let run = |path: ConvPath| {
            let y = conv1d_on(&conv, x.clone(), path);
            let grads = (y.clone() * g.clone()).sum().backward();
            let grab = |t: Option<Tensor<3>>| t.expect("a gradient").into_data().try_to_vec::<f32>().unwrap();
            let bias =
                conv.bias.as_ref().unwrap().grad(&grads).expect("bias grad").into_data().try_to_vec::<f32>().unwrap();
            (y.into_data().try_to_vec::<f32>().unwrap(), grab(x.grad(&grads)), grab(conv.weight.grad(&grads)), bias)
        };
        let theirs = run(ConvPath::Burn);
        for path in [ConvPath::Winograd, ConvPath::Gemm] {
            let ours = run(path);
            let close = |a: &[f32], b: &[f32], what: &str| {
                assert_eq!(a.len(), b.len(), "{what}");
                let scale = b.iter().fold(1.0f32, |m, v| m.max(v.abs()));
                let worst = a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f32::max);
                assert!(
                    worst <= 1e-4 * scale,
                    "{what}: differs by {worst} (scale {scale}) for k{kernel} s{stride} p{padding} T{frames}"
                );
            };
            close(&ours.0, &theirs.0, "output");
            close(&ours.1, &theirs.1, "input gradient");
            close(&ours.2, &theirs.2, "weight gradient");
            close(&ours.3, &theirs.3, "bias gradient");
        }
    }

    #[test]
    fn values_and_gradients_equal_burns_conv1d() {
        compare(5, 7, 3, 1, 1, 3, 16); // the blocks' k = 3 convs
        compare(5, 7, 3, 1, 1, 2, 13); // Winograd's last tile cut short
        compare(3, 2, 3, 1, 1, 2, 3); // too short for a Winograd tile
        compare(6, 6, 3, 2, 1, 2, 16); // downsampling
        compare(4, 3, 3, 2, 1, 1, 9); // stride 2 on an odd length
        compare(8, 5, 1, 1, 0, 4, 8); // 1×1 skips
        compare(3, 4, 3, 1, 0, 2, 10); // no padding
        compare(6, 5, 3, 2, 0, 3, 11); // stride 2, no padding, odd length
        compare(4, 4, 1, 2, 0, 2, 9); // a strided 1×1
        compare(16, 32, 3, 1, 1, 64, 32); // a batch of the cpu preset's size
    }

    #[test]
    fn without_autodiff_it_equals_flexs_forward() {
        let device = Device::flex();
        let conv = Conv1dConfig::new(4, 6, 3).with_padding(PaddingConfig1d::Explicit(1, 1)).init(&device);
        let x = Tensor::<3>::random([2, 4, 12], Distribution::Normal(0.0, 1.0), &device);
        let ours = conv1d(&conv, x.clone()).into_data().try_to_vec::<f32>().unwrap();
        let theirs = conv.forward(x).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(ours.len(), theirs.len());
        let worst = ours.iter().zip(&theirs).map(|(p, q)| (p - q).abs()).fold(0.0, f32::max);
        assert!(worst < 1e-5, "differs by {worst}");
    }
}
