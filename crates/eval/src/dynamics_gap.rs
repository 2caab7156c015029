//! Where a set's dynamics differ from real motion: the dynamics FID split into its mean and
//! covariance terms, and per joint the ratio of generated to real speed, acceleration and jerk.
//!
//! The dynamics FID ([`crate::metrics::dynamics_features`]) is one number over `3 × joints`
//! features; this says which joints and which order of derivative make it, so that a recipe can
//! be aimed at them.

use serde::{Deserialize, Serialize};

use crate::fid::{frechet_terms, Gaussian};

/// One joint's generated/real ratios of the per-window mean speed, acceleration and jerk (the
/// exponent of the difference of the features' means, which are logs: geometric-mean ratios).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDynamics {
    pub joint: String,
    pub speed_ratio: f64,
    pub acceleration_ratio: f64,
    pub jerk_ratio: f64,
}

impl JointDynamics {
    /// The largest |log ratio| of the three: how far this joint is from real motion.
    pub fn worst_log_ratio(&self) -> f64 {
        [self.speed_ratio, self.acceleration_ratio, self.jerk_ratio].iter().map(|r| r.ln().abs()).fold(0.0, f64::max)
    }
}

/// The dynamics FID of a set against the real test windows, taken apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicsGap {
    /// The whole Fréchet distance of the pooled set.
    pub fid: f64,
    /// |μ_generated − μ_real|²: what shifted means account for.
    pub mean_term: f64,
    /// The rest: differences of spread and correlation.
    pub covariance_term: f64,
    /// Every joint, farthest from real first.
    pub joints: Vec<JointDynamics>,
}

impl DynamicsGap {
    /// `generated` and `real` are Gaussians of dynamics features (`3 × joints`, per joint: speed,
    /// acceleration, jerk); `joints` names the joints in skeleton order.
    pub fn of(generated: &Gaussian, real: &Gaussian, joints: &[String]) -> DynamicsGap {
        assert_eq!(generated.d, 3 * joints.len(), "dynamics features are 3 per joint");
        assert_eq!(generated.d, real.d, "feature dimensions differ");
        let (mean_term, spread_term) = frechet_terms(generated, real);
        let fid = (mean_term + spread_term).max(0.0);
        let ratio = |i: usize| (generated.mean[i] - real.mean[i]).exp();
        let mut rows: Vec<JointDynamics> = joints
            .iter()
            .enumerate()
            .map(|(k, name)| JointDynamics {
                joint: name.clone(),
                speed_ratio: ratio(3 * k),
                acceleration_ratio: ratio(3 * k + 1),
                jerk_ratio: ratio(3 * k + 2),
            })
            .collect();
        rows.sort_by(|a, b| b.worst_log_ratio().total_cmp(&a.worst_log_ratio()));
        DynamicsGap { fid, mean_term, covariance_term: (fid - mean_term).max(0.0), joints: rows }
    }

    /// A markdown table of the joints, farthest from real first.
    pub fn markdown(&self, what: &str) -> String {
        let mut md = format!(
            "\n## Where the dynamics differ ({what})\n\n\
             Dynamics FID of all repeats' clips pooled: {:.2} = {:.2} from shifted means + {:.2} from \
             spread and correlation. Generated / real, per joint, of the per-window mean speed, \
             acceleration and jerk (geometric means over windows):\n\n\
             | joint | speed | acceleration | jerk |\n|---|---|---|---|\n",
            self.fid, self.mean_term, self.covariance_term
        );
        for j in &self.joints {
            md.push_str(&format!(
                "| {} | {:.2} | {:.2} | {:.2} |\n",
                j.joint, j.speed_ratio, j.acceleration_ratio, j.jerk_ratio
            ));
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gaussian(mean: Vec<f64>, var: f64) -> Gaussian {
        let d = mean.len();
        let cov = (0..d * d).map(|i| if i % (d + 1) == 0 { var } else { 0.0 }).collect();
        Gaussian { d, mean, cov }
    }

    #[test]
    fn splits_the_distance_and_names_the_joint_that_differs() {
        let names = vec!["hips".to_string(), "hand".to_string()];
        let real = gaussian(vec![0.0; 6], 1.0);
        // The hand's jerk twice real (log 2 higher), and every spread 4× real's variance.
        let mut mean = vec![0.0; 6];
        mean[5] = 2f64.ln();
        let generated = gaussian(mean, 4.0);
        let gap = DynamicsGap::of(&generated, &real, &names);
        assert!((gap.mean_term - 2f64.ln().powi(2)).abs() < 1e-12);
        // Each of 6 dimensions: 4 + 1 − 2·√4 = 1.
        assert!((gap.covariance_term - 6.0).abs() < 1e-9, "{}", gap.covariance_term);
        assert!((gap.fid - gap.mean_term - gap.covariance_term).abs() < 1e-9);
        assert_eq!(gap.joints[0].joint, "hand");
        assert!((gap.joints[0].jerk_ratio - 2.0).abs() < 1e-12);
        assert!((gap.joints[0].speed_ratio - 1.0).abs() < 1e-12);
        assert!(gap.markdown("network output").contains("| hand | 1.00 | 1.00 | 2.00 |"));
    }
}
