//! Clips of any length from a model trained on fixed windows: windows of the model's length
//! overlap, and each new window inpaints the frames already made (its overlap) from the previous
//! ones at every step, so it continues them instead of starting afresh. The root channels of the
//! new frames are appended, so integrating them runs across window borders.

use anyhow::{bail, Result};
use burn::prelude::*;
use stylemotion_model::Diffusion;

use crate::denoiser::{Conditions, Denoiser};
use crate::noise::Noise;
use crate::sampler::{denoise, Known, Settings};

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
            bail!("--frames must be at least 1");
        }
        if overlap >= window {
            bail!("the overlap ({overlap} frames) must be shorter than the model's window ({window} frames)");
        }
        let mut starts = vec![0];
        while starts.last().unwrap() + window < frames {
            let next = (starts.last().unwrap() + window - overlap).min(frames - window);
            starts.push(next);
        }
        Ok(Self { frames, window, starts })
    }
}

/// The stitched result, `[B, C, frames]`, with the frames where each later window's new part begins.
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

fn append(acc: Option<Tensor<3>>, part: Option<Tensor<3>>) -> Option<Tensor<3>> {
    match (acc, part) {
        (Some(a), Some(p)) => Some(Tensor::cat(vec![a, p], 2)),
        (None, p) => p,
        (a, None) => a,
    }
}

/// Runs the plan: `start(frame, noise)` gives each window's initial x and its timestep (pure noise
/// at T − 1 for sampling; the noised input for editing).
pub fn run<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    plan: &Plan,
    cond: &Conditions,
    settings: &Settings,
    noise: &mut Noise,
    mut start: impl FnMut(usize, &mut Noise) -> (Tensor<3>, usize),
) -> Stitched {
    let mut x_acc: Option<Tensor<3>> = None;
    let (mut root_acc, mut contacts_acc) = (None, None);
    let mut borders = Vec::new();
    let mut made = 0;
    for &s in &plan.starts {
        let (x_init, t0) = start(s, noise);
        let [b, c, w] = x_init.dims();
        let device = x_init.device();
        let known = x_acc.as_ref().filter(|_| made > s).map(|acc| {
            let k = made - s;
            let values = Tensor::cat(vec![frames(acc, s, made), Tensor::zeros([b, c, w - k], &device)], 2);
            let mask = Tensor::cat(vec![Tensor::ones([b, 1, k], &device), Tensor::zeros([b, 1, w - k], &device)], 2);
            Known { values, mask }
        });
        let out = denoise(model, diffusion, x_init, t0, cond, settings, noise, known.as_ref());
        let new_from = made.saturating_sub(s);
        if made > 0 {
            borders.push(made);
        }
        x_acc = append(x_acc, Some(frames(&out.x0, new_from, w)));
        root_acc = append(root_acc, out.root.map(|r| frames(&r, new_from, w)));
        contacts_acc = append(contacts_acc, out.contacts.map(|p| frames(&p, new_from, w)));
        made = s + w;
    }
    let cut = |t: Tensor<3>| if made > plan.frames { frames(&t, 0, plan.frames) } else { t };
    Stitched {
        x0: cut(x_acc.expect("a plan has at least one window")),
        root: root_acc.map(cut),
        contacts: contacts_acc.map(cut),
        borders,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
