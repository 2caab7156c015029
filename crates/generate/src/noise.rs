//! Seeded Gaussian noise drawn on the host and uploaded, so that a seed gives the same samples on
//! every run and every backend (a device RNG would tie the output to the backend).

use burn::prelude::*;
use stylemotion_model::SplitMix64;

/// One independent stream per sample: sample `i` of seed `s` is the same whatever the batch size.
pub struct Noise {
    streams: Vec<SplitMix64>,
    spare: Vec<Option<f32>>,
}

impl Noise {
    pub fn new(seed: u64, batch: usize) -> Self {
        let mut seeds = SplitMix64::new(seed ^ 0x5EED_5EED_5EED_5EED);
        Self { streams: (0..batch).map(|_| SplitMix64::new(seeds.next_u64())).collect(), spare: vec![None; batch] }
    }

    pub fn batch(&self) -> usize {
        self.streams.len()
    }

    /// A standard normal `[B, channels, frames]` tensor, sample `i` from stream `i`.
    pub fn next(&mut self, channels: usize, frames: usize, device: &Device) -> Tensor<3> {
        let b = self.streams.len();
        let mut values = Vec::with_capacity(b * channels * frames);
        for i in 0..b {
            for _ in 0..channels * frames {
                values.push(self.normal(i));
            }
        }
        Tensor::from_data(TensorData::new(values, [b, channels, frames]), device)
    }

    /// Box–Muller: two normals per pair of uniforms; the second is kept for the next call.
    fn normal(&mut self, i: usize) -> f32 {
        if let Some(z) = self.spare[i].take() {
            return z;
        }
        let (c, s) = self.streams[i].normal_pair();
        self.spare[i] = Some(s as f32);
        c as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_standard_normal_independent_of_batch_size() {
        let d = Device::flex();
        let a: Vec<f32> = Noise::new(3, 2).next(4, 500, &d).into_data().try_to_vec::<f32>().unwrap();
        let b: Vec<f32> = Noise::new(3, 1).next(4, 500, &d).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(&a[..2000], &b[..]);
        assert_ne!(&a[..2000], &a[2000..]);
        let c: Vec<f32> = Noise::new(4, 1).next(4, 500, &d).into_data().try_to_vec::<f32>().unwrap();
        assert_ne!(b, c);
        let n = a.len() as f64;
        let mean = a.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = a.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        assert!(mean.abs() < 0.05 && (var - 1.0).abs() < 0.07, "mean {mean}, var {var}");
    }
}
