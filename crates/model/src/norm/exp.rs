//! The exponential and the logistic function, fast and branch-free, for the kernels' SiLU.

/// The logistic function through [`exp`].
#[inline(always)]
pub(super) fn sigmoid(u: f32) -> f32 {
    1.0 / (1.0 + exp(-u))
}

/// `e^x` to about 1e-7 relative error, branch-free so that loops over it vectorise (the
/// library's `expf` is a scalar call and was a quarter of this operation's time): `2^n · e^f`
/// with `n = round(x / ln 2)`, `f = x − n ln 2` in ±ln 2 / 2 (ln 2 split in two for exactness)
/// and `e^f` by its Taylor series to degree 7 (truncation error below 1e-8 there). Inputs are
/// clamped to where `e^x` is a normal f32.
#[inline(always)]
pub(super) fn exp(x: f32) -> f32 {
    let x = clamp_exponent(x);
    let shifted = x * std::f32::consts::LOG2_E + ROUND;
    let n = shifted - ROUND;
    let f = x - n * LN2_HI - n * LN2_LO;
    let mut p = 1.0 / 5040.0;
    for c in [1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0] {
        p = p * f + c;
    }
    p * two_to(shifted)
}

/// ln 2 split in two for an exact `x − n ln 2`.
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// Adding 1.5 · 2^23 rounds to the nearest integer in plain SSE2 arithmetic and leaves that
/// integer in the low mantissa bits (`round`/`floor` are library calls on the baseline x86-64
/// target, and a float-to-int cast checks for overflow), so 2^n is built from the bits.
const ROUND: f32 = 12_582_912.0;

/// `x` clamped to where `e^x` is a normal f32.
#[inline(always)]
fn clamp_exponent(x: f32) -> f32 {
    // max/min rather than clamp: they compile to single min/max instructions, clamp's NaN
    // handling to compares and blends.
    #[allow(clippy::manual_clamp)]
    x.max(-87.0).min(88.0)
}

/// 2^n from `shifted = x·log2(e) + ROUND`, whose low mantissa bits hold n.
#[inline(always)]
fn two_to(shifted: f32) -> f32 {
    f32::from_bits(shifted.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(127) << 23)
}

/// [`exp`] with fused multiply-adds, and its polynomial by Estrin's scheme (three dependent
/// steps instead of Horner's seven), for the AVX2 + FMA build: the same approximation, rounded
/// differently (within the same 3e-7, tested). On this project's CPU it runs SiLU in 0.6 of the
/// time of the Horner form.
#[inline(always)]
pub(super) fn exp_fused(x: f32) -> f32 {
    let x = clamp_exponent(x);
    let shifted = x.mul_add(std::f32::consts::LOG2_E, ROUND);
    let n = shifted - ROUND;
    let f = (-n).mul_add(LN2_LO, (-n).mul_add(LN2_HI, x));
    let (f2, f4) = (f * f, f * f * f * f);
    let low = f2.mul_add(f.mul_add(1.0 / 6.0, 0.5), f + 1.0);
    let high = f2.mul_add(f.mul_add(1.0 / 5040.0, 1.0 / 720.0), f.mul_add(1.0 / 120.0, 1.0 / 24.0));
    f4.mul_add(high, low) * two_to(shifted)
}
