//! Seeded draws that other threads cannot disturb.

use std::sync::Mutex;

use burn::module::Module;
use burn::prelude::*;

use crate::ema::init_params;

/// Held while a seeded draw runs; one for the process, as the backend's generator is.
static SEEDED: Mutex<()> = Mutex::new(());

/// Runs `draw` with `device`'s random generator seeded to `seed`, holding a process-wide lock.
/// The generator is shared by every thread of the process, so two seeded initialisations at once
/// (the tests of one binary, which run in parallel, or two trainers in one process) interleaved
/// their draws, and neither got the weights its seed names: a seeded run then differed from its
/// own repeat.
pub fn seeded<T>(device: &Device, seed: u64, draw: impl FnOnce() -> T) -> T {
    let _held = SEEDED.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    device.seed(seed);
    draw()
}

/// Builds one module with `build` and initialises its parameters ([`init_params`]) from `seed`,
/// under [`seeded`]'s lock: the seeded module of tests, benches and classifier training.
pub fn seeded_module<M: Module>(device: &Device, seed: u64, build: impl FnOnce() -> M) -> M {
    seeded(device, seed, || {
        let module = build();
        init_params(&module);
        module
    })
}
