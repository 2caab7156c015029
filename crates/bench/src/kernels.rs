//! Which convolution and GroupNorm a bench row runs, so that the old and new kernels can be timed
//! in one binary and one run.

use stylemotion_model::conv::{set_conv_path, ConvPath};
use stylemotion_model::norm::{set_norm_path, NormPath};

/// The kernels one row runs on.
#[derive(Clone, Copy)]
pub struct Kernels {
    pub conv: ConvPath,
    pub norm: NormPath,
}

impl Kernels {
    /// What training and sampling use.
    pub const DEFAULT: Kernels = Kernels { conv: ConvPath::Winograd, norm: NormPath::Fused };

    /// Every conv × norm pair, in the order given.
    pub fn every(convs: &[ConvPath], norms: &[NormPath]) -> Vec<Kernels> {
        convs.iter().flat_map(|&conv| norms.iter().map(move |&norm| Kernels { conv, norm })).collect()
    }

    /// Makes this process run these kernels.
    pub fn select(self) {
        set_conv_path(self.conv);
        set_norm_path(self.norm);
    }

    /// `conv/norm`, as the rows are labelled.
    pub fn name(self) -> String {
        format!("{}/{}", self.conv.name(), self.norm.name())
    }
}
