//! Between the network's normalised tensors and clips: feature rows (denormalised with the
//! model's statistics), predicted contacts, and decoding onto the training skeleton; and the
//! other way for an input clip.
//!
//! The diffused tensor holds the rotations for the full model, then the normalised root under
//! `diffuse_root`; for the baselines it also holds the normalised root and the contacts mapped to
//! ±1 (see `ModelConfig::diffused_channels`).

use crate::error::{GenerateError, Result};
use burn::prelude::*;
use stylemotion_data::representation::{
    decode, encode, root_from_stance, FrameLayout, Start, CONTACT_CHANNELS, ROOT_CHANNELS,
};
use stylemotion_motion::resample::resample;
use stylemotion_motion::Motion;

use crate::model_file::Loaded;
use crate::sampler::RootFrom;

/// One generated or edited clip in the representation.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub frames: usize,
    /// `frames × width` raw feature rows (contacts as probabilities).
    pub rows: Vec<f32>,
    pub start: Start,
}

impl Clip {
    /// Per-frame contact probabilities for the post-processing (left ankle, left toe, right ankle, right toe).
    pub fn contacts(&self, layout: &FrameLayout) -> Vec<[f64; 4]> {
        let w = layout.width();
        (0..self.frames)
            .map(|f| std::array::from_fn(|k| self.rows[f * w + layout.contact_start() + k] as f64))
            .collect()
    }

    /// The clip as motion on the model's skeleton at the model's frame rate.
    pub fn decode(&self, loaded: &Loaded) -> Motion {
        let values: Vec<f64> = self.rows.iter().map(|&v| v as f64).collect();
        decode(&values, &loaded.rig, self.start, loaded.info.prepare.fps)
    }
}

fn names(s: &stylemotion_motion::Skeleton) -> Vec<&str> {
    s.joints.iter().map(|j| j.name.as_str()).collect()
}

fn host(t: Tensor<3>) -> (Vec<f32>, [usize; 3]) {
    let dims = t.dims();
    (t.into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 tensor"), dims)
}

/// Frames of the Gaussian that smooths the stance root's change to the head's velocity
/// ([`root_from_stance`]). Chosen by `stylemotion eval` and the long walks (docs/sampling.md).
pub const STANCE_ROOT_SIGMA: f64 = 0.5;

/// Splits a batch of sampler outputs into clips: x0 `[B, diffused, T]`, and the heads' root
/// `[B, 4, T]` and contacts `[B, 4, T]` for the full model, the planar root velocity taken from
/// `root_from`.
pub fn to_clips(
    loaded: &Loaded,
    x0: Tensor<3>,
    root: Option<Tensor<3>>,
    contacts: Option<Tensor<3>>,
    root_from: RootFrom,
) -> Vec<Clip> {
    let n_rot = loaded.config.network.n_rot;
    let (x, [b, c, t]) = host(x0);
    let root = root.map(host);
    let contacts = contacts.map(host);
    let layout = FrameLayout { rotations: n_rot };
    let w = layout.width();
    (0..b)
        .map(|i| {
            let mut rows = vec![0.0f32; t * w];
            let at = |v: &[f32], ch: usize, chs: usize, f: usize| v[(i * chs + ch) * t + f];
            for f in 0..t {
                let row = &mut rows[f * w..(f + 1) * w];
                for (ch, v) in row[..n_rot].iter_mut().enumerate() {
                    *v = at(&x, ch, c, f);
                }
                // The diffused root where x carries it (baselines, `diffuse_root`), else the head's.
                for ch in 0..ROOT_CHANNELS {
                    row[n_rot + ch] = match &root {
                        Some((r, _)) if c < n_rot + ROOT_CHANNELS => at(r, ch, ROOT_CHANNELS, f),
                        _ => at(&x, n_rot + ch, c, f),
                    };
                }
                loaded.info.stats.denormalise(&mut row[..n_rot + ROOT_CHANNELS]);
                for ch in 0..CONTACT_CHANNELS {
                    row[layout.contact_start() + ch] = match &contacts {
                        Some((p, _)) => at(p, ch, CONTACT_CHANNELS, f),
                        None => ((at(&x, n_rot + ROOT_CHANNELS + ch, c, f) + 1.0) / 2.0).clamp(0.0, 1.0),
                    };
                }
            }
            if root_from == RootFrom::Stance {
                let mut values: Vec<f64> = rows.iter().map(|&v| v as f64).collect();
                root_from_stance(&mut values, &loaded.rig, loaded.info.prepare.fps, STANCE_ROOT_SIGMA);
                rows = values.iter().map(|&v| v as f32).collect();
            }
            Clip { frames: t, rows, start: Start::default() }
        })
        .collect()
}

/// An input clip encoded for editing.
#[derive(Clone, Debug)]
pub struct Input {
    /// The clip resampled to the model's frame rate (what the result is compared against).
    pub motion: Motion,
    /// Raw feature rows, `frames × width`.
    pub rows: Vec<f32>,
    pub frames: usize,
    pub start: Start,
}

impl Input {
    /// Encodes `motion`, refusing a skeleton other than the model's.
    pub fn encode(loaded: &Loaded, motion: &Motion) -> Result<Self> {
        let (ours, theirs) = (&loaded.rig.skeleton, &motion.skeleton);
        if !theirs.same_topology(ours) {
            let first = names(ours).into_iter().zip(names(theirs)).find(|(a, b)| a != b);
            let detail = match first {
                Some((a, b)) => format!("the first difference is `{b}` where the model has `{a}`"),
                None => "the parents of some joints differ".into(),
            };
            return Err(GenerateError::Input(format!(
                "the input's skeleton is not the model's: it has {} joints, the model's {} ({detail}); \
                 style transfer needs a clip on the skeleton the model was trained on",
                theirs.len(),
                ours.len()
            )));
        }
        let fps = loaded.info.prepare.fps;
        let motion = if (motion.fps() - fps).abs() > 1e-6 { resample(motion, fps) } else { motion.clone() };
        let enc = encode(&motion, &loaded.rig, &loaded.info.prepare.encode)?;
        let rows = enc.values.iter().map(|&v| v as f32).collect();
        Ok(Self { motion, rows, frames: enc.frames, start: enc.start })
    }

    /// The diffused channels, normalised, as `[1, diffused, frames]` (frames padded to at least
    /// `min_frames` by repeating the last frame).
    pub fn diffused(&self, loaded: &Loaded, min_frames: usize) -> Tensor<3> {
        let n_rot = loaded.config.network.n_rot;
        // Baselines diffuse contacts as 2f − 1; the statistics leave contacts unnormalised.
        self.channels(loaded, min_frames, 0..loaded.config.diffused_channels(), |ch, v| {
            if ch >= n_rot + ROOT_CHANNELS {
                2.0 * v - 1.0
            } else {
                v
            }
        })
    }

    /// The normalised root channels, `[1, 4, frames]`, padded as [`Input::diffused`].
    pub fn normalised_root(&self, loaded: &Loaded, min_frames: usize) -> Tensor<3> {
        let n_rot = loaded.config.network.n_rot;
        self.channels(loaded, min_frames, n_rot..n_rot + ROOT_CHANNELS, |_, v| v)
    }

    /// Channels `range` of the normalised rows, mapped by `map(channel, value)`, as
    /// `[1, range.len(), frames]` with frames padded to `min_frames` by repeating the last one.
    fn channels(
        &self,
        loaded: &Loaded,
        min_frames: usize,
        range: std::ops::Range<usize>,
        map: impl Fn(usize, f32) -> f32,
    ) -> Tensor<3> {
        let w = loaded.config.network.n_rot + ROOT_CHANNELS + CONTACT_CHANNELS;
        let (t, c) = (self.frames.max(min_frames), range.len());
        let mut out = vec![0.0f32; c * t];
        for f in 0..t {
            let src = f.min(self.frames - 1);
            let mut row = self.rows[src * w..(src + 1) * w].to_vec();
            loaded.info.stats.normalise(&mut row);
            for (k, ch) in range.clone().enumerate() {
                out[k * t + f] = map(ch, row[ch]);
            }
        }
        Tensor::from_data(TensorData::new(out, [1, c, t]), &loaded.device)
    }
}
