//! Where a set's dynamics differ from real motion: the dynamics FID split into its mean and
//! covariance terms, and per joint the ratio of generated to real speed, acceleration and jerk,
//! and of their spread over windows.
//!
//! The dynamics FID ([`crate::metrics::dynamics_features`]) is one number over `3 × joints`
//! features; this says which joints and which order of derivative make it, so that a recipe can
//! be aimed at them.

use serde::{Deserialize, Serialize};

use crate::fid::{frechet_distance, frechet_terms, Gaussian};

/// Speed, acceleration and jerk ratios as `a / b / c`.
fn three(r: [f64; 3]) -> String {
    format!("{:.2} / {:.2} / {:.2}", r[0], r[1], r[2])
}

/// One joint's generated/real ratios of the per-window mean speed, acceleration and jerk (the
/// exponent of the difference of the features' means, which are logs: geometric-mean ratios).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointDynamics {
    pub joint: String,
    pub speed_ratio: f64,
    pub acceleration_ratio: f64,
    pub jerk_ratio: f64,
    /// Generated / real standard deviation over windows of the same three log features: below 1
    /// the generated windows are more alike than real ones (what the covariance term holds
    /// beside correlations). Only for the pooled set, and not for a joint whose features do not
    /// vary over real windows (the skeleton's root, fixed at the origin); reports written before
    /// it have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread_ratio: Option<[f64; 3]>,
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
    /// The same comparison within each content (against that content's real test windows),
    /// largest mean shift first: which kinds of motion the gap comes from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub by_content: Vec<ContentDynamics>,
}

/// One content's generated windows against its real test windows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContentDynamics {
    pub content: String,
    /// Generated windows of this content (all repeats).
    pub samples: usize,
    /// |μ_generated − μ_real|² of the features within the content.
    pub mean_term: f64,
    /// Generated / real speed, acceleration and jerk of the four foot joints (geometric mean).
    pub feet: [f64; 3],
    /// The same of the pelvis, which carries the body's path: where the feet move with it, the
    /// path drifts; where they move alone, the legs do.
    pub pelvis: [f64; 3],
    /// The joint farthest from real within the content.
    pub farthest: JointDynamics,
    /// The set's dynamics FID (mean over repeats) with this content's windows replaced, row for
    /// row, by the label-matched floor's training windows of the same labels: what the content
    /// costs the whole set beside windows as near as the training data's own. Only for a
    /// generated set; reports written before it have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fid_with_floor_windows: Option<f64>,
}

/// Per-window dynamics features (`3 × joints` per row, row-major) with each row's content.
pub struct LabelledRows<'a> {
    pub rows: &'a [f32],
    pub contents: &'a [usize],
}

impl LabelledRows<'_> {
    /// Mean feature vector of the rows of content `c`, with their count; `None` without any.
    fn mean_of(&self, c: usize, d: usize) -> Option<(Vec<f64>, usize)> {
        let mut sum = vec![0.0; d];
        let mut n = 0;
        for (row, _) in self.rows.chunks(d).zip(self.contents).filter(|(_, &k)| k == c) {
            sum.iter_mut().zip(row).for_each(|(s, &v)| *s += v as f64);
            n += 1;
        }
        (n > 0).then(|| (sum.into_iter().map(|s| s / n as f64).collect(), n))
    }
}

/// Generated / real ratios of joint `k` from two mean feature vectors (logs).
fn joint_ratios(name: &str, generated: &[f64], real: &[f64], k: usize) -> JointDynamics {
    let ratio = |i: usize| (generated[i] - real[i]).exp();
    JointDynamics {
        joint: name.to_string(),
        speed_ratio: ratio(3 * k),
        acceleration_ratio: ratio(3 * k + 1),
        jerk_ratio: ratio(3 * k + 2),
        spread_ratio: None,
    }
}

/// Below this variance (of a log feature) a feature does not vary over windows.
const CONSTANT_FEATURE: f64 = 1e-12;

/// Generated / real standard deviation of joint `k`'s three features (the diagonal of the
/// covariances); `None` where a real one does not vary, so that there is no ratio to take.
fn spread_ratios(generated: &Gaussian, real: &Gaussian, k: usize) -> Option<[f64; 3]> {
    let var = |g: &Gaussian, i: usize| g.cov[i * g.d + i].max(0.0);
    let features = [0, 1, 2].map(|order| 3 * k + order);
    features
        .iter()
        .all(|&i| var(real, i) > CONSTANT_FEATURE)
        .then(|| features.map(|i| (var(generated, i) / var(real, i)).sqrt()))
}

/// [`ContentDynamics`] of every content present in both sets, largest mean shift first.
/// `keys` are the pelvis's and the four foot joints' indices in `joints`; `content_names` names
/// the labels.
pub fn by_content(
    generated: &LabelledRows,
    real: &LabelledRows,
    joints: &[String],
    keys: (usize, [usize; 4]),
    content_names: &[String],
) -> Vec<ContentDynamics> {
    let (pelvis, feet) = keys;
    let d = 3 * joints.len();
    let mut rows: Vec<ContentDynamics> = content_names
        .iter()
        .enumerate()
        .filter_map(|(c, name)| {
            let ((g, samples), (r, _)) = (generated.mean_of(c, d)?, real.mean_of(c, d)?);
            let mean_term = g.iter().zip(&r).map(|(a, b)| (a - b).powi(2)).sum();
            let feet_ratio =
                |order: usize| (feet.iter().map(|&k| g[3 * k + order] - r[3 * k + order]).sum::<f64>() / 4.0).exp();
            let farthest = (0..joints.len())
                .map(|k| joint_ratios(&joints[k], &g, &r, k))
                .max_by(|a, b| a.worst_log_ratio().total_cmp(&b.worst_log_ratio()))?;
            Some(ContentDynamics {
                content: name.clone(),
                samples,
                mean_term,
                feet: [0, 1, 2].map(feet_ratio),
                pelvis: [0, 1, 2].map(|order| (g[3 * pelvis + order] - r[3 * pelvis + order]).exp()),
                farthest,
                fid_with_floor_windows: None,
            })
        })
        .collect();
    rows.sort_by(|a, b| b.mean_term.total_cmp(&a.mean_term));
    rows
}

/// Mean over repeats of the dynamics FID of `generated` against `real`, with the rows of content
/// `c` replaced by `floor`'s rows in the same places. `generated` and `floor` hold `repeats`
/// equal blocks of rows with the same labels row for row (the protocol draws the matched floor
/// for each repeat's labels), so that the swap keeps every repeat's label mix.
pub fn fid_with_floor_windows(
    generated: &LabelledRows,
    floor: &[f32],
    real: &Gaussian,
    repeats: usize,
    c: usize,
) -> f64 {
    let d = real.d;
    assert_eq!(generated.rows.len(), floor.len(), "the floor has one row per generated row");
    let per_repeat = generated.contents.len() / repeats.max(1);
    let mut rows = generated.rows.to_vec();
    for (i, _) in generated.contents.iter().enumerate().filter(|(_, &k)| k == c) {
        rows[i * d..(i + 1) * d].copy_from_slice(&floor[i * d..(i + 1) * d]);
    }
    let fids: Vec<f64> =
        rows.chunks(per_repeat * d).map(|block| frechet_distance(&Gaussian::of(block, d), real)).collect();
    fids.iter().sum::<f64>() / fids.len() as f64
}

impl DynamicsGap {
    /// `generated` and `real` are Gaussians of dynamics features (`3 × joints`, per joint: speed,
    /// acceleration, jerk); `joints` names the joints in skeleton order.
    pub fn of(generated: &Gaussian, real: &Gaussian, joints: &[String]) -> DynamicsGap {
        assert_eq!(generated.d, 3 * joints.len(), "dynamics features are 3 per joint");
        assert_eq!(generated.d, real.d, "feature dimensions differ");
        let (mean_term, spread_term) = frechet_terms(generated, real);
        let fid = (mean_term + spread_term).max(0.0);
        let mut rows: Vec<JointDynamics> = joints
            .iter()
            .enumerate()
            .map(|(k, name)| JointDynamics {
                spread_ratio: spread_ratios(generated, real, k),
                ..joint_ratios(name, &generated.mean, &real.mean, k)
            })
            .collect();
        rows.sort_by(|a, b| b.worst_log_ratio().total_cmp(&a.worst_log_ratio()));
        DynamicsGap {
            fid,
            mean_term,
            covariance_term: (fid - mean_term).max(0.0),
            joints: rows,
            by_content: Vec::new(),
        }
    }

    /// With the per-content breakdown.
    pub fn with_contents(self, by_content: Vec<ContentDynamics>) -> DynamicsGap {
        DynamicsGap { by_content, ..self }
    }

    /// With each content's [`ContentDynamics::fid_with_floor_windows`], `content_index` giving a
    /// content name's label.
    pub fn with_floor_windows(
        mut self,
        generated: &LabelledRows,
        floor: &[f32],
        real: &Gaussian,
        repeats: usize,
        content_index: impl Fn(&str) -> Option<usize>,
    ) -> DynamicsGap {
        for row in &mut self.by_content {
            row.fid_with_floor_windows =
                content_index(&row.content).map(|c| fid_with_floor_windows(generated, floor, real, repeats, c));
        }
        self
    }

    /// This content's row, if it has one.
    fn content(&self, name: &str) -> Option<&ContentDynamics> {
        self.by_content.iter().find(|c| c.content == name)
    }

    /// A markdown table of the joints, farthest from real first. `floor`, the same taken of the
    /// label-matched training windows, adds its pooled terms and each content's shift: the part
    /// of a shift that the training windows have too.
    pub fn markdown(&self, what: &str, floor: Option<&DynamicsGap>) -> String {
        let floor_terms = floor.map_or_else(String::new, |f| {
            format!(
                "The label-matched training windows pooled (the matched floor): {:.2} = {:.2} + {:.2}. ",
                f.fid, f.mean_term, f.covariance_term
            )
        });
        let mut md = format!(
            "\n## Where the dynamics differ ({what})\n\n\
             Dynamics FID of all repeats' clips pooled: {:.2} = {:.2} from shifted means + {:.2} from \
             spread and correlation. {floor_terms}Generated / real, per joint, of the per-window mean \
             speed, acceleration and jerk (geometric means over windows), and of their spread (the \
             standard deviation over windows of the logs; below 1 the generated windows are more alike \
             than real ones):\n\n\
             | joint | speed | acceleration | jerk | spread: speed / acceleration / jerk |\n\
             |---|---|---|---|---|\n",
            self.fid, self.mean_term, self.covariance_term
        );
        for j in &self.joints {
            let spread = j.spread_ratio.map_or_else(|| "—".to_string(), three);
            md.push_str(&format!(
                "| {} | {:.2} | {:.2} | {:.2} | {} |\n",
                j.joint, j.speed_ratio, j.acceleration_ratio, j.jerk_ratio, spread
            ));
        }
        if !self.by_content.is_empty() {
            md.push_str(&format!(
                "\nPer content ({what}), against that content's real test windows, largest mean shift \
                 first: the shift |μ_generated − μ_real|² within the content, the same shift of the \
                 label-matched training windows (the floor's, — where there is none), the four foot \
                 joints' and the pelvis's generated / real speed, acceleration and jerk, the joint \
                 farthest from real, and the dynamics FID of the whole set (mean over repeats) with \
                 that content's windows replaced by the matched floor's windows of the same labels \
                 (what the content costs):\n\n\
                 | content | samples | mean shift | floor's shift | feet | pelvis | farthest joint | FID with the floor's windows in its place |\n\
                 |---|---|---|---|---|---|---|---|\n"
            ));
            for c in &self.by_content {
                let f = &c.farthest;
                let floor_shift = floor
                    .and_then(|g| g.content(&c.content))
                    .map_or_else(|| "—".to_string(), |r| format!("{:.2}", r.mean_term));
                let swapped = c.fid_with_floor_windows.map_or_else(|| "—".to_string(), |v| format!("{v:.3}"));
                md.push_str(&format!(
                    "| {} | {} | {:.2} | {} | {} | {} | {} ({}) | {swapped} |\n",
                    c.content,
                    c.samples,
                    c.mean_term,
                    floor_shift,
                    three(c.feet),
                    three(c.pelvis),
                    f.joint,
                    three([f.speed_ratio, f.acceleration_ratio, f.jerk_ratio])
                ));
            }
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
        // Variance 4× real's: every feature's spread twice real's.
        assert_eq!(gap.joints[0].spread_ratio.map(|r| r.map(|x| (x * 1e9).round() / 1e9)), Some([2.0; 3]));
        assert!(gap.markdown("network output", None).contains("| hand | 1.00 | 1.00 | 2.00 | 2.00 / 2.00 / 2.00 |"));
    }

    #[test]
    fn spread_is_per_feature_and_old_reports_load_without_it() {
        let names = vec!["hips".to_string(), "hand".to_string(), "root".to_string()];
        // The root's features do not vary in either set (the skeleton's origin).
        let mut real = gaussian(vec![0.0; 9], 1.0);
        let mut generated = gaussian(vec![0.0; 9], 1.0);
        for i in 6..9 {
            real.cov[i * 9 + i] = 0.0;
            generated.cov[i * 9 + i] = 0.0;
        }
        // The hand's speed varies half as much over windows as real (variance a quarter).
        generated.cov[3 * 9 + 3] = 0.25;
        let gap = DynamicsGap::of(&generated, &real, &names);
        let spread = |j: &str| gap.joints.iter().find(|r| r.joint == j).unwrap().spread_ratio;
        assert_eq!(spread("hand"), Some([0.5, 1.0, 1.0]));
        assert_eq!(spread("hips"), Some([1.0, 1.0, 1.0]));
        assert_eq!(spread("root"), None, "no ratio where real motion does not vary");
        assert!(gap.markdown("x", None).contains("| root | 1.00 | 1.00 | 1.00 | — |"));
        let old = r#"{"joint": "hand", "speed_ratio": 1.0, "acceleration_ratio": 1.0, "jerk_ratio": 2.0}"#;
        let row: JointDynamics = serde_json::from_str(old).unwrap();
        assert_eq!(row.spread_ratio, None);
        assert!(DynamicsGap { joints: vec![row], ..gap }
            .markdown("x", None)
            .contains("| hand | 1.00 | 1.00 | 2.00 | — |"));
    }

    #[test]
    fn per_content_names_where_the_feet_differ() {
        // Six joints: the pelvis (0), the four feet (1..=4) and a hand (5); 18 features per row.
        let names: Vec<String> = ["hips", "ankle_l", "toe_l", "ankle_r", "toe_r", "hand"].map(String::from).into();
        let contents = ["walk", "stand", "kick"].map(String::from);
        let row = |feet_log: f64, hand_jerk_log: f64| -> Vec<f32> {
            let mut r = vec![0.0f32; 18];
            for k in 1..=4 {
                r[3 * k] = feet_log as f32;
            }
            r[3 * 5 + 2] = hand_jerk_log as f32;
            r
        };
        // Real: walking and standing windows with zero features. Generated: standing feet at
        // 4 × real speed (log 4) in both windows, walking windows as real but a hand jerking at
        // 2 × real in one of two (mean log 2 / 2); kick only generated.
        let real_rows = [row(0.0, 0.0), row(0.0, 0.0), row(0.0, 0.0)].concat();
        let real = LabelledRows { rows: &real_rows, contents: &[0, 1, 1] };
        let (four, two) = (4f64.ln(), 2f64.ln());
        let gen_rows = [row(four, 0.0), row(0.0, 2.0 * two), row(0.0, 0.0), row(four, 0.0), row(1.0, 0.0)].concat();
        let generated = LabelledRows { rows: &gen_rows, contents: &[1, 0, 0, 1, 2] };
        let rows = by_content(&generated, &real, &names, (0, [1, 2, 3, 4]), &contents);
        assert_eq!(rows.len(), 2, "kick has no real windows to compare with");
        let (stand, walk) = (&rows[0], &rows[1]);
        assert_eq!((stand.content.as_str(), stand.samples), ("stand", 2));
        assert!((stand.mean_term - 4.0 * four * four).abs() < 1e-6, "{}", stand.mean_term);
        assert!((stand.feet[0] - 4.0).abs() < 1e-5 && (stand.feet[2] - 1.0).abs() < 1e-6);
        assert!((stand.pelvis[0] - 1.0).abs() < 1e-6);
        assert_eq!(walk.content, "walk");
        assert_eq!(walk.farthest.joint, "hand");
        assert!((walk.farthest.jerk_ratio - 2.0).abs() < 1e-5, "{}", walk.farthest.jerk_ratio);
        assert!((walk.feet[0] - 1.0).abs() < 1e-6);

        // The floor's shifts stand beside the generated ones, content by content; a content the
        // floor lacks shows a dash.
        let pooled = DynamicsGap::of(&gaussian(vec![0.0; 18], 1.0), &gaussian(vec![0.0; 18], 1.0), &names);
        let floor_rows = [row(two, 0.0), row(0.0, 0.0)].concat();
        let floor_set = LabelledRows { rows: &floor_rows, contents: &[1, 1] };
        let floor = pooled.clone().with_contents(by_content(&floor_set, &real, &names, (0, [1, 2, 3, 4]), &contents));
        let md = pooled.with_contents(rows).markdown("x", Some(&floor));
        // Standing: the floor's feet at 2 × real in one window of two, 4 features × (log 2 / 2)².
        let stand_floor = 4.0 * (two / 2.0).powi(2);
        assert!(md.contains(&format!("| stand | 2 | {:.2} | {stand_floor:.2} |", 4.0 * four * four)), "{md}");
        assert!(md.contains("| walk | 2 | 0.48 | — |"), "{md}");
        assert!(md.contains("matched floor): 0.00 = 0.00 + 0.00. Generated"), "{md}");
    }

    #[test]
    fn a_content_swapped_for_the_floors_windows_costs_what_it_adds() {
        // One joint, three features; two repeats of 100 rows, contents alternating 0 and 1.
        let mut rng = stylemotion_model::SplitMix64::new(7);
        let mut draw = |n: usize| -> Vec<f32> { (0..n * 3).map(|_| rng.normal_pair().0 as f32).collect() };
        let (real_rows, floor) = (draw(400), draw(200));
        let real = Gaussian::of(&real_rows, 3);
        let contents: Vec<usize> = (0..200).map(|i| i % 2).collect();
        // Generated: the floor's own windows but content 1's speed shifted by 2.
        let mut rows = floor.clone();
        for i in (1..200).step_by(2) {
            rows[3 * i] += 2.0;
        }
        let generated = LabelledRows { rows: &rows, contents: &contents };
        let per_repeat = |r: &[f32]| -> f64 {
            r.chunks(300).map(|b| frechet_distance(&Gaussian::of(b, 3), &real)).sum::<f64>() / 2.0
        };
        let (as_generated, as_floor) = (per_repeat(&rows), per_repeat(&floor));
        assert!(as_generated > as_floor + 0.5, "{as_generated} vs {as_floor}");
        let swap = |c| fid_with_floor_windows(&generated, &floor, &real, 2, c);
        assert!((swap(1) - as_floor).abs() < 1e-9, "content 1 in the floor's windows is the floor");
        assert!((swap(0) - as_generated).abs() < 1e-9, "content 0 was the floor's already");
        // Reported per content, by name, in its own column.
        let names = vec!["hips".to_string()];
        let content_names = ["stand", "walk"].map(String::from);
        let real_set = LabelledRows { rows: &real_rows, contents: &(0..400).map(|i| i % 2).collect::<Vec<_>>() };
        let gap = DynamicsGap::of(&Gaussian::of(&rows, 3), &real, &names)
            .with_contents(by_content(&generated, &real_set, &names, (0, [0; 4]), &content_names))
            .with_floor_windows(&generated, &floor, &real, 2, |n| content_names.iter().position(|c| c == n));
        let md = gap.markdown("x", None);
        assert!(md.contains(&format!(" | {:.3} |\n", as_floor)), "{md}");
        assert!(md.contains(&format!(" | {:.3} |\n", as_generated)), "{md}");
    }
}
