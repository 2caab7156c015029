//! The evaluation's result: `report.json` (every figure with its per-repeat values), `report.md`
//! (the same as tables, each generated figure next to the real one) and `per_style_accuracy.png`.

use std::path::Path;

use crate::error::{EvalError, Result};
use serde::{Deserialize, Serialize};
use stylemotion_data::PreparedDataset;
use stylemotion_generate::{Loaded, Method, RootFrom, Spacing};
use stylemotion_motion::postprocess::{Kept, PostProcess, SmoothScope};

use crate::dynamics_gap::DynamicsGap;
use crate::feet::FootMetrics;
use crate::figure::PerStyle;
use crate::kept::KeptMetrics;
use crate::metrics::MeanCi;
use crate::settings::EvalSettings;
use crate::store::Classifiers;

mod markdown;

pub const FORMAT: &str = "stylemotion-eval-report";
pub const FORMAT_VERSION: u32 = 1;

/// Every metric of one set of N clips, as mean ± 95 % CI over the repeats.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetMetrics {
    pub fid_test: MeanCi,
    pub fid_train: MeanCi,
    pub content_accuracy: MeanCi,
    pub style_accuracy: MeanCi,
    pub diversity: MeanCi,
    pub multimodality: MeanCi,
    pub foot_skating: MeanCi,
    /// Mean jerk of the world joint positions, m/s³.
    pub jitter: MeanCi,
    /// Real set only: the FID floor with training windows drawn with the test windows' label mix
    /// (the plain floor uses the training split's mix, which holds contents the test split
    /// lacks, and so is inflated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fid_floor_label_matched: Option<MeanCi>,
    /// FID on [`crate::metrics::dynamics_features`] against all real test windows (real set: N
    /// training windows, the floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fid_dynamics: Option<MeanCi>,
    /// Real set only: the dynamics FID floor with the test label mix.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fid_dynamics_label_matched: Option<MeanCi>,
    /// The dynamics FID of all repeats' clips taken apart, per joint and per content; for the
    /// real set, that of the label-matched floor's training windows (reports written before it
    /// have none there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics_gap: Option<DynamicsGap>,
    /// Foot sliding, penetration and float ([`crate::feet`]): contacts from the data's rule for
    /// real windows, from the contact head for generated clips.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feet: Option<FootMetrics>,
    /// Foot skating and jitter of the same clips after the default post-processing (what
    /// `stylemotion sample` writes); generated clips only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub post_processed: Option<PostProcessedMetrics>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PostProcessedMetrics {
    /// On the floor levels of the clips before post-processing.
    pub foot_skating: MeanCi,
    pub jitter: MeanCi,
    /// The dynamics FID of the post-processed clips.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fid_dynamics: Option<MeanCi>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics_gap: Option<DynamicsGap>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feet: Option<FootMetrics>,
    /// Share of the clips (all repeats) on which the whole post-processing, the foot clean-up
    /// alone, the whole with some contacts unpinned, or nothing was kept (`postprocess_no_worse`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept: Option<KeptShares>,
}

/// How often each outcome of `postprocess_no_worse` was kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeptShares {
    pub full: f64,
    pub feet_only: f64,
    /// The whole post-processing with some predicted contacts left unpinned (absent in reports
    /// written before it was an outcome).
    #[serde(default)]
    pub partial: f64,
    pub raw: f64,
}

impl KeptShares {
    /// The shares among `outcomes` (all zero when there are none).
    pub fn of(outcomes: &[Kept]) -> KeptShares {
        let share =
            |is: fn(&Kept) -> bool| outcomes.iter().filter(|o| is(o)).count() as f64 / outcomes.len().max(1) as f64;
        KeptShares {
            full: share(|k| *k == Kept::Full),
            feet_only: share(|k| *k == Kept::FeetOnly),
            partial: share(|k| matches!(k, Kept::Partial { .. })),
            raw: share(|k| *k == Kept::Raw),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferMetrics {
    pub pairs_per_repeat: usize,
    pub strength: f64,
    /// `sdedit`, or `inversion` (DDIB, under each input's own labels).
    #[serde(default = "sdedit")]
    pub method: String,
    /// Where the restyled clips' root went: `kept` (the input's path), `retimed` (the input's
    /// route at the new style's pace) or `free` (the root head's own).
    #[serde(default = "kept")]
    pub root_path: String,
    /// Whether the restyling was conditioned on the input's content (else on `none`).
    #[serde(default)]
    pub content_conditioned: bool,
    #[serde(default = "one")]
    pub guidance: f32,
    /// Separated guidance's style weight, when one was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub style_guidance: Option<f32>,
    /// The style classifier's agreement with the target style.
    pub style_accuracy: MeanCi,
    /// The content classifier's agreement with the input's content.
    pub content_accuracy: MeanCi,
    /// Mean planar pelvis distance between result and input, metres.
    pub root_distance_m: MeanCi,
    /// The same classifiers on the unchanged inputs (their own style and content).
    pub input_style_accuracy: MeanCi,
    pub input_content_accuracy: MeanCi,
    /// What the restyled clips keep of their inputs ([`crate::kept`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept: Option<KeptMetrics>,
    /// The same between each input and a random other real test clip of its content: the "any
    /// clip of this content" end of the scale (the input itself is the other end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_content_reference: Option<KeptMetrics>,
    /// Foot figures of the restyled clips (contacts from the contact head).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feet: Option<FootMetrics>,
    /// The same after the report's post-processing, as `transfer` writes the clips.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub post_processed_feet: Option<FootMetrics>,
    /// Training clips a target needs of the input's content (0: any other style).
    #[serde(default)]
    pub min_target_clips: usize,
    /// Per target style, summed over repeats.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_target: Vec<TransferGroup>,
    /// The same per subset of the dataset the inputs come from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_input_subset: Vec<TransferGroup>,
    /// The restyled clips and inputs scored again by classifiers that see rotations only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotations_only: Option<RotationsOnlyMetrics>,
}

/// Transfer accuracies by rotations-only classifiers: what is left when the root path, which
/// transfer copies from the input, cannot speak for the clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotationsOnlyMetrics {
    pub classifiers: String,
    pub style_accuracy: MeanCi,
    pub content_accuracy: MeanCi,
    pub input_style_accuracy: MeanCi,
    pub input_content_accuracy: MeanCi,
}

/// Transfer figures of one group of pairs: a target style, or the subset the inputs come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferGroup {
    /// The target style's name, or the subset's.
    pub label: String,
    pub pairs: usize,
    pub style_accuracy: f64,
    pub content_accuracy: f64,
}

fn one() -> f32 {
    1.0
}

fn kept() -> String {
    "kept".into()
}

fn sdedit() -> String {
    "sdedit".into()
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportedSettings {
    pub n: usize,
    pub repeats: usize,
    pub sampler: String,
    pub ddim_steps: Option<usize>,
    /// DDIM's η (absent: 0, deterministic, as in every report before it was a choice).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ddim_eta: f32,
    /// DDIM's step spacing when not uniform in t (absent: uniform, as in every report before it
    /// was a choice).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ddim_spacing: Option<String>,
    pub guidance: f32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub style_guidance: Option<f32>,
    pub seed: u64,
    pub diversity_pairs: usize,
    pub multimodality_pairs_per_class: usize,
    pub feature_dim: usize,
    /// The post-processing scored beside the network's output (reports before it was a
    /// choice: the paper's filter on every joint, σ 1.5).
    #[serde(default = "paper_post_processing")]
    pub post_processing: String,
    /// Where the generated clips' planar root velocity came from: `stance` or `head` (reports
    /// before it was a choice: the root head's).
    #[serde(default = "head")]
    pub root_from: String,
    /// σ (frames) of the Gaussian every clip was smoothed by before its dynamics features
    /// (absent: 0, none, as in every report before it was a choice).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub dynamics_sigma: f64,
}

fn head() -> String {
    "head".into()
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn paper_post_processing() -> String {
    describe_post(&PostProcess {
        sigma: 1.5,
        scope: SmoothScope::All,
        pin_detail_sigma: 0.0,
        hold_back: 1.0,
        ..PostProcess::default()
    })
}

/// How a post-processing is named in reports: its filter and what it smooths.
pub fn describe_post(p: &PostProcess) -> String {
    let scope = match p.scope {
        SmoothScope::All => "every joint and the pelvis path",
        SmoothScope::KeepFeet => "every joint, the feet put back on their paths",
    };
    let filter =
        if p.sigma > 0.0 { format!("Gaussian σ {} frames on {scope}", p.sigma) } else { "no smoothing".into() };
    let mut hold_back = format!("swinging feet held back towards their pins by {}", p.hold_back);
    if p.pin_min_drift_m > 0.0 {
        hold_back += &format!(
            "; contacts shorter than {} frames whose foot stays within {} m left unpinned",
            p.pin_always_frames, p.pin_min_drift_m
        );
    }
    if p.foot_cleanup && p.pin_detail_sigma > 0.0 {
        format!(
            "{filter}, then foot clean-up (pins keep the feet's movements faster than σ {} frames; {hold_back})",
            p.pin_detail_sigma
        )
    } else if p.foot_cleanup {
        format!("{filter}, then foot clean-up ({hold_back})")
    } else {
        filter
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    pub sampling_s: f64,
    pub transfer_s: f64,
    pub total_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub format: String,
    pub version: u32,
    pub model: String,
    /// The low-noise expert that took the sampler's last timesteps (`path, timesteps 0..=t`);
    /// absent when there was none, as in every report before it was a choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert: Option<String>,
    pub model_variant: String,
    pub model_steps: u64,
    pub data: String,
    /// The classifiers folder.
    pub classifiers: String,
    /// The classifiers' own accuracy on all real test windows (from `classifiers.json`).
    pub classifier_test_accuracy: ClassifierAccuracy,
    pub settings: ReportedSettings,
    pub generated: SetMetrics,
    /// The same metrics on N real test windows per repeat; its `fid_test` is the floor: N real
    /// *training* windows against all test windows.
    pub real: SetMetrics,
    pub transfer: Option<TransferMetrics>,
    pub per_style_accuracy: Vec<PerStyle>,
    pub timings: Timings,
    /// Labels that the dataset, the model or the classifiers lack, and so were not scored.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub labels_left_out: Vec<String>,
    /// Every window's dynamics features (not in report.json; `eval --dynamics-table` writes them
    /// to dynamics.csv).
    #[serde(skip)]
    pub dynamics_table: crate::dynamics_table::DynamicsTable,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassifierAccuracy {
    pub content: f64,
    pub style: f64,
}

impl Report {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        loaded: &Loaded,
        classifiers: &Classifiers,
        ds: &PreparedDataset,
        settings: &EvalSettings,
        generated: SetMetrics,
        real: SetMetrics,
        transfer: Option<TransferMetrics>,
        per_style_accuracy: Vec<PerStyle>,
        (sampling_s, transfer_s, total_s): (f64, f64, f64),
    ) -> Self {
        let (sampler, ddim_steps) = match settings.sampler.method {
            Method::Ddpm => ("ddpm", None),
            Method::Ddim { steps } => ("ddim", Some(steps)),
        };
        let m = &classifiers.meta;
        Self {
            format: FORMAT.into(),
            version: FORMAT_VERSION,
            model: loaded.path.display().to_string(),
            expert: loaded.expert.as_ref().map(|e| format!("{}, timesteps 0..={}", e.path.display(), e.below)),
            model_variant: format!("{:?}", loaded.config.network.variant),
            model_steps: loaded.step,
            data: ds.source.display().to_string(),
            classifiers: classifiers.origin.clone(),
            classifier_test_accuracy: ClassifierAccuracy {
                content: m.content.test_accuracy,
                style: m.style.test_accuracy,
            },
            settings: ReportedSettings {
                n: settings.n,
                repeats: settings.repeats,
                sampler: sampler.into(),
                ddim_steps,
                ddim_eta: if ddim_steps.is_some() { settings.sampler.eta } else { 0.0 },
                ddim_spacing: match (ddim_steps, settings.sampler.spacing) {
                    (Some(_), Spacing::Karras) => Some("karras".into()),
                    _ => None,
                },
                guidance: settings.sampler.guidance,
                style_guidance: settings.sampler.style_guidance,
                seed: settings.seed,
                diversity_pairs: crate::metrics::DIVERSITY_PAIRS,
                multimodality_pairs_per_class: crate::metrics::MULTIMODALITY_PAIRS,
                feature_dim: m.content.config.features,
                post_processing: describe_post(&settings.post),
                root_from: match settings.sampler.root_from {
                    RootFrom::Stance => "stance".into(),
                    RootFrom::Head => "head".into(),
                },
                dynamics_sigma: settings.dynamics_sigma,
            },
            generated,
            real,
            transfer,
            per_style_accuracy,
            timings: Timings { sampling_s, transfer_s, total_s },
            labels_left_out: Vec::new(),
            dynamics_table: Default::default(),
        }
    }

    /// Writes `report.json`, `report.md` and `per_style_accuracy.png` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        // report.json last, so that its presence means the evaluation finished.
        write_files(
            dir,
            &[
                ("report.md", self.markdown().into_bytes()),
                ("per_style_accuracy.png", crate::figure::per_style_png(&self.per_style_accuracy)?),
                ("report.json", serde_json::to_vec_pretty(self)?),
            ],
        )
    }
}

/// Creates `dir` and writes `files` into it in order, naming the file that failed.
pub fn write_files(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(EvalError::io("creating", dir))?;
    for (name, bytes) in files {
        let p = dir.join(name);
        std::fs::write(&p, bytes).map_err(EvalError::io("writing", &p))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_post_processing_description_names_the_contacts_left_unpinned() {
        let every = describe_post(&PostProcess { pin_min_drift_m: 0.0, ..PostProcess::default() });
        assert!(!every.contains("unpinned"), "{every}");
        let held =
            describe_post(&PostProcess { pin_min_drift_m: 0.02, pin_always_frames: 16, ..PostProcess::default() });
        assert!(
            held.ends_with("contacts shorter than 16 frames whose foot stays within 0.02 m left unpinned)"),
            "{held}"
        );
    }
}
