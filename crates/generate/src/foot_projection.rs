//! The foot clean-up inside the reverse process: on the last steps, x̂0 is decoded, its feet
//! are pinned over the contact head's contacts by the post-processing's clean-up, and the
//! change that makes to the joint rotations is added back to x̂0 before the step (a projection
//! of x̂0 onto the constraint, as PhysDiff projects onto physically plausible motion, Yuan et
//! al. 2023). The network then denoises the next steps around planted feet, so the leg that the
//! pins bend is smoothed by the model rather than left with the blend's jerk.

use burn::prelude::*;
use stylemotion_data::representation::{encode, FrameLayout, ROOT_CHANNELS};
use stylemotion_model::{Heads, ModelOutput};
use stylemotion_motion::postprocess::{postprocess_no_worse, PostProcess};

use crate::clip::to_clips;
use crate::denoiser::{Conditions, Denoiser};
use crate::model_file::Loaded;
use crate::sampler::RootFrom;

/// The loaded model as a [`Denoiser`] whose x̂0 is projected at timesteps up to `below`.
pub struct FootProjection<'a> {
    pub loaded: &'a Loaded,
    /// The clean-up applied to x̂0 (the post-processing's, smoothing included if it has one).
    pub post: PostProcess,
    /// x̂0 is projected at every step whose timestep is at most this.
    pub below: usize,
}

impl Denoiser for FootProjection<'_> {
    fn predict_with(&self, x_t: Tensor<3>, t: usize, cond: &Conditions, heads: Heads) -> ModelOutput {
        self.loaded.model.predict_with(x_t, t, cond, heads)
    }

    fn none_content(&self) -> usize {
        self.loaded.model.none_content()
    }

    fn projects_at(&self, t: usize) -> bool {
        t <= self.below
    }

    fn project(&self, x0: Tensor<3>, root: Option<Tensor<3>>, contacts: Option<Tensor<3>>) -> Tensor<3> {
        let (Some(root), Some(contacts)) = (root, contacts) else {
            return x0;
        };
        let loaded = self.loaded;
        let [b, c, frames] = x0.dims();
        let n_rot = loaded.config.network.n_rot;
        let layout = FrameLayout { rotations: n_rot };
        let (rig, th) = (&loaded.rig, loaded.info.prepare.encode.contacts);
        let settings = &loaded.info.prepare.encode;
        let clips = to_clips(loaded, x0.clone(), Some(root), Some(contacts), RootFrom::Stance);
        let mut delta = vec![0.0f32; b * c * frames];
        for (i, clip) in clips.iter().enumerate() {
            let raw = clip.decode(loaded);
            let (post, ..) =
                postprocess_no_worse(&raw, &rig.keys, &clip.contacts(&layout), &self.post, rig.units_per_metre, th);
            let (Ok(before), Ok(after)) = (encode(&raw, rig, settings), encode(&post, rig, settings)) else {
                continue;
            };
            let w = layout.width();
            for f in 0..frames {
                let mut a: Vec<f32> = before.frame(f).iter().map(|&v| v as f32).collect();
                let mut p: Vec<f32> = after.frame(f).iter().map(|&v| v as f32).collect();
                loaded.info.stats.normalise(&mut a[..n_rot + ROOT_CHANNELS]);
                loaded.info.stats.normalise(&mut p[..n_rot + ROOT_CHANNELS]);
                debug_assert_eq!(a.len(), w);
                for ch in 0..n_rot {
                    delta[(i * c + ch) * frames + f] = p[ch] - a[ch];
                }
            }
        }
        x0 + Tensor::from_data(TensorData::new(delta, [b, c, frames]), &loaded.device)
    }
}
