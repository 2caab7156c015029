//! What a run records about its data besides the weights: the label vocabulary, the
//! normalisation statistics, the reference skeleton and the prepare settings. A sampler needs
//! all of it to turn network outputs back into BVH.

use serde::{Deserialize, Serialize};

use crate::stats::NormStats;
use crate::{PrepareSettings, PreparedDataset};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Content labels; the model's content index `i` is `contents[i]`.
    pub contents: Vec<String>,
    /// Style labels; the model's style index `i` is `styles[i]`.
    pub styles: Vec<String>,
    /// Per-channel mean and std of the training windows (one frame's features).
    pub stats: NormStats,
    /// The reference skeleton, as BVH text with no frames.
    pub rig_bvh: String,
    pub units_per_metre: f64,
    pub prepare: PrepareSettings,
}

impl RunInfo {
    pub fn of(ds: &PreparedDataset) -> Self {
        Self {
            contents: ds.contents.clone(),
            styles: ds.styles.clone(),
            stats: ds.stats.clone(),
            rig_bvh: ds.rig_bvh.clone(),
            units_per_metre: ds.units_per_metre,
            prepare: ds.settings.clone(),
        }
    }

    /// How `self` (a checkpoint's) differs from `other` (today's dataset), for a clear refusal.
    pub fn differences(&self, other: &RunInfo) -> Vec<String> {
        let mut out = Vec::new();
        if self.contents != other.contents {
            out.push(format!("content labels: {:?} != {:?}", self.contents, other.contents));
        }
        if self.styles != other.styles {
            out.push(format!("style labels: {:?} != {:?}", self.styles, other.styles));
        }
        if self.stats != other.stats {
            out.push("normalisation statistics differ (the training clips changed)".into());
        }
        if self.rig_bvh != other.rig_bvh || self.units_per_metre != other.units_per_metre {
            out.push("the reference skeleton differs".into());
        }
        if self.prepare != other.prepare {
            out.push(format!("prepare settings: {:?} != {:?}", self.prepare, other.prepare));
        }
        out
    }
}
