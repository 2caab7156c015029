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

mod exp;
mod kernels;
#[cfg(test)]
mod tests;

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
