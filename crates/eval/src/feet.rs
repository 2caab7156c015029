//! Foot sliding, penetration and float of a set of clips (the motion crate's
//! [`foot_sliding`](stylemotion_motion::foot_sliding)), against the heights at which the
//! training clips plant their feet.
//!
//! Contacts come from each clip's own rows: the data's rule for real windows, the contact head's
//! prediction for generated clips (the frames the model says are planted, which post-processing
//! pins too).

use crate::error::{EvalError, Result};
use serde::{Deserialize, Serialize};
use stylemotion_data::representation::{decode, FrameLayout, Start};
use stylemotion_data::rig::Rig;
use stylemotion_data::{PreparedDataset, Split};
use stylemotion_motion::contacts::floor_level;
use stylemotion_motion::foot_sliding::{floor_contact, foot_sliding, planted_heights, FloorContact, FootSliding};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::{Motion, Vec3};

use crate::metrics::MeanCi;

/// Per-frame contacts (left ankle, left toe, right ankle, right toe) of `frames × width` rows.
pub fn row_contacts(rows: &[f32], layout: &FrameLayout) -> Vec<[f64; 4]> {
    rows.chunks_exact(layout.width())
        .map(|row| std::array::from_fn(|k| row[layout.contact_start() + k] as f64))
        .collect()
}

/// The height (skeleton units) at which each foot joint is planted in the training clips (not
/// their mirrored copies): the yardstick of penetration and float. A joint the clips never plant
/// (synthetic data, clips without steps) falls back to its floor level over all their frames
/// (the 5th percentile of its height, as the contact rule's floor).
pub fn training_planted_heights(ds: &PreparedDataset, rig: &Rig) -> Result<[f64; 4]> {
    let layout = ds.frame_layout;
    let clips: Vec<(Vec<Vec3>, Vec<[f64; 4]>)> = ds
        .clips
        .iter()
        .filter(|c| c.split == Split::Train && !c.mirrored)
        .map(|c| {
            let values: Vec<f64> = c.features.iter().map(|&v| v as f64).collect();
            let motion = decode(&values, rig, c.start, ds.settings.fps);
            (world_positions(&motion), row_contacts(&c.features, &layout))
        })
        .collect();
    if clips.is_empty() {
        return Err(EvalError::Dataset {
            path: ds.source.clone(),
            message: "no training clip to measure the feet's planted heights on".into(),
        });
    }
    let n = rig.skeleton.len();
    let heights = planted_heights(clips.iter().map(|(p, c)| (p.as_slice(), c.as_slice())), n, &rig.keys.feet);
    let all: Vec<Vec3> = clips.iter().flat_map(|(p, _)| p.iter().copied()).collect();
    Ok(std::array::from_fn(|k| heights[k].unwrap_or_else(|| floor_level(&all, n, rig.keys.feet[k]))))
}

/// Decodes `frames × width` rows at the dataset's origin.
pub fn decode_rows(rows: &[f32], rig: &Rig, fps: f64) -> Motion {
    let values: Vec<f64> = rows.iter().map(|&v| v as f64).collect();
    decode(&values, rig, Start::default(), fps)
}

/// Pooled sliding and floor contact of clips given as (motion, contacts).
#[derive(Clone, Copy, Debug, Default)]
pub struct FootFigures {
    pub sliding: FootSliding,
    pub floor: FloorContact,
}

impl FootFigures {
    pub fn of<'a>(
        clips: impl IntoIterator<Item = (&'a Motion, &'a [[f64; 4]])>,
        rig: &Rig,
        planted: &[f64; 4],
    ) -> Self {
        let mut out = FootFigures::default();
        let (n, feet, units) = (rig.skeleton.len(), &rig.keys.feet, rig.units_per_metre);
        for (motion, contacts) in clips {
            let positions = world_positions(motion);
            out.sliding.add(&foot_sliding(&positions, n, feet, contacts, motion.fps(), units));
            out.floor.add(&floor_contact(&positions, n, feet, contacts, planted, units));
        }
        out
    }
}

/// The foot figures of a set over the repeats.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FootMetrics {
    /// Horizontal travel of a planted foot joint per contact span, cm.
    pub sliding_cm_per_contact: MeanCi,
    /// The same per second of contact, cm/s.
    pub sliding_cm_per_s: MeanCi,
    /// Share of contact spans that travel more than 2.5 cm.
    pub sliding_contacts: MeanCi,
    /// Mean depth of the deepest foot joint below its planted height, cm per frame.
    pub penetration_cm: MeanCi,
    /// Mean height of a planted foot joint above its planted height, cm.
    pub float_cm: MeanCi,
    /// Contact spans per repeat (mean).
    pub contacts: f64,
}

/// [`FootFigures`] per repeat, gathered into [`FootMetrics`].
#[derive(Default)]
pub struct FootRepeats(Vec<FootFigures>);

impl FootRepeats {
    pub fn push(&mut self, figures: FootFigures) {
        self.0.push(figures);
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn finish(&self) -> FootMetrics {
        let of = |f: &dyn Fn(&FootFigures) -> f64| MeanCi::of(self.0.iter().map(f).collect());
        FootMetrics {
            sliding_cm_per_contact: of(&|f| f.sliding.cm_per_contact()),
            sliding_cm_per_s: of(&|f| f.sliding.cm_per_second()),
            sliding_contacts: of(&|f| f.sliding.sliding_share()),
            penetration_cm: of(&|f| f.floor.penetration_cm()),
            float_cm: of(&|f| f.floor.float_cm()),
            contacts: self.0.iter().map(|f| f.sliding.contacts as f64).sum::<f64>() / self.0.len().max(1) as f64,
        }
    }
}
