//! `report.md`: the report's figures as tables, each generated figure next to the real one.

use super::{Report, TransferGroup};
use crate::feet::FootMetrics;
use crate::kept::KeptMetrics;
use crate::metrics::MeanCi;

/// Rows of the foot figures, generated (or restyled) beside real.
/// One row of the main table: the metric's name, the generated and the real figure.
fn metric_row(name: &str, generated: &MeanCi, real: &MeanCi, digits: usize) -> String {
    format!("| {name} | {} | {} |\n", generated.show(digits), real.show(digits))
}

fn foot_rows(when: &str, a: &FootMetrics, b: &FootMetrics) -> String {
    format!(
        "| foot sliding per contact{when} (cm) ↓ | {} | {} |\n\
         | contacts sliding > 2.5 cm{when} ↓ | {} | {} |\n\
         | planted-foot speed{when} (cm/s) ↓ | {} | {} |\n\
         | foot penetration{when} (cm) ↓ | {} | {} |\n\
         | planted-foot float{when} (cm) ↓ | {} | {} |\n",
        a.sliding_cm_per_contact.show(2),
        b.sliding_cm_per_contact.show(2),
        a.sliding_contacts.show(3),
        b.sliding_contacts.show(3),
        a.sliding_cm_per_s.show(2),
        b.sliding_cm_per_s.show(2),
        a.penetration_cm.show(2),
        b.penetration_cm.show(2),
        a.float_cm.show(2),
        b.float_cm.show(2),
    )
}

fn per_label_rows(rows: &[TransferGroup]) -> String {
    rows.iter()
        .map(|p| {
            format!(
                "| {} | {} | {:.1} % | {:.1} % |\n",
                p.label,
                p.pairs,
                100.0 * p.style_accuracy,
                100.0 * p.content_accuracy
            )
        })
        .collect()
}

/// What the restyled clips keep of their inputs, between the two ends of the scale.
fn kept_table(k: &KeptMetrics, other: &KeptMetrics) -> String {
    let mut md = String::from(
        "\n| motion kept | restyled | input itself | another real clip of the same content |\n|---|---|---|---|\n",
    );
    let rows: [(&str, &MeanCi, &MeanCi, &str, usize); 7] = [
        ("foot-contact agreement ↑", &k.contact_agreement, &other.contact_agreement, "1", 3),
        ("gait correlation ↑", &k.gait_correlation, &other.gait_correlation, "1", 3),
        ("gait lag (frames) ↓", &k.gait_lag_frames, &other.gait_lag_frames, "0", 2),
        ("root-aligned joint distance (cm) ↓", &k.joint_distance_cm, &other.joint_distance_cm, "0", 2),
        ("… legs (cm)", &k.legs_cm, &other.legs_cm, "0", 2),
        ("… arms (cm)", &k.arms_cm, &other.arms_cm, "0", 2),
        ("… torso and head (cm)", &k.torso_cm, &other.torso_cm, "0", 2),
    ];
    for (name, a, b, itself, digits) in rows {
        md.push_str(&format!("| {name} | {} | {itself} | {} |\n", a.show(digits), b.show(digits)));
    }
    md.push_str(&format!(
        "\nGait figures over the pairs whose clips both alternate their feet: {:.0} % (restyled), {:.0} % (other clip).\n",
        100.0 * k.gait_pairs,
        100.0 * other.gait_pairs
    ));
    md
}
impl Report {
    /// The report as Markdown.
    pub fn markdown(&self) -> String {
        let s = &self.settings;
        let mut steps = s.ddim_steps.map(|k| format!(" {k} steps")).unwrap_or_default();
        if s.ddim_eta > 0.0 {
            steps.push_str(&format!(" at η {}", s.ddim_eta));
        }
        if let Some(spacing) = &s.ddim_spacing {
            steps.push_str(&format!(", {spacing} spacing"));
        }
        if let Some(expert) = &self.expert {
            steps.push_str(&format!(", low-noise expert {expert}"));
        }
        let mut md = format!(
            "# Evaluation of {}\n\n{} model, {} training steps; data {}; classifiers {} \
             (test accuracy: content {:.1} %, style {:.1} %).\n\n\
             N = {} samples per repeat, R = {} repeats (mean ± 1.96·σ/√R), sampler {}{steps}, \
             guidance {}{}, seed {}, root from the {}. \
             Features: the content classifier's {}-d penultimate layer; diversity over {} pairs, \
             multimodality over {} pairs per (content, style) class{}. Post-processing: {}.\n\n",
            self.model,
            self.model_variant,
            self.model_steps,
            self.data,
            self.classifiers,
            100.0 * self.classifier_test_accuracy.content,
            100.0 * self.classifier_test_accuracy.style,
            s.n,
            s.repeats,
            s.sampler,
            s.guidance,
            s.style_guidance.map(|w| format!(" (style {w})")).unwrap_or_default(),
            s.seed,
            if s.root_from == "stance" { "stance feet" } else { "root head" },
            s.feature_dim,
            s.diversity_pairs,
            s.multimodality_pairs_per_class,
            if s.dynamics_sigma > 0.0 {
                format!(
                    "; every clip, real and generated, smoothed by a Gaussian of σ {} frames before its dynamics \
                     features (a diagnostic, not the protocol)",
                    s.dynamics_sigma
                )
            } else {
                String::new()
            },
            s.post_processing,
        );
        if !self.labels_left_out.is_empty() {
            md.push_str(&format!(
                "Scored the labels the dataset, the model and the classifiers share; left out: {}.\n\n",
                self.labels_left_out.join(", ")
            ));
        }
        md.push_str("| metric | generated | real |\n|---|---|---|\n");
        let (g, r) = (&self.generated, &self.real);
        let rows: [(&str, &MeanCi, &MeanCi, usize); 8] = [
            ("FID vs test ↓ (real: train windows vs test = floor)", &g.fid_test, &r.fid_test, 3),
            ("FID vs train ↓ (real: test windows vs train)", &g.fid_train, &r.fid_train, 3),
            ("content accuracy ↑", &g.content_accuracy, &r.content_accuracy, 3),
            ("style accuracy ↑", &g.style_accuracy, &r.style_accuracy, 3),
            ("diversity →", &g.diversity, &r.diversity, 3),
            ("multimodality →", &g.multimodality, &r.multimodality, 3),
            ("foot skating ratio ↓", &g.foot_skating, &r.foot_skating, 4),
            ("jitter (m/s³) →", &g.jitter, &r.jitter, 2),
        ];
        for (name, a, b, digits) in rows {
            md.push_str(&metric_row(name, a, b, digits));
        }
        if let Some(m) = &r.fid_floor_label_matched {
            md.push_str(&metric_row(
                "FID vs test ↓ (real: train windows with the test label mix vs test = matched floor)",
                &g.fid_test,
                m,
                3,
            ));
        }
        if let (Some(a), Some(b)) = (&g.fid_dynamics, &r.fid_dynamics) {
            md.push_str(&metric_row("FID on dynamics features ↓ (real: train windows vs test = floor)", a, b, 3));
        }
        if let (Some(a), Some(b)) = (&g.fid_dynamics, &r.fid_dynamics_label_matched) {
            md.push_str(&metric_row("FID on dynamics features ↓ (real: matched floor)", a, b, 3));
        }
        if let Some(p) = &g.post_processed {
            md.push_str(&metric_row("foot skating after post-processing ↓", &p.foot_skating, &r.foot_skating, 4));
            md.push_str(&metric_row("jitter after post-processing (m/s³) →", &p.jitter, &r.jitter, 2));
            if let Some(k) = &p.kept {
                md.push_str(&format!(
                    "| post-processing kept: whole / foot clean-up only / some contacts left unpinned / none | \
                     {:.1} / {:.1} / {:.1} / {:.1} % | — |\n",
                    100.0 * k.full,
                    100.0 * k.feet_only,
                    100.0 * k.partial,
                    100.0 * k.raw
                ));
            }
            if let (Some(a), Some(b)) = (&p.fid_dynamics, &r.fid_dynamics_label_matched) {
                md.push_str(&metric_row(
                    "FID on dynamics features after post-processing ↓ (real: matched floor)",
                    a,
                    b,
                    3,
                ));
            }
        }
        if let (Some(a), Some(b)) = (&g.feet, &r.feet) {
            md.push_str(&foot_rows("", a, b));
        }
        if let (Some(a), Some(b)) = (g.post_processed.as_ref().and_then(|p| p.feet.as_ref()), &r.feet) {
            md.push_str(&foot_rows(" after post-processing", a, b));
        }
        if let Some(t) = &self.transfer {
            md.push_str(&format!(
                "\n## Style transfer\n\n{} at strength {}, guidance {}{}, content {}, {} real test windows \
                 per repeat, each to a random other style; root: {}.\n\n\
                 | metric | restyled | input (unchanged) |\n|---|---|---|\n\
                 | style accuracy (vs target; input: vs own style) | {} | {} |\n\
                 | content accuracy (vs input content) | {} | {} |\n\
                 | root path distance to input (m) | {} | 0 |\n",
                if t.method == "inversion" { "DDIB (inversion under the input's labels)" } else { "SDEdit" },
                t.strength,
                t.guidance,
                t.style_guidance.map(|w| format!(" (style {w})")).unwrap_or_default(),
                if t.content_conditioned { "the input's" } else { "none" },
                t.pairs_per_repeat,
                match t.root_path.as_str() {
                    "free" => "the model's own (free)",
                    "retimed" => "the input's route at the new style's pace",
                    _ => "the input's path",
                },
                t.style_accuracy.show(3),
                t.input_style_accuracy.show(3),
                t.content_accuracy.show(3),
                t.input_content_accuracy.show(3),
                t.root_distance_m.show(4),
            ));
            if let Some(r) = &t.rotations_only {
                md.push_str(&format!(
                    "| style accuracy, rotations-only classifiers | {} | {} |\n\
                     | content accuracy, rotations-only classifiers | {} | {} |\n",
                    r.style_accuracy.show(3),
                    r.input_style_accuracy.show(3),
                    r.content_accuracy.show(3),
                    r.input_content_accuracy.show(3),
                ));
            }
            if let (Some(k), Some(other)) = (&t.kept, &t.same_content_reference) {
                md.push_str(&kept_table(k, other));
            }
            if let (Some(f), Some(real)) = (&t.feet, &r.feet) {
                md.push_str("\n| foot figure of the restyled clips | restyled | real test windows |\n|---|---|---|\n");
                md.push_str(&foot_rows("", f, real));
                if let Some(post) = &t.post_processed_feet {
                    md.push_str(&foot_rows(" after post-processing", post, real));
                }
            }
            if !t.per_target.is_empty() {
                md.push_str(&format!(
                    "\nPer target style (all repeats; targets with at least {} training clips of the input's content):\n\n\
                     | target | pairs | style reached | content kept |\n|---|---|---|---|\n",
                    t.min_target_clips
                ));
                md.push_str(&per_label_rows(&t.per_target));
            }
            if t.per_input_subset.len() > 1 {
                md.push_str(
                    "\nPer subset the inputs come from (all repeats):\n\n\
                     | inputs from | pairs | style reached | content kept |\n|---|---|---|---|\n",
                );
                md.push_str(&per_label_rows(&t.per_input_subset));
            }
        }
        let floor = self.real.dynamics_gap.as_ref();
        if let Some(gap) = &g.dynamics_gap {
            md.push_str(&gap.markdown("network output", floor));
        }
        if let Some(gap) = g.post_processed.as_ref().and_then(|p| p.dynamics_gap.as_ref()) {
            md.push_str(&gap.markdown("after post-processing", floor));
        }
        md.push_str("\n## Style accuracy per style (all repeats)\n\n");
        md.push_str("| style | samples | generated | real |\n|---|---|---|---|\n");
        let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.1} %", 100.0 * v));
        for p in &self.per_style_accuracy {
            md.push_str(&format!("| {} | {} | {} | {} |\n", p.style, p.samples, pct(p.generated), pct(p.real)));
        }
        md.push_str(&format!(
            "\nTime: {:.0} s in all ({:.0} s sampling, {:.0} s style transfer).\n",
            self.timings.total_s, self.timings.sampling_s, self.timings.transfer_s
        ));
        md
    }
}
