//! `stylemotion eval-transfer`: style transfer over a grid of settings (method × strength ×
//! guidance × content conditioning), every point on the *same* pairs of test window and target,
//! so that the points differ only in how they restyle. Each point reports target style reached
//! against content kept and what of the input's motion is kept; `transfer_curve.md` holds the
//! table, `transfer_curve.png` the style-reached/content-kept plane.

use std::path::Path;

use crate::error::{EvalError, Result};
use serde::{Deserialize, Serialize};
use stylemotion_data::PreparedDataset;
use stylemotion_generate::Loaded;
use stylemotion_model::SplitMix64;
use stylemotion_preview::chart::{Chart, Rgb, ADVANCE};

use crate::eval::check_compatible;
use crate::feet::training_planted_heights;
use crate::kept::KeptRepeats;
use crate::report::write_files;
use crate::store::Classifiers;
use crate::transfer_set::{TransferData, TransferSettings};

/// One setting's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    pub method: String,
    pub strength: f64,
    pub guidance: f32,
    pub style_guidance: Option<f32>,
    pub content_known: bool,
    /// `kept`, `retimed` or `free` ([`stylemotion_generate::RootPath`]).
    pub root_path: String,
    #[serde(default)]
    pub path_guidance: f32,
    pub style_accuracy: f64,
    pub content_accuracy: f64,
    pub contact_agreement: f64,
    pub gait_correlation: f64,
    pub joint_distance_cm: f64,
    /// Mean planar pelvis distance to the input (0 when the path is kept).
    pub root_distance_cm: f64,
    pub sliding_cm_per_contact: f64,
    /// The same after post-processing, as `transfer` writes the clips (absent in curves written
    /// before it was measured).
    #[serde(default)]
    pub post_sliding_cm_per_contact: Option<f64>,
    pub seconds: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    pub model: String,
    pub pairs: usize,
    pub min_target_clips: usize,
    /// The unchanged inputs' content accuracy (the pairs are the same for every point).
    pub input_content_accuracy: f64,
    /// Another real clip of the same content, as motion kept measures it.
    pub reference_contact_agreement: f64,
    pub reference_joint_distance_cm: f64,
    pub points: Vec<CurvePoint>,
}

/// Runs every setting of `grid` on the same pairs (drawn from `seed`); `log` gets one line per
/// point.
pub fn transfer_curve(
    loaded: &Loaded,
    classifiers: &Classifiers,
    ds: &PreparedDataset,
    grid: &[TransferSettings],
    seed: u64,
    log: &mut dyn FnMut(&str),
) -> Result<Curve> {
    let Some(first) = grid.first() else {
        return Err(EvalError::Request("the transfer curve needs at least one setting".into()));
    };
    let shared = check_compatible(loaded, classifiers, ds)?;
    let test: Vec<_> = ds
        .test_windows()
        .into_iter()
        .filter(|w| {
            let c = &ds.clips[w.clip as usize];
            shared.keeps((c.content, c.style))
        })
        .collect();
    let planted = training_planted_heights(ds, &loaded.rig)?;
    let data = TransferData::new(loaded, classifiers, ds, &shared, &test, planted, first.min_target_clips);
    if data.is_empty() {
        return Err(EvalError::Dataset {
            path: ds.source.clone(),
            message: "no test window has a transfer target".into(),
        });
    }
    let mut points = Vec::with_capacity(grid.len());
    let mut reference = (0.0, 0.0);
    let mut input_content = 0.0;
    for settings in grid {
        let clock = std::time::Instant::now();
        let (mut rng, mut reference_rng) = (SplitMix64::new(seed), SplitMix64::new(seed ^ 0x616e_7963));
        let scores = data.run(settings, &mut rng, &mut reference_rng, seed)?;
        let mean = |kept: &[stylemotion_motion::motion_kept::MotionKept]| {
            let mut r = KeptRepeats::default();
            kept.iter().for_each(|k| r.push(*k));
            r.finish()
        };
        let (kept, other) = (mean(&scores.kept), mean(&scores.reference));
        reference = (other.contact_agreement.mean, other.joint_distance_cm.mean);
        input_content = scores.input_content_accuracy;
        let point = CurvePoint {
            method: settings.method.name().into(),
            strength: settings.strength,
            guidance: settings.sampler.guidance,
            style_guidance: settings.sampler.style_guidance,
            content_known: settings.content_known,
            root_path: settings.root.name().into(),
            path_guidance: settings.path_guidance,
            style_accuracy: scores.style_accuracy,
            content_accuracy: scores.content_accuracy,
            contact_agreement: kept.contact_agreement.mean,
            gait_correlation: kept.gait_correlation.mean,
            joint_distance_cm: kept.joint_distance_cm.mean,
            root_distance_cm: 100.0 * scores.root_distance,
            sliding_cm_per_contact: scores.feet.sliding.cm_per_contact(),
            post_sliding_cm_per_contact: Some(scores.post_feet.sliding.cm_per_contact()),
            seconds: clock.elapsed().as_secs_f64(),
        };
        log(&row(&point));
        points.push(point);
    }
    Ok(Curve {
        model: loaded.path.display().to_string(),
        pairs: first.pairs,
        min_target_clips: first.min_target_clips,
        input_content_accuracy: input_content,
        reference_contact_agreement: reference.0,
        reference_joint_distance_cm: reference.1,
        points,
    })
}

fn row(p: &CurvePoint) -> String {
    format!(
        "| {} | {} | {}{} | {} | {} | {:.1} % | {:.1} % | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} | {} |",
        p.method,
        p.strength,
        p.guidance,
        p.style_guidance.map(|w| format!(" / style {w}")).unwrap_or_default(),
        if p.content_known { "input's" } else { "none" },
        match (p.root_path.as_str(), p.path_guidance) {
            ("free", _) => "free".to_string(),
            ("retimed", _) => "route kept, own pace".to_string(),
            (_, w) if w > 0.0 => format!("kept, guided {w}"),
            _ => "kept".to_string(),
        },
        100.0 * p.style_accuracy,
        100.0 * p.content_accuracy,
        p.contact_agreement,
        p.gait_correlation,
        p.joint_distance_cm,
        p.root_distance_cm,
        p.sliding_cm_per_contact,
        p.post_sliding_cm_per_contact.map_or("—".into(), |s| format!("{s:.2}")),
    )
}

impl Curve {
    pub fn markdown(&self) -> String {
        let mut md = format!(
            "# Style transfer over settings: {}\n\n{} pairs of real test window and target style, the same for every \
             row (targets with at least {} training clips of the input's content). Unchanged inputs: content \
             {:.1} %; another real clip of the same content: contact agreement {:.3}, joint distance {:.2} cm.\n\n\
             | method | strength | guidance | content | root | style reached ↑ | content kept ↑ | contact agreement ↑ | \
             gait correlation ↑ | joint distance (cm) ↓ | root path distance (cm) | foot sliding (cm/contact) ↓ | after post-processing ↓ |\n\
             |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            self.model,
            self.pairs,
            self.min_target_clips,
            100.0 * self.input_content_accuracy,
            self.reference_contact_agreement,
            self.reference_joint_distance_cm
        );
        for p in &self.points {
            md.push_str(&row(p));
            md.push('\n');
        }
        md
    }

    /// Style reached (y) against content kept (x), one dot per point, coloured by method, with
    /// the unchanged inputs' content accuracy as a vertical line.
    pub fn png(&self) -> Result<Vec<u8>> {
        const SIZE: i64 = 420;
        const MARGIN: i64 = 60;
        let mut c = Chart::new((SIZE + 2 * MARGIN + 160) as usize, (SIZE + 2 * MARGIN) as usize);
        let (dark, grey) = ([60, 60, 60], [210, 210, 210]);
        let px = |v: f64| MARGIN + (v.clamp(0.0, 1.0) * SIZE as f64).round() as i64;
        let py = |v: f64| MARGIN + SIZE - (v.clamp(0.0, 1.0) * SIZE as f64).round() as i64;
        for q in 0..=4 {
            let v = q as f64 / 4.0;
            c.line((px(0.0), py(v)), (px(1.0), py(v)), grey);
            c.line((px(v), py(0.0)), (px(v), py(1.0)), grey);
            let label = format!("{}%", q * 25);
            c.text(px(0.0) - 8 - (label.len() * ADVANCE * 2) as i64, py(v) - 7, &label, 2, dark);
            c.text(px(v) - 12, py(0.0) + 8, &label, 2, dark);
        }
        c.text(px(0.0), py(0.0) + 30, "content kept", 2, dark);
        c.text(px(0.0), MARGIN - 30, "style reached", 2, dark);
        let input: Rgb = [44, 160, 44];
        c.line((px(self.input_content_accuracy), py(0.0)), (px(self.input_content_accuracy), py(1.0)), input);
        let colour = |m: &str| -> Rgb {
            if m == "inversion" {
                [214, 39, 40]
            } else {
                [31, 119, 180]
            }
        };
        for p in &self.points {
            let (x, y) = (px(p.content_accuracy), py(p.style_accuracy));
            c.rect((x - 4, y - 4), (x + 4, y + 4), colour(&p.method));
        }
        let lx = px(1.0) + 20;
        for (k, (name, col)) in [("sdedit", colour("sdedit")), ("inversion", colour("inversion")), ("inputs", input)]
            .into_iter()
            .enumerate()
        {
            let ly = MARGIN + 20 * k as i64;
            c.rect((lx, ly), (lx + 12, ly + 12), col);
            c.text(lx + 18, ly, name, 2, dark);
        }
        Ok(c.png()?)
    }

    /// Writes `transfer_curve.json`, `.md` and `.png` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_files(
            dir,
            &[
                ("transfer_curve.md", self.markdown().into_bytes()),
                ("transfer_curve.png", self.png()?),
                ("transfer_curve.json", serde_json::to_vec_pretty(self)?),
            ],
        )
    }
}
