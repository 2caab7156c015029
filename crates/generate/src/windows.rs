//! Clips of any length from a model trained on fixed windows: windows of the model's length
//! overlap, and each new window inpaints the frames already made (its overlap) from the previous
//! ones at every step, so it continues them instead of starting afresh. Over the overlap the
//! result cross-fades from the previous window's frames to the new window's own prediction
//! (rotations, root channels and contacts alike) along [`cross_fade_weight`], so no frame
//! switches from one window to the other at once: with smooth output, a hard switch shows as a
//! velocity jump at every border. The root channels are per-frame velocities, so integrating them
//! runs across borders.

use crate::error::{GenerateError, Result};
use burn::prelude::*;
use stylemotion_model::Diffusion;

use crate::denoiser::{Conditions, Denoiser};
use crate::noise::Noise;
use crate::sampler::{denoise_steered, Known, SamplerSettings};

/// The overlap of `sample` and `transfer` when none is given: a quarter window. More overlap
/// smooths the seams further but damps the motion: at half a window the 300-frame raise-up
/// gestures' hands moved 55 % slower and the walks' hands 9 % (docs/sampling.md, "Seams").
pub fn default_overlap(window: usize) -> usize {
    window / 4
}

/// The later window's weight at frame `i` of an overlap of `overlap` frames (the earlier one
/// weighs the rest): smoothstep, 3x² − 2x³ of x = (i + 1) / (overlap + 1). Its slope is zero at both
/// ends of the overlap, so where two windows disagree the blend bends their difference in
/// gently; a linear ramp turns it on at a constant rate from the overlap's first frame, a kink
/// in the joints' velocity there. Symmetric: the weights at i and at overlap − 1 − i sum to 1.
pub fn cross_fade_weight(i: usize, overlap: usize) -> f32 {
    let x = (i + 1) as f32 / (overlap + 1) as f32;
    x * x * (3.0 - 2.0 * x)
}

/// Where the windows start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    pub frames: usize,
    pub window: usize,
    pub starts: Vec<usize>,
}

impl Plan {
    /// Windows of `window` frames advancing by `window − overlap`; the last one is pulled back to
    /// end at the clip's end (so it overlaps more). A clip shorter than a window is one window, cut.
    pub fn new(frames: usize, window: usize, overlap: usize) -> Result<Self> {
        if frames == 0 {
            return Err(GenerateError::Request("a clip needs at least 1 frame".into()));
        }
        if overlap >= window {
            return Err(GenerateError::Request(format!(
                "the overlap ({overlap} frames) must be shorter than the model's window ({window} frames)"
            )));
        }
        let mut starts = vec![0];
        while starts.last().unwrap() + window < frames {
            let next = (starts.last().unwrap() + window - overlap).min(frames - window);
            starts.push(next);
        }
        Ok(Self { frames, window, starts })
    }

    /// Frames the windows cover: the clip, or one whole window when the clip is shorter.
    pub fn span(&self) -> usize {
        self.starts.last().map_or(0, |s| s + self.window)
    }

    /// The frames where the windows' cross-fades begin and end: each later window's first frame,
    /// and the frame after the earlier window's last. A seam shows at either end (at the first
    /// frame of a linear ramp more than at its last: docs/sampling.md, "Seams").
    pub fn borders(&self) -> Vec<usize> {
        let mut borders: Vec<usize> = self.starts.windows(2).flat_map(|w| [w[1], w[0] + self.window]).collect();
        borders.sort_unstable();
        borders.dedup();
        borders
    }
}

/// The stitched result, `[B, C, frames]`, with the frames where its cross-fades begin and end ([`Plan::borders`]).
#[derive(Clone, Debug)]
pub struct Stitched {
    pub x0: Tensor<3>,
    pub root: Option<Tensor<3>>,
    pub contacts: Option<Tensor<3>>,
    pub borders: Vec<usize>,
}

fn frames(t: &Tensor<3>, from: usize, to: usize) -> Tensor<3> {
    let [b, c, _] = t.dims();
    t.clone().slice([0..b, 0..c, from..to])
}

/// `acc` (frames made so far) continued by window `part`, which starts at frame `s` and
/// overlaps the last `overlap` frames of `acc`: over the overlap, frame i of it weighs the new
/// window by [`cross_fade_weight`]`(i, overlap)`.
fn cross_fade(acc: Option<Tensor<3>>, part: &Tensor<3>, s: usize, overlap: usize) -> Tensor<3> {
    let [b, c, w] = part.dims();
    let Some(acc) = acc else { return part.clone() };
    if overlap == 0 {
        return Tensor::cat(vec![acc, part.clone()], 2);
    }
    let device = part.device();
    let ramp: Vec<f32> = (0..overlap).map(|i| cross_fade_weight(i, overlap)).collect();
    let alpha = Tensor::<1>::from_floats(ramp.as_slice(), &device).reshape([1, 1, overlap]).expand([b, c, overlap]);
    let old = frames(&acc, s, s + overlap);
    let new = frames(part, 0, overlap);
    let faded = old.clone() + (new - old) * alpha;
    Tensor::cat(vec![frames(&acc, 0, s), faded, frames(part, overlap, w)], 2)
}

/// Runs the plan: `start(frame, noise)` gives each window's initial x and its timestep (pure noise
/// at T − 1 for sampling; the noised input for editing).
pub fn denoise_windows<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    plan: &Plan,
    cond: &Conditions,
    settings: &SamplerSettings,
    noise: &mut Noise,
    start: impl FnMut(usize, &mut Noise) -> (Tensor<3>, usize),
) -> Stitched {
    denoise_windows_steered(model, diffusion, plan, cond, settings, noise, start, None)
}

/// A [`crate::sampler::Steer`] for every window: `(window start, x_t, t)` → x̂0 correction.
pub type WindowSteer<'a> = &'a dyn Fn(usize, &Tensor<3>, usize) -> Tensor<3>;

/// [`denoise_windows`] with each window's reverse process steered by `steer(window start, x_t, t)` (see
/// [`crate::sampler::Steer`]).
#[allow(clippy::too_many_arguments)]
pub fn denoise_windows_steered<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    plan: &Plan,
    cond: &Conditions,
    settings: &SamplerSettings,
    noise: &mut Noise,
    mut start: impl FnMut(usize, &mut Noise) -> (Tensor<3>, usize),
    steer: Option<WindowSteer>,
) -> Stitched {
    let mut x_acc: Option<Tensor<3>> = None;
    let (mut root_acc, mut contacts_acc) = (None, None);
    let mut made = 0;
    for &s in &plan.starts {
        let (x_init, t0) = start(s, noise);
        let [b, c, w] = x_init.dims();
        let device = x_init.device();
        let known = x_acc.as_ref().filter(|_| made > s).map(|acc| {
            let k = made - s;
            let values = Tensor::cat(vec![frames(acc, s, made), Tensor::zeros([b, c, w - k], &device)], 2);
            let mask = Tensor::cat(vec![Tensor::ones([b, 1, k], &device), Tensor::zeros([b, 1, w - k], &device)], 2);
            Known { values, mask, exact: false }
        });
        let window_steer = steer.map(|f| move |x: &Tensor<3>, t: usize| f(s, x, t));
        let out = denoise_steered(
            model,
            diffusion,
            x_init,
            t0,
            cond,
            settings,
            noise,
            known.as_ref(),
            window_steer.as_ref().map(|f| f as crate::sampler::Steer),
        );
        let overlap = made.saturating_sub(s);
        x_acc = Some(cross_fade(x_acc, &out.x0, s, overlap));
        root_acc = out.root.map(|r| cross_fade(root_acc, &r, s, overlap));
        contacts_acc = out.contacts.map(|p| cross_fade(contacts_acc, &p, s, overlap));
        made = s + w;
    }
    let cut = |t: Tensor<3>| if made > plan.frames { frames(&t, 0, plan.frames) } else { t };
    Stitched {
        x0: cut(x_acc.expect("a plan has at least one window")),
        root: root_acc.map(cut),
        contacts: contacts_acc.map(cut),
        borders: plan.borders(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overlap_cross_fades_from_the_old_frames_to_the_new() {
        let d = Device::flex();
        let acc = Tensor::<3>::from_data(TensorData::new(vec![1.0f32; 6], [1, 1, 6]), &d);
        let part = Tensor::<3>::from_data(TensorData::new(vec![4.0f32; 5], [1, 1, 5]), &d);
        // The new window starts at frame 3: frames 3..6 are the overlap, at x = 1/4, 2/4, 3/4 of
        // it, weighing the new window by smoothstep(x) = 5/32, 1/2, 27/32.
        let out = cross_fade(Some(acc), &part, 3, 3).into_data().try_into_vec::<f32>().unwrap();
        let expected = [1.0, 1.0, 1.0, 1.0 + 3.0 * 5.0 / 32.0, 2.5, 1.0 + 3.0 * 27.0 / 32.0, 4.0, 4.0];
        assert!(out.iter().zip(&expected).all(|(a, b)| (a - b).abs() < 1e-6), "{out:?}");
    }

    #[test]
    fn the_cross_fade_starts_and_ends_flat_and_is_symmetric() {
        for overlap in [1, 8, 16, 22] {
            for i in 0..overlap {
                let (w, mirror) = (cross_fade_weight(i, overlap), cross_fade_weight(overlap - 1 - i, overlap));
                assert!((w + mirror - 1.0).abs() < 1e-6, "{overlap} {i}");
                assert!(i == 0 || w > cross_fade_weight(i - 1, overlap));
            }
        }
        // Over 16 frames the first step is a sixth of a linear ramp's (1/17), so the
        // velocity of a blend between two windows that disagree starts changing slowly.
        let (first, linear) = (cross_fade_weight(0, 16), 1.0 / 17.0);
        assert!(first < linear / 5.0, "{first} against {linear}");
    }

    #[test]
    fn plans_cover_the_clip() {
        assert_eq!(Plan::new(20, 32, 8).unwrap().starts, vec![0]);
        assert_eq!(Plan::new(32, 32, 8).unwrap().starts, vec![0]);
        assert_eq!(Plan::new(80, 32, 8).unwrap().starts, vec![0, 24, 48]);
        assert_eq!(Plan::new(90, 32, 8).unwrap().starts, vec![0, 24, 48, 58]);
        assert!(Plan::new(90, 32, 32).is_err());
        assert!(Plan::new(0, 32, 8).is_err());
    }
}
