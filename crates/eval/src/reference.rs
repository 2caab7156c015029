//! Reference values of the motion metrics on real data, so that every generated figure has its
//! real neighbour (docs/evaluation.md, "Real-data reference"): per subset of a dataset (the
//! folders of Bandai-Namco's dataset-1 and dataset-2) and for the whole of it,
//! - each split's foot skating ratio, jitter, foot sliding, penetration and float;
//! - what one real clip "keeps" of another of the same content: a test window against a window
//!   of another test clip, and against a training window — the far end of the scale on which
//!   transfer's "motion kept" is read (the near end, a clip against itself, is exact).
//!
//! Windows are the dataset's own (mirrored copies left out), drawn R times.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use crate::error::{EvalError, Result};
use serde::{Deserialize, Serialize};
use stylemotion_data::{PreparedDataset, Split, Window};
use stylemotion_model::SplitMix64;
use stylemotion_motion::Motion;

use crate::feet::{decode_rows, row_contacts, training_planted_heights, FootFigures, FootMetrics, FootRepeats};
use crate::kept::{kept_between, KeptMetrics, KeptRepeats};
use crate::metrics::{motion_metrics, MeanCi};

/// How much to draw.
#[derive(Clone, Copy, Debug)]
pub struct ReferenceSettings {
    /// Windows (or window pairs) per set and repeat; fewer when a set has fewer.
    pub n: usize,
    pub repeats: usize,
    pub seed: u64,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        Self { n: 1000, repeats: 3, seed: 0 }
    }
}

/// One split's motion metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitReference {
    pub windows: usize,
    pub foot_skating: MeanCi,
    /// m/s³.
    pub jitter: MeanCi,
    pub feet: FootMetrics,
}

/// One subset's reference values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupReference {
    /// The subset's folder, or `all`.
    pub group: String,
    pub train: Option<SplitReference>,
    pub test: Option<SplitReference>,
    /// A test window against a window of another test clip of the same content.
    pub test_vs_test: Option<KeptMetrics>,
    /// A test window against a training window of the same content.
    pub train_vs_test: Option<KeptMetrics>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    pub data: String,
    pub window: usize,
    pub repeats: usize,
    /// Planted heights of the foot joints in the training clips (cm above y = 0): left ankle,
    /// left toe, right ankle, right toe.
    pub planted_heights_cm: [f64; 4],
    pub groups: Vec<GroupReference>,
}

/// The subset a clip belongs to: the first folder of its path under the dataset (`dataset-1`),
/// or `all` for a flat folder.
pub fn group_of(source: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(source).unwrap_or(path);
    let parts: Vec<_> = rel.components().collect();
    if parts.len() > 1 {
        parts[0].as_os_str().to_string_lossy().into_owned()
    } else {
        "all".into()
    }
}

/// `n` draws (without replacement while they last) from `items`.
fn draw<T: Copy>(items: &[T], n: usize, rng: &mut SplitMix64) -> Vec<T> {
    let mut idx: Vec<usize> = (0..items.len()).collect();
    (0..n.min(items.len()))
        .map(|i| {
            idx.swap(i, i + rng.below(items.len() - i));
            items[idx[i]]
        })
        .collect()
}

/// Reference values of `ds` (see the module's documentation).
pub fn real_reference(ds: &PreparedDataset, settings: &ReferenceSettings) -> Result<Reference> {
    if settings.n == 0 || settings.repeats == 0 {
        return Err(EvalError::Request("the reference needs at least one window and one repeat".into()));
    }
    let rig = ds.rig().map_err(|e| e.in_clip(&ds.source))?;
    let planted = training_planted_heights(ds, &rig)?;
    let th = ds.settings.encode.contacts;
    let fps = ds.settings.fps;
    let layout = ds.frame_layout;
    let motion_of = |w: Window| -> Motion { decode_rows(ds.window_frames(w), &rig, fps) };
    let mut groups: BTreeMap<String, Vec<Window>> = BTreeMap::new();
    for w in &ds.windows {
        let clip = &ds.clips[w.clip as usize];
        if !clip.mirrored {
            groups.entry(group_of(&ds.source, &clip.path)).or_default().push(*w);
        }
    }
    if groups.len() > 1 {
        groups
            .insert("all".into(), ds.windows.iter().copied().filter(|w| !ds.clips[w.clip as usize].mirrored).collect());
    }
    let split_reference = |windows: &[Window], salt: u64| -> Option<SplitReference> {
        if windows.is_empty() {
            return None;
        }
        let (mut skating, mut jitter, mut feet) = (Vec::new(), Vec::new(), FootRepeats::default());
        for r in 0..settings.repeats {
            let mut rng = SplitMix64::new(settings.seed.wrapping_mul(1_000_003).wrapping_add(salt + r as u64));
            let picked = draw(windows, settings.n, &mut rng);
            let motions: Vec<Motion> = picked.iter().map(|w| motion_of(*w)).collect();
            let contacts: Vec<Vec<[f64; 4]>> =
                picked.iter().map(|w| row_contacts(ds.window_frames(*w), &layout)).collect();
            let (s, j): (Vec<f64>, Vec<f64>) = motions.iter().map(|m| motion_metrics(m, &rig, th)).unzip();
            skating.push(s.iter().sum::<f64>() / s.len() as f64);
            jitter.push(j.iter().sum::<f64>() / j.len() as f64);
            feet.push(FootFigures::of(motions.iter().zip(contacts.iter().map(Vec::as_slice)), &rig, &planted));
        }
        Some(SplitReference {
            windows: windows.len(),
            foot_skating: MeanCi::of(skating),
            jitter: MeanCi::of(jitter),
            feet: feet.finish(),
        })
    };
    // Pairs of a test window and a window of another clip of the same content, from `others`.
    let pair_reference = |tests: &[Window], others: &[Window], salt: u64| -> Option<KeptMetrics> {
        let mut by_content: HashMap<usize, Vec<Window>> = HashMap::new();
        for w in others {
            by_content.entry(ds.clips[w.clip as usize].content).or_default().push(*w);
        }
        let mut kept = KeptRepeats::default();
        let mut any = false;
        for r in 0..settings.repeats {
            let mut rng = SplitMix64::new(settings.seed.wrapping_mul(1_000_033).wrapping_add(salt + r as u64));
            kept.start_repeat();
            for w in draw(tests, settings.n, &mut rng) {
                let Some(pool) = by_content.get(&ds.clips[w.clip as usize].content) else { continue };
                let pool: Vec<Window> = pool.iter().copied().filter(|o| o.clip != w.clip).collect();
                if pool.is_empty() {
                    continue;
                }
                let other = pool[rng.below(pool.len())];
                kept.push(kept_between(&motion_of(w), &motion_of(other), &rig, th));
                any = true;
            }
        }
        any.then(|| kept.finish())
    };
    let split_of = |ws: &[Window], split: Split| -> Vec<Window> {
        ws.iter().copied().filter(|w| ds.clips[w.clip as usize].split == split).collect()
    };
    let groups = groups
        .into_iter()
        .enumerate()
        .map(|(g, (group, windows))| {
            let salt = 1000 * g as u64;
            let (train, test) = (split_of(&windows, Split::Train), split_of(&windows, Split::Test));
            GroupReference {
                group,
                train: split_reference(&train, salt),
                test: split_reference(&test, salt + 100),
                test_vs_test: pair_reference(&test, &test, salt + 200),
                train_vs_test: pair_reference(&test, &train, salt + 300),
            }
        })
        .collect();
    Ok(Reference {
        data: ds.source.display().to_string(),
        window: ds.settings.window,
        repeats: settings.repeats,
        planted_heights_cm: planted.map(|h| 100.0 * h / rig.units_per_metre),
        groups,
    })
}

impl Reference {
    /// The reference as Markdown tables: one row per (subset, split) for the per-clip figures,
    /// one per (subset, pairing) for the motion-kept figures.
    pub fn markdown(&self) -> String {
        let h = self.planted_heights_cm;
        let mut md = format!(
            "# Real-data reference: {}\n\n{}-frame windows, mirrored copies left out, mean ± 1.96·σ/√R over R = {} draws. \
             Planted heights of the foot joints in the training clips: left ankle {:.1} cm, left toe {:.1}, \
             right ankle {:.1}, right toe {:.1}.\n\n",
            self.data, self.window, self.repeats, h[0], h[1], h[2], h[3]
        );
        md.push_str(
            "| subset | split | windows | skating ratio | jitter (m/s³) | sliding per contact (cm) | contacts sliding > 2.5 cm | planted-foot speed (cm/s) | penetration (cm) | float (cm) |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for g in &self.groups {
            for (split, r) in [("train", &g.train), ("test", &g.test)] {
                if let Some(r) = r {
                    let f = &r.feet;
                    md.push_str(&format!(
                        "| {} | {split} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                        g.group,
                        r.windows,
                        r.foot_skating.show(3),
                        r.jitter.show(1),
                        f.sliding_cm_per_contact.show(2),
                        f.sliding_contacts.show(3),
                        f.sliding_cm_per_s.show(2),
                        f.penetration_cm.show(2),
                        f.float_cm.show(2),
                    ));
                }
            }
        }
        md.push_str(
            "\n| subset | pair | contact agreement | gait correlation | gait lag (frames) | joint distance (cm) | legs | arms | torso and head | pairs with a gait |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for g in &self.groups {
            for (pair, k) in
                [("test vs another test clip", &g.test_vs_test), ("test vs a training clip", &g.train_vs_test)]
            {
                if let Some(k) = k {
                    md.push_str(&format!(
                        "| {} | {pair}, same content | {} | {} | {} | {} | {} | {} | {} | {:.0} % |\n",
                        g.group,
                        k.contact_agreement.show(3),
                        k.gait_correlation.show(3),
                        k.gait_lag_frames.show(2),
                        k.joint_distance_cm.show(2),
                        k.legs_cm.show(2),
                        k.arms_cm.show(2),
                        k.torso_cm.show(2),
                        100.0 * k.gait_pairs,
                    ));
                }
            }
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_are_the_first_folder_under_the_dataset() {
        let src = Path::new("/d/bandai");
        assert_eq!(group_of(src, Path::new("/d/bandai/dataset-1/data/a.bvh")), "dataset-1");
        assert_eq!(group_of(src, Path::new("/d/bandai/a.bvh")), "all");
    }
}
