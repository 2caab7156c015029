//! Exponential moving average of a module's weights, for sampling.
//!
//! After update `n` (counting from 0) every parameter becomes
//! `ema ← d·ema + (1 − d)·θ` with the warm-up decay `d = min(decay, (1 + n) / (10 + n))`, so
//! early averages are not dominated by the random init. The average lives outside autodiff.

use std::collections::HashMap;

use burn::module::{ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;

/// The averaged copy of a module and how many updates it has seen.
#[derive(Debug, Clone)]
pub struct Ema<M: Module> {
    module: M,
    decay: f64,
    updates: u64,
}

impl<M: Module> Ema<M> {
    /// Starts the average at the module's current weights.
    pub fn new(module: &M, decay: f64) -> Self {
        Self { module: module.valid(), decay, updates: 0 }
    }

    /// Restores an average saved earlier (e.g. from a checkpoint) with its update count.
    pub fn from_parts(module: M, decay: f64, updates: u64) -> Self {
        Self { module: module.valid(), decay, updates }
    }

    /// The decay the next update will use.
    pub fn current_decay(&self) -> f64 {
        let n = self.updates as f64;
        self.decay.min((1.0 + n) / (10.0 + n))
    }

    pub fn updates(&self) -> u64 {
        self.updates
    }

    pub fn module(&self) -> &M {
        &self.module
    }

    pub fn into_module(self) -> M {
        self.module
    }

    /// Moves the average towards `module`'s weights (matched by parameter id).
    pub fn update(&mut self, module: &M) {
        let mut current = ParamValues::default();
        module.visit(&mut current);
        let mut mapper = Blend { current: current.0, decay: self.current_decay() };
        self.module = self.module.clone().map(&mut mapper);
        self.updates += 1;
    }
}

/// Every float parameter, flattened and outside autodiff.
#[derive(Default)]
struct ParamValues(HashMap<ParamId, Tensor<1>>);

impl ModuleVisitor for ParamValues {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value = param.val().without_autodiff();
        let n = value.shape().num_elements();
        self.0.insert(param.id, value.reshape([n]));
    }
}

struct Blend {
    current: HashMap<ParamId, Tensor<1>>,
    decay: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(theta) = self.current.remove(&param.id) else {
            panic!("EMA: parameter {} missing from the trained module", param.id);
        };
        let decay = self.decay;
        param.map(|avg| {
            let shape = avg.shape();
            avg * decay + theta.reshape(shape) * (1.0 - decay)
        })
    }
}

/// Initialises every lazily created parameter now, in a fixed order. burn creates parameters
/// on first use; seed the device, build a module, then call this before building the next one,
/// so that each module's init depends only on the seed.
pub fn init_params<M: Module>(module: &M) {
    struct Touch;
    impl ModuleVisitor for Touch {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let _ = param.val();
        }
    }
    module.visit(&mut Touch);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, autodiff, params};
    use burn::nn::{Linear, LinearConfig};

    #[test]
    fn warm_up_decay() {
        let device = autodiff();
        let lin: Linear = LinearConfig::new(2, 2).init(&device);
        let mut ema = Ema::new(&lin, 0.9999);
        assert!((ema.current_decay() - 0.1).abs() < 1e-12);
        ema.update(&lin);
        assert!((ema.current_decay() - 2.0 / 11.0).abs() < 1e-12);
        assert_eq!(Ema::from_parts(lin, 0.9999, 1_000_000).current_decay(), 0.9999);
    }

    #[test]
    fn update_blends_by_parameter() {
        let device = autodiff();
        let a: Linear = LinearConfig::new(3, 2).init(&device);
        // Same parameter ids, new values: what an optimiser step produces.
        let b = a.clone().map(&mut Shift(1.0));
        let mut ema = Ema::new(&a, 0.9999);
        ema.update(&b);
        // d = 0.1: avg = 0.1·a + 0.9·(a + 1) = a + 0.9.
        for ((id_a, va), (id_e, ve)) in params(&a).iter().zip(params(ema.module())) {
            assert_eq!(*id_a, id_e);
            let expect: Vec<f32> = va.iter().map(|x| x + 0.9).collect();
            assert_close(&ve, &expect, 1e-6);
        }
        assert!(!ema.module().weight.val().is_autodiff());
    }

    struct Shift(f32);
    impl ModuleMapper for Shift {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let s = self.0;
            param.map(|t| t + s)
        }
    }
}
