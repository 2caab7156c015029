//! Long clips with all of their windows denoised together: at every step each window predicts
//! x̂0 for its frames, the predictions are averaged where windows overlap, and the whole clip
//! takes one DDIM or DDPM step from that fused x̂0 (the "MultiDiffusion" form, Bar-Tal et al.
//! 2023, "MultiDiffusion: Fusing Diffusion Paths for Controlled Image Generation").
//!
//! The windows share one x_t from the first step on, where [`crate::windows`]' sequential form
//! has each window inpaint the previous one's result and cross-fades the two final predictions
//! over the overlap. Every window of every clip is one forward pass per step (a batch of
//! windows × clips), so a few long clips take one sampler run instead of one per window. On the
//! default model's 300-frame walks it skated 1.2–1.9 points less after post-processing than the
//! sequential form, its planted feet slid less, and its seams measured the same
//! (docs/sampling.md, "Long clips (`--frames 300`)").
//!
//! The averaging weights rise across each overlap along the sequential cross-fade's curve
//! ([`crate::windows::cross_fade_weight`]) and sum to 1 at every frame.

use burn::prelude::*;
use stylemotion_model::{Diffusion, Heads, ModelOutput};

use crate::denoiser::{Conditions, Denoiser};
use crate::noise::Noise;
use crate::sampler::{estimate, guided_by, reverse_step, SamplerSettings};
use crate::windows::{cross_fade_weight, Plan, Stitched, WindowSteer};

/// Windows per forward pass at most. Every window of every clip at once makes the batch grow
/// with clip length × clips (48 clips of 300 frames are 576 windows); beyond this the windows
/// are predicted in turn, in batches of this size, so memory stays bounded.
const WINDOWS_PER_PASS: usize = 512;

/// Each window's weight at each of its frames in the fused clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Fusion {
    starts: Vec<usize>,
    window: usize,
    /// `weights[j][i]`: window j at its frame i.
    weights: Vec<Vec<f32>>,
}

impl Fusion {
    /// Weights of `plan`'s windows: 1 where a window is alone; across an overlap of k frames
    /// with the window before it, its frame i weighs `cross_fade_weight(i, k)`, the earlier
    /// window the rest. Normalised so that the windows covering a frame sum to 1 there (three
    /// windows can cover a frame before the last, pulled-back window).
    pub fn new(plan: &Plan) -> Self {
        let (w, starts) = (plan.window, plan.starts.clone());
        let mut weights: Vec<Vec<f32>> = (0..starts.len())
            .map(|j| {
                let left = if j > 0 { starts[j - 1] + w - starts[j] } else { 0 };
                let right = starts.get(j + 1).map_or(0, |&next| starts[j] + w - next);
                (0..w)
                    .map(|i| {
                        let rise = if i < left { cross_fade_weight(i, left) } else { 1.0 };
                        let fall = if i + right >= w { cross_fade_weight(w - 1 - i, right) } else { 1.0 };
                        rise.min(fall)
                    })
                    .collect()
            })
            .collect();
        let mut total = vec![0.0f32; plan.span()];
        for (s, row) in starts.iter().zip(&weights) {
            for (i, v) in row.iter().enumerate() {
                total[s + i] += v;
            }
        }
        for (s, row) in starts.iter().zip(&mut weights) {
            for (i, v) in row.iter_mut().enumerate() {
                *v /= total[s + i];
            }
        }
        Self { starts, window: w, weights }
    }

    /// The windows of `x [B, C, span]`, window-major along the batch: `[windows · B, C, window]`.
    pub fn split(&self, x: &Tensor<3>) -> Tensor<3> {
        let [b, c, _] = x.dims();
        Tensor::cat(self.starts.iter().map(|&s| x.clone().slice([0..b, 0..c, s..s + self.window])).collect(), 0)
    }

    /// The weighted sum of per-window values `[windows · B, C, window]` as one clip `[B, C, span]`,
    /// built segment by segment between window edges (each segment the sum of the two or three
    /// windows over it), so that the work grows with the windows, not with windows × clip length.
    pub fn fuse(&self, windows: Tensor<3>) -> Tensor<3> {
        let [n, c, w] = windows.dims();
        let b = n / self.starts.len();
        let device = windows.device();
        let weighted: Vec<Tensor<3>> = self
            .weights
            .iter()
            .enumerate()
            .map(|(j, weights)| {
                let weight = Tensor::<1>::from_floats(weights.as_slice(), &device).reshape([1, 1, w]);
                windows.clone().slice([j * b..(j + 1) * b, 0..c, 0..w]) * weight
            })
            .collect();
        let mut edges: Vec<usize> = self.starts.iter().flat_map(|&s| [s, s + w]).collect();
        edges.sort_unstable();
        edges.dedup();
        let segments = edges.windows(2).map(|edge| {
            let (from, to) = (edge[0], edge[1]);
            self.starts
                .iter()
                .zip(&weighted)
                .filter(|(&s, _)| s <= from && to <= s + w)
                .map(|(&s, part)| part.clone().slice([0..b, 0..c, from - s..to - s]))
                .reduce(|sum, part| sum + part)
                .expect("the windows cover the span")
        });
        Tensor::cat(segments.collect(), 2)
    }
}

/// Runs `plan` with every window at once from `x [B, C, plan.span()]` at timestep `start` (pure
/// noise at T − 1 for sampling, the noised input for SDEdit), each window's x̂0 corrected by
/// `steer(window start, its x_t, t)` before the fusion when given.
// The arguments are `denoise_steered`'s (model, diffusion, labels, settings, noise stream,
// state, start, steering) and the plan; bundling them would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn denoise_jointly<D: Denoiser>(
    model: &D,
    diffusion: &Diffusion,
    plan: &Plan,
    cond: &Conditions,
    settings: &SamplerSettings,
    noise: &mut Noise,
    mut x: Tensor<3>,
    start: usize,
    steer: Option<WindowSteer>,
) -> Stitched {
    let fusion = Fusion::new(plan);
    let b = cond.batch();
    let per_window = (1..plan.starts.len()).fold(cond.clone(), |all, _| all.concat(cond));
    let ts = settings.timesteps(diffusion, start);
    let mut last_heads = (None, None);
    for (i, &t) in ts.iter().enumerate() {
        let heads = if i + 1 == ts.len() { Heads::Predict } else { Heads::Skip };
        let windows = fusion.split(&x);
        let out = predict_in_batches(model, &windows, t, &per_window, settings, heads, WINDOWS_PER_PASS);
        let (mut x0, _) = estimate(diffusion, windows.clone(), out.pred, t, settings.clamp_x0);
        if let Some(steer) = steer {
            let [_, c, w] = windows.dims();
            let corrections = plan
                .starts
                .iter()
                .enumerate()
                .map(|(j, &s)| steer(s, &windows.clone().slice([j * b..(j + 1) * b, 0..c, 0..w]), t));
            x0 = x0 + Tensor::cat(corrections.collect(), 0);
        }
        let x0 = fusion.fuse(x0);
        last_heads = (out.root.map(|r| fusion.fuse(r)), out.contacts.map(|p| fusion.fuse(p)));
        x = reverse_step(diffusion, settings, x, x0, None, t, ts.get(i + 1).copied(), noise);
    }
    let cut = |t: Tensor<3>| {
        let [b, c, _] = t.dims();
        t.slice([0..b, 0..c, 0..plan.frames])
    };
    Stitched { x0: cut(x), root: last_heads.0.map(cut), contacts: last_heads.1.map(cut), borders: plan.borders() }
}

/// [`guided_by`] on `windows`, at most `per_pass` of them per forward pass.
fn predict_in_batches<D: Denoiser>(
    model: &D,
    windows: &Tensor<3>,
    t: usize,
    cond: &Conditions,
    settings: &SamplerSettings,
    heads: Heads,
    per_pass: usize,
) -> ModelOutput {
    let n = cond.batch();
    if n <= per_pass {
        return guided_by(model, windows.clone(), t, cond, settings, heads);
    }
    let [_, c, w] = windows.dims();
    let outs: Vec<ModelOutput> = (0..n)
        .step_by(per_pass)
        .map(|s| {
            let e = (s + per_pass).min(n);
            guided_by(model, windows.clone().slice([s..e, 0..c, 0..w]), t, &cond.range(s..e), settings, heads)
        })
        .collect();
    let cat = |parts: Vec<Tensor<3>>| Tensor::cat(parts, 0);
    let heads_of =
        |pick: fn(&ModelOutput) -> Option<Tensor<3>>| outs.iter().map(pick).collect::<Option<Vec<_>>>().map(cat);
    ModelOutput {
        pred: cat(outs.iter().map(|o| o.pred.clone()).collect()),
        root: heads_of(|o| o.root.clone()),
        contacts: heads_of(|o| o.contacts.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(t: Tensor<3>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    #[test]
    fn weights_sum_to_one_and_ramp_as_the_sequential_cross_fade() {
        // 90 frames: windows at 0, 24, 48 and (pulled back) 58; overlaps of 8, 8 and 22 frames.
        let plan = Plan::new(90, 32, 8).unwrap();
        let fusion = Fusion::new(&plan);
        let mut total = vec![0.0f32; plan.span()];
        for (s, row) in fusion.starts.iter().zip(&fusion.weights) {
            for (i, v) in row.iter().enumerate() {
                total[s + i] += v;
            }
        }
        assert!(total.iter().all(|t| (t - 1.0).abs() < 1e-6), "{total:?}");
        // Frame i of the 8-frame overlap at 24..32 weighs the second window as the sequential
        // cross-fade weighs its new window.
        for i in 0..8 {
            assert!((fusion.weights[1][i] - cross_fade_weight(i, 8)).abs() < 1e-6);
            assert!((fusion.weights[0][24 + i] - (1.0 - cross_fade_weight(i, 8))).abs() < 1e-6);
        }
        assert_eq!(fusion.weights[1][8..24], [1.0; 16]);
    }

    #[test]
    fn fusing_the_windows_of_a_clip_gives_the_clip_back() {
        let plan = Plan::new(90, 32, 8).unwrap();
        let fusion = Fusion::new(&plan);
        let d = Device::flex();
        let clip: Vec<f32> = (0..2 * 3 * 90).map(|i| (i as f32 * 0.37).sin()).collect();
        let x = Tensor::<3>::from_data(TensorData::new(clip.clone(), [2, 3, 90]), &d);
        let windows = fusion.split(&x);
        assert_eq!(windows.dims(), [4 * 2, 3, 32]);
        let back = values(fusion.fuse(windows));
        assert!(back.iter().zip(&clip).all(|(a, b)| (a - b).abs() < 1e-5));
    }

    /// x_t scaled, shifted by the content label: a prediction that shows which rows went where.
    struct Toy;

    impl Denoiser for Toy {
        fn predict_with(&self, x: Tensor<3>, t: usize, cond: &Conditions, _heads: Heads) -> ModelOutput {
            let [b, c, f] = x.dims();
            let shift: Vec<f32> = cond.content.iter().flat_map(|&k| std::iter::repeat_n(k as f32, c * f)).collect();
            let shift = Tensor::<3>::from_data(TensorData::new(shift, [b, c, f]), &x.device());
            let root = x.clone().slice([0..b, 0..1, 0..f]) * 2.0;
            ModelOutput { pred: x * (t as f32 * 0.01) + shift, root: Some(root), contacts: None }
        }
        fn none_content(&self) -> usize {
            9
        }
    }

    #[test]
    fn windows_predicted_in_batches_equal_one_pass() {
        let d = Device::flex();
        let x: Vec<f32> = (0..7 * 2 * 5).map(|i| (i as f32 * 0.13).cos()).collect();
        let x = Tensor::<3>::from_data(TensorData::new(x, [7, 2, 5]), &d);
        let cond = Conditions { content: (0..7).collect(), style_weights: vec![vec![1.0, 0.0]; 7] };
        let settings = SamplerSettings { guidance: 2.0, ..SamplerSettings::default() };
        let whole = predict_in_batches(&Toy, &x, 30, &cond, &settings, Heads::Predict, 7);
        let batched = predict_in_batches(&Toy, &x, 30, &cond, &settings, Heads::Predict, 3);
        assert_eq!(values(whole.pred), values(batched.pred));
        assert_eq!(values(whole.root.unwrap()), values(batched.root.unwrap()));
        assert!(batched.contacts.is_none());
    }

    #[test]
    fn a_clip_shorter_than_a_window_is_one_window() {
        let plan = Plan::new(20, 32, 8).unwrap();
        let fusion = Fusion::new(&plan);
        assert_eq!(plan.span(), 32);
        assert_eq!(fusion.weights, vec![vec![1.0; 32]]);
    }
}
