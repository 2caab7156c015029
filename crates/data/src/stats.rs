//! Per-channel normalisation statistics of the training windows.

use serde::{Deserialize, Serialize};

/// Mean and standard deviation per channel. Contact channels keep mean 0 and std 1: they are
/// targets in {0, 1}, not inputs to normalise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

/// The floor under every std: constant channels (an end joint that never turns) would otherwise
/// turn float noise into large normalised values.
pub const STD_FLOOR: f64 = 1e-3;

impl NormStats {
    /// Statistics over the given frames (rows of `width` values); the last `unnormalised`
    /// channels get mean 0, std 1.
    pub fn from_rows<'a>(rows: impl Iterator<Item = &'a [f32]>, width: usize, unnormalised: usize) -> NormStats {
        let mut sum = vec![0.0f64; width];
        let mut sq = vec![0.0f64; width];
        let mut n = 0usize;
        for row in rows {
            for (c, v) in row.iter().enumerate() {
                sum[c] += *v as f64;
                sq[c] += (*v as f64) * (*v as f64);
            }
            n += 1;
        }
        let n = n.max(1) as f64;
        let mut mean = Vec::with_capacity(width);
        let mut std = Vec::with_capacity(width);
        for c in 0..width {
            if c >= width - unnormalised {
                mean.push(0.0);
                std.push(1.0);
                continue;
            }
            let m = sum[c] / n;
            let var = (sq[c] / n - m * m).max(0.0);
            mean.push(m as f32);
            std.push(var.sqrt().max(STD_FLOOR) as f32);
        }
        NormStats { mean, std }
    }

    pub fn normalise(&self, row: &mut [f32]) {
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = (*v - m) / s;
        }
    }

    pub fn denormalise(&self, row: &mut [f32]) {
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = *v * s + m;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_hand_computed_values_and_invert() {
        let rows: Vec<[f32; 3]> = vec![[1.0, 5.0, 1.0], [3.0, 5.0, 0.0]];
        let s = NormStats::from_rows(rows.iter().map(|r| r.as_slice()), 3, 1);
        assert_eq!(s.mean, vec![2.0, 5.0, 0.0]);
        assert_eq!(s.std, vec![1.0, STD_FLOOR as f32, 1.0]);
        let mut r = [3.0f32, 5.0, 1.0];
        s.normalise(&mut r);
        assert_eq!(r, [1.0, 0.0, 1.0]);
        s.denormalise(&mut r);
        assert_eq!(r, [3.0, 5.0, 1.0]);
    }
}
