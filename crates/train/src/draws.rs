//! Every random draw of a training step as a pure function of (seed, step).
//!
//! Nothing here keeps state between steps, so a resumed run makes exactly the draws an
//! uninterrupted one would: the windows of the batch (a per-epoch permutation seeded by
//! (seed, epoch)), the diffusion steps t, the noise ε (drawn on the CPU and uploaded, because a
//! device generator's state cannot be saved) and the seed of the condition dropout.

use stylemotion_model::SplitMix64;

/// Independent streams of one run, so that e.g. more windows never shift the noise.
#[derive(Clone, Copy, Debug)]
enum Stream {
    Permutation = 1,
    Timesteps = 2,
    Noise = 3,
    Dropout = 4,
    Balanced = 5,
}

/// A generator for `stream` at `index` (a step or an epoch) of the run seeded `seed`.
fn generator(seed: u64, stream: Stream, index: u64) -> SplitMix64 {
    let mut mix = SplitMix64::new(seed ^ (stream as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let base = mix.next_u64();
    let mut mix = SplitMix64::new(base ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    SplitMix64::new(mix.next_u64())
}

/// The order in which epoch `epoch` visits `n` training windows (Fisher–Yates).
pub fn epoch_permutation(seed: u64, epoch: u64, n: usize) -> Vec<usize> {
    let mut rng = generator(seed, Stream::Permutation, epoch);
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        order.swap(i, rng.below(i + 1));
    }
    order
}

/// Picks the windows of each step. Unweighted, step `k` takes positions `k·B .. (k+1)·B` of the
/// endless sequence of epoch permutations, so every window is seen once per epoch; weighted
/// ([`BatchPicker::weighted`]), each step draws its `B` windows independently from the weights.
#[derive(Debug)]
pub struct BatchPicker {
    seed: u64,
    n: usize,
    batch: usize,
    cached: Option<(u64, Vec<usize>)>,
    /// Running sums of the weights, for the weighted draws.
    cumulative: Option<Vec<f64>>,
}

impl BatchPicker {
    /// `n` training windows (> 0), `batch` windows per step (> 0).
    pub fn new(seed: u64, n: usize, batch: usize) -> Self {
        assert!(n > 0 && batch > 0, "BatchPicker needs windows and a positive batch size");
        Self { seed, n, batch, cached: None, cumulative: None }
    }

    /// Draws window `i` with probability ∝ `weights[i]` (finite, ≥ 0, not all 0), with
    /// replacement, from a generator of (seed, step) alone, so a resumed run draws the same.
    pub fn weighted(seed: u64, weights: &[f64], batch: usize) -> Self {
        assert!(
            weights.iter().all(|w| w.is_finite() && *w >= 0.0) && weights.iter().any(|w| *w > 0.0),
            "BatchPicker needs finite, non-negative weights, not all zero"
        );
        let cumulative = weights
            .iter()
            .scan(0.0, |sum, w| {
                *sum += w;
                Some(*sum)
            })
            .collect();
        Self { cumulative: Some(cumulative), ..Self::new(seed, weights.len(), batch) }
    }

    /// Indices into the training windows for step `step` (0-based).
    pub fn pick(&mut self, step: u64) -> Vec<usize> {
        if let Some(cumulative) = &self.cumulative {
            let mut rng = generator(self.seed, Stream::Balanced, step);
            let total = cumulative[self.n - 1];
            return (0..self.batch)
                .map(|_| {
                    let u = rng.uniform() * total;
                    cumulative.partition_point(|&c| c <= u).min(self.n - 1)
                })
                .collect();
        }
        let first = step as u128 * self.batch as u128;
        (0..self.batch as u128)
            .map(|j| {
                let pos = first + j;
                let epoch = (pos / self.n as u128) as u64;
                let at = (pos % self.n as u128) as usize;
                if self.cached.as_ref().is_none_or(|(e, _)| *e != epoch) {
                    self.cached = Some((epoch, epoch_permutation(self.seed, epoch, self.n)));
                }
                self.cached.as_ref().map(|(_, order)| order[at]).unwrap_or(at)
            })
            .collect()
    }
}

/// Each window's weight for a balance of `p` over one label (`OptimConfig::style_balance`,
/// `content_balance`): its label's window count to the power −p, so that every label's share of
/// the draws is ∝ count^(1−p).
pub fn balance_weights(labels: &[usize], p: f64) -> Vec<f64> {
    let mut counts = std::collections::HashMap::new();
    for s in labels {
        *counts.entry(*s).or_insert(0usize) += 1;
    }
    labels.iter().map(|s| (counts[s] as f64).powf(-p)).collect()
}

/// Each window's weight under both balances: the product of its style's and its content's
/// [`balance_weights`], so that either balance alone is the other at p = 0.
pub fn window_weights(styles: &[usize], contents: &[usize], style_p: f64, content_p: f64) -> Vec<f64> {
    let by_style = balance_weights(styles, style_p);
    let by_content = balance_weights(contents, content_p);
    by_style.iter().zip(&by_content).map(|(s, c)| s * c).collect()
}

/// Each label's share of the draws, uniform and under `weights`: (label, before, after), by label.
pub fn label_shares(labels: &[usize], weights: &[f64]) -> Vec<(usize, f64, f64)> {
    let total: f64 = weights.iter().sum();
    let mut shares = std::collections::BTreeMap::new();
    for (s, w) in labels.iter().zip(weights) {
        let share = shares.entry(*s).or_insert((0.0, 0.0));
        share.0 += 1.0 / labels.len() as f64;
        share.1 += w / total;
    }
    shares.into_iter().map(|(s, (before, after))| (s, before, after)).collect()
}

/// Diffusion steps `t` of step `step`, uniform in `0..steps`, one per window.
pub fn timesteps(seed: u64, step: u64, batch: usize, steps: usize) -> Vec<usize> {
    let mut rng = generator(seed, Stream::Timesteps, step);
    (0..batch).map(|_| rng.below(steps)).collect()
}

/// `len` standard normal values for step `step` (Box–Muller on the run's generator).
pub fn noise(seed: u64, step: u64, len: usize) -> Vec<f32> {
    let mut rng = generator(seed, Stream::Noise, step);
    let mut out = Vec::with_capacity(len + 1);
    while out.len() < len {
        let (a, b) = rng.normal_pair();
        out.push(a as f32);
        out.push(b as f32);
    }
    out.truncate(len);
    out
}

/// The generator the model's condition dropout draws from at step `step`.
pub fn dropout_rng(seed: u64, step: u64) -> SplitMix64 {
    generator(seed, Stream::Dropout, step)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_seeded_and_complete() {
        let p = epoch_permutation(3, 0, 50);
        let mut sorted = p.clone();
        sorted.sort();
        assert_eq!(sorted, (0..50).collect::<Vec<_>>());
        assert_eq!(p, epoch_permutation(3, 0, 50));
        assert_ne!(p, epoch_permutation(3, 1, 50));
        assert_ne!(p, epoch_permutation(4, 0, 50));
    }

    #[test]
    fn each_epoch_visits_every_window_once_and_steps_do_not_depend_on_history() {
        let mut picker = BatchPicker::new(9, 10, 4);
        let seen: Vec<usize> = (0..5).flat_map(|k| picker.pick(k)).collect();
        // 20 picks = two epochs of 10 windows.
        for epoch in seen.chunks(10) {
            let mut e = epoch.to_vec();
            e.sort();
            assert_eq!(e, (0..10).collect::<Vec<_>>());
        }
        // A fresh picker asked for step 3 directly (as after a resume) gives the same windows.
        assert_eq!(BatchPicker::new(9, 10, 4).pick(3), seen[12..16].to_vec());
        // A batch larger than the data spans epochs.
        assert_eq!(BatchPicker::new(9, 3, 7).pick(0).len(), 7);
    }

    #[test]
    fn balance_weights_give_every_label_a_share_by_its_count_to_the_power_one_minus_p() {
        // 90 windows of style 0, 10 of style 1.
        let styles: Vec<usize> = (0..100).map(|i| usize::from(i >= 90)).collect();
        let share = |w: &[f64]| w[90..].iter().sum::<f64>() / w.iter().sum::<f64>();
        assert!((share(&balance_weights(&styles, 0.0)) - 0.1).abs() < 1e-12);
        assert!((share(&balance_weights(&styles, 1.0)) - 0.5).abs() < 1e-12);
        assert!((share(&balance_weights(&styles, 0.5)) - 0.25).abs() < 1e-12, "√10 / (√90 + √10)");
    }

    #[test]
    fn both_balances_multiply_and_each_alone_is_the_other_at_zero() {
        // Styles 0 (windows 0..80) and 1 (80..100); content 1 only on windows 90..100.
        let styles: Vec<usize> = (0..100).map(|i| usize::from(i >= 80)).collect();
        let contents: Vec<usize> = (0..100).map(|i| usize::from(i >= 90)).collect();
        assert_eq!(window_weights(&styles, &contents, 0.5, 0.0), balance_weights(&styles, 0.5));
        assert_eq!(window_weights(&styles, &contents, 0.0, 1.0), balance_weights(&contents, 1.0));
        let w = window_weights(&styles, &contents, 1.0, 1.0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(
            close(w[95], 1.0 / (20.0 * 10.0)) && close(w[85], 1.0 / (20.0 * 90.0)) && close(w[0], 1.0 / (80.0 * 90.0))
        );
        // The rare content's share: 10·(1/200) over 10/200 + 10/1800 + 80/7200.
        let rare = label_shares(&contents, &w)[1].2;
        assert!(close(rare, 0.05 / (0.05 + 10.0 / 1800.0 + 80.0 / 7200.0)), "{rare}");
    }

    #[test]
    fn label_shares_report_each_label_before_and_after_the_balance() {
        // Style 3 (90 windows) before style 1 (10): the report is ordered by style.
        let styles: Vec<usize> = (0..100).map(|i| if i < 90 { 3 } else { 1 }).collect();
        let shares = label_shares(&styles, &balance_weights(&styles, 1.0));
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert_eq!(shares.iter().map(|s| s.0).collect::<Vec<_>>(), [1, 3]);
        assert!(close(shares[0].1, 0.1) && close(shares[0].2, 0.5), "{shares:?}");
        assert!(close(shares[1].1, 0.9) && close(shares[1].2, 0.5), "{shares:?}");
    }

    #[test]
    fn weighted_draws_follow_the_weights_and_do_not_depend_on_history() {
        let styles: Vec<usize> = (0..100).map(|i| usize::from(i >= 90)).collect();
        let mut picker = BatchPicker::weighted(4, &balance_weights(&styles, 1.0), 64);
        let drawn: Vec<usize> = (0..200).flat_map(|k| picker.pick(k)).collect();
        let rare = drawn.iter().filter(|&&i| i >= 90).count() as f64 / drawn.len() as f64;
        assert!((rare - 0.5).abs() < 0.02, "rare style drawn {rare}");
        assert!(drawn.iter().all(|&i| i < 100));
        // Every window of the rare style is drawn, not just a few of them.
        assert!((90..100).all(|i| drawn.contains(&i)));
        // A fresh picker asked for step 7 directly (as after a resume) gives the same windows.
        assert_eq!(
            BatchPicker::weighted(4, &balance_weights(&styles, 1.0), 64).pick(7),
            drawn[7 * 64..8 * 64].to_vec()
        );
        // A window of weight 0 is never drawn.
        let mut zero_first = vec![1.0; 10];
        zero_first[0] = 0.0;
        let mut picker = BatchPicker::weighted(1, &zero_first, 50);
        assert!((0..20).flat_map(|k| picker.pick(k)).all(|i| i != 0));
    }

    #[test]
    fn noise_is_standard_normal_and_seeded() {
        let a = noise(1, 5, 20_001);
        assert_eq!(a.len(), 20_001);
        assert_eq!(a, noise(1, 5, 20_001));
        assert_ne!(a[..10], noise(1, 6, 10)[..]);
        let mean = a.iter().map(|&x| x as f64).sum::<f64>() / a.len() as f64;
        let var = a.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / a.len() as f64;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "mean {mean}, var {var}");
        let t = timesteps(1, 5, 1000, 10);
        assert!(t.iter().all(|&x| x < 10));
        assert_eq!(t, timesteps(1, 5, 1000, 10));
        assert_eq!(dropout_rng(2, 3).next_u64(), dropout_rng(2, 3).next_u64());
    }
}
