//! Fréchet distance between two sets of classifier features (docs/design.md §7):
//!
//! FID = ‖μ₁ − μ₂‖² + Tr(Σ₁ + Σ₂ − 2 (Σ₁^{1/2} Σ₂ Σ₁^{1/2})^{1/2}).
//!
//! Tr((Σ₁Σ₂)^{1/2}) equals Tr((Σ₁^{1/2} Σ₂ Σ₁^{1/2})^{1/2}), and the second matrix is symmetric
//! positive semi-definite, so both roots come from a symmetric eigen-decomposition (nalgebra's
//! `SymmetricEigen`, f64) instead of a general matrix square root: no complex parts to drop. Eigenvalues that rounding
//! pushes slightly below zero are clamped to zero, which is what makes a singular covariance
//! (fewer samples than features) safe without scipy's ε·I retry.

use nalgebra::{DMatrix, SymmetricEigen};

/// Mean and covariance (denominator n − 1, as numpy's `np.cov`) of `n` rows of `d` features.
#[derive(Clone, Debug, PartialEq)]
pub struct Gaussian {
    pub d: usize,
    pub mean: Vec<f64>,
    /// Row-major `d × d`.
    pub cov: Vec<f64>,
}

impl Gaussian {
    /// Statistics of `features` (row-major, `n × d`); `n` must be at least 2.
    pub fn of(features: &[f32], d: usize) -> Gaussian {
        assert!(d > 0 && features.len().is_multiple_of(d), "features must be n × d");
        let n = features.len() / d;
        assert!(n >= 2, "a covariance needs at least two samples, got {n}");
        let mut mean = vec![0.0f64; d];
        for row in features.chunks_exact(d) {
            for (m, &v) in mean.iter_mut().zip(row) {
                *m += v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut cov = vec![0.0f64; d * d];
        let mut centred = vec![0.0f64; d];
        for row in features.chunks_exact(d) {
            for ((c, &v), m) in centred.iter_mut().zip(row).zip(&mean) {
                *c = v as f64 - m;
            }
            for i in 0..d {
                let ci = centred[i];
                for j in i..d {
                    cov[i * d + j] += ci * centred[j];
                }
            }
        }
        for i in 0..d {
            for j in i..d {
                let v = cov[i * d + j] / (n - 1) as f64;
                cov[i * d + j] = v;
                cov[j * d + i] = v;
            }
        }
        Gaussian { d, mean, cov }
    }
}

/// `d × d` row-major values as a matrix.
fn matrix(values: &[f64], d: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(d, d, values)
}

/// The symmetric PSD square root `V diag(√max(λ, 0)) Vᵀ` of a symmetric matrix.
fn sqrt_psd_matrix(a: DMatrix<f64>) -> DMatrix<f64> {
    let eigen = SymmetricEigen::new(a);
    let roots = eigen.eigenvalues.map(|l| l.max(0.0).sqrt());
    &eigen.eigenvectors * DMatrix::from_diagonal(&roots) * eigen.eigenvectors.transpose()
}

/// The symmetric PSD square root of a row-major `d × d` matrix, row-major.
pub fn sqrt_psd(a: &[f64], d: usize) -> Vec<f64> {
    // nalgebra stores columns first; the transpose's storage is the row-major order.
    sqrt_psd_matrix(matrix(a, d)).transpose().as_slice().to_vec()
}

/// The Fréchet distance between two Gaussians of the same dimension.
pub fn frechet_distance(a: &Gaussian, b: &Gaussian) -> f64 {
    let (mean_term, spread_term) = frechet_terms(a, b);
    // Rounding can leave a tiny negative value for identical sets.
    (mean_term + spread_term).max(0.0)
}

/// The Fréchet distance's two terms: ‖μ_a − μ_b‖² (shifted means) and
/// Tr(Σ_a + Σ_b − 2 (Σ_a Σ_b)^{1/2}) (spread and correlation), unclamped.
pub fn frechet_terms(a: &Gaussian, b: &Gaussian) -> (f64, f64) {
    assert_eq!(a.d, b.d, "feature dimensions differ");
    let d = a.d;
    let mean_term: f64 = a.mean.iter().zip(&b.mean).map(|(x, y)| (x - y).powi(2)).sum();
    let s = sqrt_psd_matrix(matrix(&a.cov, d));
    let m = &s * matrix(&b.cov, d) * &s;
    // Symmetrise away rounding so the eigen-solver sees an exactly symmetric matrix.
    let m = (&m + m.transpose()) * 0.5;
    let tr_sqrt: f64 = m.symmetric_eigenvalues().iter().map(|&l| l.max(0.0).sqrt()).sum();
    let trace = |c: &[f64]| (0..d).map(|i| c[i * d + i]).sum::<f64>();
    (mean_term, trace(&a.cov) + trace(&b.cov) - 2.0 * tr_sqrt)
}

/// FID between two feature sets (row-major `n × d` each).
pub fn fid(a: &[f32], b: &[f32], d: usize) -> f64 {
    frechet_distance(&Gaussian::of(a, d), &Gaussian::of(b, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_model::SplitMix64;

    /// `n` samples of `mean + L z`, z standard normal, for a row-major lower-triangular `l`.
    fn samples(n: usize, mean: &[f64], l: &[f64], seed: u64) -> Vec<f32> {
        let d = mean.len();
        let mut rng = SplitMix64::new(seed);
        let mut normal = || rng.normal_pair().0;
        let mut out = Vec::with_capacity(n * d);
        for _ in 0..n {
            let z: Vec<f64> = (0..d).map(|_| normal()).collect();
            for i in 0..d {
                out.push((mean[i] + (0..d).map(|k| l[i * d + k] * z[k]).sum::<f64>()) as f32);
            }
        }
        out
    }

    #[test]
    fn a_set_against_itself_is_zero() {
        let l = [1.0, 0.0, 0.0, 0.5, 2.0, 0.0, -0.3, 0.7, 0.4];
        let x = samples(500, &[1.0, -2.0, 0.5], &l, 1);
        let f = fid(&x, &x, 3);
        assert!(f.abs() < 1e-9, "{f}");
    }

    #[test]
    fn diagonal_gaussians_match_the_closed_form() {
        // Exact statistics: FID = ‖μa − μb‖² + Σ (√a_i − √b_i)² for commuting (diagonal) covariances.
        let d = 3;
        let diag = |v: [f64; 3]| {
            let mut c = vec![0.0; 9];
            (0..3).for_each(|i| c[i * 3 + i] = v[i]);
            c
        };
        let a = Gaussian { d, mean: vec![0.0, 1.0, 2.0], cov: diag([4.0, 1.0, 0.25]) };
        let b = Gaussian { d, mean: vec![1.0, 1.0, 0.0], cov: diag([1.0, 9.0, 0.25]) };
        let expected = (1.0 + 0.0 + 4.0) + (2.0f64 - 1.0).powi(2) + (1.0f64 - 3.0).powi(2) + 0.0;
        let got = frechet_distance(&a, &b);
        assert!((got - expected).abs() < 1e-10, "{got} vs {expected}");
    }

    #[test]
    fn rotated_commuting_gaussians_match_the_closed_form() {
        // Σa = R diag(a) Rᵀ and Σb = R diag(b) Rᵀ share eigenvectors, so the trace term is
        // Σ (√a_i − √b_i)² whatever the rotation: this checks the square roots off the diagonal.
        let (c, s) = (0.6f64, 0.8f64);
        let r = [c, -s, s, c];
        let make = |e: [f64; 2]| {
            let mut m = vec![0.0; 4];
            for i in 0..2 {
                for j in 0..2 {
                    m[i * 2 + j] = (0..2).map(|k| r[i * 2 + k] * e[k] * r[j * 2 + k]).sum();
                }
            }
            m
        };
        let a = Gaussian { d: 2, mean: vec![0.0, 0.0], cov: make([9.0, 1.0]) };
        let b = Gaussian { d: 2, mean: vec![3.0, 4.0], cov: make([4.0, 16.0]) };
        let expected = 25.0 + (3.0f64 - 2.0).powi(2) + (1.0f64 - 4.0).powi(2);
        let got = frechet_distance(&a, &b);
        assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
    }

    #[test]
    fn sampled_gaussians_approach_the_closed_form_and_singular_covariances_are_safe() {
        let d = 2;
        let x = samples(20000, &[0.0, 0.0], &[1.0, 0.0, 0.0, 2.0], 2);
        let y = samples(20000, &[1.0, 0.0], &[3.0, 0.0, 0.0, 2.0], 3);
        // 1 + (1 − 3)² + (2 − 2)² = 5.
        let f = fid(&x, &y, d);
        assert!((f - 5.0).abs() < 0.15, "{f}");
        // Fewer samples than features: the covariance is singular, the distance still finite.
        let few = samples(3, &[0.0; 6], &identity(6), 4);
        let other = samples(3, &[1.0; 6], &identity(6), 5);
        let f = fid(&few, &other, 6);
        assert!(f.is_finite() && f > 0.0, "{f}");
        let sq = sqrt_psd(&[4.0, 0.0, 0.0, 0.0], 2);
        assert_eq!(sq, vec![2.0, 0.0, 0.0, 0.0]);
    }

    fn identity(d: usize) -> Vec<f64> {
        let mut m = vec![0.0; d * d];
        (0..d).for_each(|i| m[i * d + i] = 1.0);
        m
    }
}

#[cfg(test)]
mod evaluation_size {
    use super::*;
    use stylemotion_model::SplitMix64;

    fn correlated(n: usize, d: usize, seed: u64) -> Vec<f32> {
        let mut rng = SplitMix64::new(seed);
        let mut normal = || rng.normal_pair().0;
        let mut out = Vec::new();
        for _ in 0..n {
            let z: Vec<f64> = (0..d).map(|_| normal()).collect();
            for i in 0..d {
                out.push((z[i] + 0.5 * z[(i + 1) % d] * (i as f64 / d as f64)) as f32);
            }
        }
        out
    }

    /// At the evaluation's size (128 features), a set against itself is still 0, and the
    /// estimate between two samples of one distribution shrinks as N grows (FID's known upward
    /// bias, about proportional to 1/N).
    #[test]
    fn at_evaluation_size_self_is_zero_and_bias_shrinks_with_n() {
        let d = 128;
        let x = correlated(2000, d, 1);
        assert!(fid(&x, &x, d) < 1e-6);
        let at = |n: usize| fid(&correlated(n, d, 10 + n as u64), &x, d);
        let (small, medium, large) = (at(200), at(1000), at(4000));
        assert!(small > medium && medium > large, "{small} {medium} {large}");
        assert!(large < 0.3 * small, "{small} {large}");
    }
}
