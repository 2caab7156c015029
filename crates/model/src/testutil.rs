//! Helpers shared by the unit tests.

use burn::module::{ModuleVisitor, Param, ParamId};
use burn::prelude::*;

pub fn plain() -> Device {
    Device::flex()
}

pub fn autodiff() -> Device {
    Device::flex().autodiff()
}

/// `[b, c, t]` tensor from row-major values.
pub fn t3(values: &[f32], shape: [usize; 3], device: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(values.to_vec(), shape), device)
}

/// A `[n]` int tensor of labels or steps.
pub fn ints(v: &[i64], device: &Device) -> Tensor<1, Int> {
    Tensor::from_ints(v, device)
}

pub fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("f32 tensor")
}

/// Every float parameter's id and values, in visiting order.
pub fn params<M: Module>(module: &M) -> Vec<(ParamId, Vec<f32>)> {
    struct Snap(Vec<(ParamId, Vec<f32>)>);
    impl ModuleVisitor for Snap {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push((param.id, floats(param.val().without_autodiff())));
        }
    }
    let mut snap = Snap(Vec::new());
    module.visit(&mut snap);
    snap.0
}

pub fn assert_close(a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len(), "lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol, "element {i}: {x} vs {y} (tolerance {tol})");
    }
}

/// burn's flex generator is shared by every thread: tests that seed it or draw from it hold
/// this lock so that a seed is followed by exactly the draws of that test.
pub fn rng_lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Parameter values only (ids are random per build), in visiting order.
pub fn values<M: Module>(module: &M) -> Vec<Vec<f32>> {
    params(module).into_iter().map(|(_, v)| v).collect()
}
