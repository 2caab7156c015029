//! Gaussian smoothing along time, with edges held (scipy's `mode="nearest"`).

use crate::geom::Vec3;

/// Normalised Gaussian weights for offsets `-r..=r`, `r = ceil(3σ)`.
pub fn gaussian_kernel(sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as i64;
    let w: Vec<f64> = (-r..=r).map(|i| (-(i as f64).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|x| x / sum).collect()
}

/// Each value replaced by the Gaussian-weighted mean of its neighbours in time.
pub fn smooth_vec3(values: &[Vec3], sigma: f64) -> Vec<Vec3> {
    let k = gaussian_kernel(sigma);
    let r = (k.len() / 2) as i64;
    let n = values.len() as i64;
    (0..n)
        .map(|i| {
            k.iter().enumerate().fold(Vec3::ZERO, |acc, (o, w)| {
                let j = (i + o as i64 - r).clamp(0, n - 1) as usize;
                acc + values[j] * *w
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_sums_to_one_and_constant_signals_stay() {
        let k = gaussian_kernel(2.0);
        assert_eq!(k.len(), 13);
        assert!((k.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let v = vec![Vec3::new(1.0, 2.0, 3.0); 7];
        for s in smooth_vec3(&v, 2.0) {
            assert!((s - v[0]).norm() < 1e-12);
        }
    }

    #[test]
    fn smoothing_a_step_spreads_it() {
        let v: Vec<Vec3> = (0..20).map(|i| Vec3::new(if i < 10 { 0.0 } else { 1.0 }, 0.0, 0.0)).collect();
        let s = smooth_vec3(&v, 1.5);
        assert!(s[9].x() > 0.2 && s[9].x() < 0.5 && s[10].x() > 0.5 && s[10].x() < 0.8);
        assert_eq!(s[0].x(), 0.0);
        assert!((s[19].x() - 1.0).abs() < 1e-12);
    }
}
