//! The per-set metrics of docs/design.md §7 on classifier features and world joint positions:
//! recognition accuracy (§3.2), diversity (§3.3), multimodality (§3.4), foot skating (§3.5a, the
//! motion crate's), jitter (§3.6), and mean ± 95 % confidence interval over repeats (§3.4).

use serde::{Deserialize, Serialize};
use stylemotion_data::rig::Rig;
use stylemotion_model::SplitMix64;
use stylemotion_motion::contacts::{foot_skating_ratio, ContactThresholds};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::{Motion, Vec3};

/// Pairs drawn for diversity (S_d of the action-to-motion code).
pub const DIVERSITY_PAIRS: usize = 200;
/// Pairs drawn per class for multimodality (S_l of the action-to-motion code).
pub const MULTIMODALITY_PAIRS: usize = 20;

/// Fraction of `predicted` equal to `labels`.
pub fn accuracy(predicted: &[usize], labels: &[usize]) -> f64 {
    assert_eq!(predicted.len(), labels.len());
    if labels.is_empty() {
        return 0.0;
    }
    predicted.iter().zip(labels).filter(|(p, l)| p == l).count() as f64 / labels.len() as f64
}

/// Accuracy per true class (`None` for a class with no sample).
pub fn per_class_accuracy(predicted: &[usize], labels: &[usize], classes: usize) -> Vec<Option<f64>> {
    let mut hits = vec![0usize; classes];
    let mut total = vec![0usize; classes];
    for (&p, &l) in predicted.iter().zip(labels) {
        total[l] += 1;
        hits[l] += usize::from(p == l);
    }
    hits.iter().zip(&total).map(|(&h, &t)| (t > 0).then(|| h as f64 / t as f64)).collect()
}

/// `confusion[true][predicted]` counts.
pub fn confusion(predicted: &[usize], labels: &[usize], classes: usize) -> Vec<Vec<usize>> {
    let mut m = vec![vec![0usize; classes]; classes];
    for (&p, &l) in predicted.iter().zip(labels) {
        m[l][p] += 1;
    }
    m
}

fn distance(features: &[f32], d: usize, i: usize, j: usize) -> f64 {
    let (a, b) = (&features[i * d..(i + 1) * d], &features[j * d..(j + 1) * d]);
    a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>().sqrt()
}

/// Mean feature distance over `pairs` index pairs drawn uniformly, with replacement, over all
/// samples (the action-to-motion protocol; a pair may repeat an index, as there).
pub fn diversity(features: &[f32], d: usize, pairs: usize, rng: &mut SplitMix64) -> f64 {
    let n = features.len() / d;
    if n == 0 || pairs == 0 {
        return 0.0;
    }
    (0..pairs).map(|_| distance(features, d, rng.below(n), rng.below(n))).sum::<f64>() / pairs as f64
}

/// Mean feature distance within a class: for every class with at least two samples, `pairs`
/// pairs of two different samples of that class, drawn with replacement across pairs. Classes
/// with fewer than two samples are left out of the mean (the action-to-motion code would count
/// them as zero, which makes the figure depend on how many classes a small set happens to miss).
pub fn multimodality(features: &[f32], d: usize, classes: &[usize], pairs: usize, rng: &mut SplitMix64) -> f64 {
    let mut members: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, &c) in classes.iter().enumerate() {
        members.entry(c).or_default().push(i);
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for idx in members.values().filter(|m| m.len() >= 2) {
        for _ in 0..pairs {
            let a = rng.below(idx.len());
            let b = (a + 1 + rng.below(idx.len() - 1)) % idx.len();
            sum += distance(features, d, idx[a], idx[b]);
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

/// Mean jerk magnitude (third finite difference × fps³) over frames and joints, in the units of
/// `positions` per s³; `positions` are frame-major `[frame * joints + joint]`.
pub fn jitter(positions: &[Vec3], joints: usize, fps: f64) -> f64 {
    let frames = positions.len() / joints.max(1);
    if frames < 4 {
        return 0.0;
    }
    let p = |t: usize, k: usize| positions[t * joints + k];
    let mut sum = 0.0;
    for t in 0..frames - 3 {
        for k in 0..joints {
            let jerk = p(t + 3, k) - p(t + 2, k) * 3.0 + p(t + 1, k) * 3.0 - p(t, k);
            sum += jerk.norm();
        }
    }
    sum / ((frames - 3) * joints) as f64 * fps.powi(3)
}

/// Features that see motion dynamics, for a second FID beside the content classifier's (whose
/// time-averaged features cannot see jitter or sliding): per joint, the log of the mean speed
/// (m/s), acceleration (m/s²) and jerk (m/s³) of its world position, `3 × joints` values.
pub fn dynamics_features(motion: &Motion, rig: &Rig) -> Vec<f32> {
    let n = rig.skeleton.len();
    let world = world_positions(motion);
    let fps = motion.fps();
    let frames = world.len() / n.max(1);
    let p = |t: usize, k: usize| world[t * n + k] * (1.0 / rig.units_per_metre);
    let mut out = Vec::with_capacity(3 * n);
    for k in 0..n {
        let mean = |order: usize| {
            let count = frames.saturating_sub(order).max(1);
            let sum: f64 = (0..frames.saturating_sub(order))
                .map(|t| match order {
                    1 => (p(t + 1, k) - p(t, k)).norm(),
                    2 => (p(t + 2, k) - p(t + 1, k) * 2.0 + p(t, k)).norm(),
                    _ => (p(t + 3, k) - p(t + 2, k) * 3.0 + p(t + 1, k) * 3.0 - p(t, k)).norm(),
                })
                .sum();
            sum / count as f64 * fps.powi(order as i32)
        };
        out.extend([1, 2, 3].map(|order| (mean(order) + 1e-3).ln() as f32));
    }
    out
}

/// Foot-skating ratio and jitter (m/s³) of one clip on `rig`'s skeleton.
pub fn motion_metrics(motion: &Motion, rig: &Rig, thresholds: ContactThresholds) -> (f64, f64) {
    let n = rig.skeleton.len();
    let world = world_positions(motion);
    let fps = motion.fps();
    let skating = foot_skating_ratio(&world, n, &rig.keys.feet, fps, rig.units_per_metre, thresholds);
    let metres: Vec<Vec3> = world.iter().map(|p| *p * (1.0 / rig.units_per_metre)).collect();
    (skating, jitter(&metres, n, fps))
}

/// Jitter (m/s³) of one clip on `rig`'s skeleton, as [`motion_metrics`] measures it.
pub fn motion_jitter(motion: &Motion, rig: &Rig) -> f64 {
    let metres: Vec<Vec3> = world_positions(motion).iter().map(|p| *p * (1.0 / rig.units_per_metre)).collect();
    jitter(&metres, rig.skeleton.len(), motion.fps())
}

/// Mean ± 1.96·σ/√R over R repeats (σ with denominator R, as the action-to-motion code).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanCi {
    pub mean: f64,
    pub ci95: f64,
    pub values: Vec<f64>,
}

impl MeanCi {
    pub fn of(values: Vec<f64>) -> MeanCi {
        let r = values.len().max(1) as f64;
        let mean = values.iter().sum::<f64>() / r;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / r;
        MeanCi { mean, ci95: 1.96 * var.sqrt() / r.sqrt(), values }
    }

    /// `mean ± ci` with `digits` decimals.
    pub fn show(&self, digits: usize) -> String {
        format!("{:.*} ± {:.*}", digits, self.mean, digits, self.ci95)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_data::{load_or_prepare, PrepareSettings};
    use stylemotion_motion::synthetic::write_labelled_folder;

    #[test]
    fn accuracy_confusion_and_per_class() {
        let (p, l) = ([0, 1, 1, 2, 2], [0, 1, 2, 2, 1]);
        assert_eq!(accuracy(&p, &l), 0.6);
        assert_eq!(confusion(&p, &l, 3), vec![vec![1, 0, 0], vec![0, 1, 1], vec![0, 1, 1]]);
        assert_eq!(per_class_accuracy(&p, &l, 4), vec![Some(1.0), Some(0.5), Some(0.5), None]);
    }

    #[test]
    fn diversity_of_known_points() {
        // Two points 5 apart: a random pair is either the same point (0) or the two (5), each
        // with probability 1/2, so the mean tends to 2.5.
        let f = [0.0f32, 0.0, 3.0, 4.0];
        let mut rng = SplitMix64::new(1);
        let div = diversity(&f, 2, 20000, &mut rng);
        assert!((div - 2.5).abs() < 0.05, "{div}");
        // All samples equal: no diversity at all.
        assert_eq!(diversity(&[1.0; 10], 2, 200, &mut rng), 0.0);
    }

    #[test]
    fn multimodality_of_known_classes() {
        // Class 0: two points 5 apart; class 1: two points 1 apart; class 2: a single sample,
        // left out. Every within-class pair is the class's two different points: (5 + 1) / 2.
        let f = [0.0f32, 0.0, 3.0, 4.0, 10.0, 10.0, 10.0, 11.0, 50.0, 50.0];
        let classes = [0, 0, 1, 1, 2];
        let mut rng = SplitMix64::new(2);
        let mm = multimodality(&f, 2, &classes, 20, &mut rng);
        assert!((mm - 3.0).abs() < 1e-9, "{mm}");
        // Diversity over the same points is larger: the classes are far apart.
        assert!(diversity(&f, 2, 2000, &mut rng) > 10.0);
        assert_eq!(multimodality(&f, 2, &[0, 1, 2, 3, 4], 20, &mut rng), 0.0);
    }

    #[test]
    fn jitter_of_known_trajectories() {
        // Constant velocity and constant acceleration have no jerk; x = t³ has jerk 6 everywhere.
        let fps = 10.0;
        let line: Vec<Vec3> = (0..10).map(|f| Vec3::new(f as f64 * 0.1, 0.0, 0.0)).collect();
        assert!(jitter(&line, 1, fps).abs() < 1e-9);
        let parabola: Vec<Vec3> = (0..10).map(|f| Vec3::new(0.0, (f as f64 / fps).powi(2), 0.0)).collect();
        assert!(jitter(&parabola, 1, fps).abs() < 1e-6);
        let cubic: Vec<Vec3> = (0..10).map(|f| Vec3::new(0.0, 0.0, (f as f64 / fps).powi(3))).collect();
        assert!((jitter(&cubic, 1, fps) - 6.0).abs() < 1e-6, "{}", jitter(&cubic, 1, fps));
    }

    #[test]
    fn skating_and_jitter_of_synthetic_clips_with_known_sliding() {
        let dir = std::env::temp_dir().join(format!("stylemotion-eval-metrics-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_labelled_folder(&dir.join("data"), &[("walk", "old"), ("run", "old")], 40).unwrap();
        let (ds, _) = load_or_prepare(&dir.join("data"), &PrepareSettings::default(), &dir.join("cache")).unwrap();
        let rig = ds.rig().unwrap();
        let th = ContactThresholds::default();
        let n = rig.skeleton.len();
        // The rig's rest pose standing still: nothing slides, nothing jitters.
        let mut still = Motion::rest(&rig.skeleton, 30, 1.0 / 30.0);
        for f in 0..30 {
            still.rotations[f * n..(f + 1) * n].copy_from_slice(&rig.fixed_rotations);
        }
        let (skate, jit) = motion_metrics(&still, &rig, th);
        assert_eq!(skate, 0.0);
        assert!(jit < 1e-9, "{jit}");
        // The same pose gliding at 1 m/s (above the 0.5 m/s limit) with the feet on their floor:
        // every frame pair skates; the motion is uniform, so still no jerk.
        let mut glide = still.clone();
        let step = rig.units_per_metre / 30.0;
        for f in 0..30 {
            let i = f * n + rig.keys.pelvis;
            glide.translations[i] = still.translations[i] + Vec3::new(step * f as f64, 0.0, 0.0);
        }
        let (skate, jit) = motion_metrics(&glide, &rig, th);
        assert_eq!(skate, 1.0);
        assert!(jit < 1e-6, "{jit}");
        // Gliding at 0.3 m/s is below the limit.
        let mut slow = still.clone();
        for f in 0..30 {
            let i = f * n + rig.keys.pelvis;
            slow.translations[i] = still.translations[i] + Vec3::new(0.3 * step * f as f64, 0.0, 0.0);
        }
        assert_eq!(motion_metrics(&slow, &rig, th).0, 0.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn mean_and_confidence_interval() {
        let m = MeanCi::of(vec![1.0, 3.0]);
        assert_eq!(m.mean, 2.0);
        assert!((m.ci95 - 1.96 / 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(m.show(2), "2.00 ± 1.39");
        assert_eq!(MeanCi::of(vec![4.0]).ci95, 0.0);
    }
}
