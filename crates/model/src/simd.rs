//! Whether the CPU runs AVX2 and FMA, for the kernels that carry a second build of their inner
//! loops for them (the crate is built for the baseline x86-64 target, 4-wide SSE2 without FMA,
//! so that its binaries run on any x86-64 machine).

use std::sync::OnceLock;

/// True on an x86-64 CPU with AVX2 and FMA (checked once per process).
pub fn avx2_fma() -> bool {
    static DETECTED: OnceLock<bool> = OnceLock::new();
    *DETECTED.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        return is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        false
    })
}
