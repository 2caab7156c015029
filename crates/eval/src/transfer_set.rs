//! One set of style transfers for the evaluation: real test windows, each restyled to another
//! style, scored by the classifiers, against the input ("motion kept") and the foot metrics.
//!
//! Targets are drawn among the styles that have at least `min_target_clips` training clips of the
//! input's content (3 by default): a target the training data never showed with this content
//! (Bandai-Namco's dataset 1 has kicks and dances in the normal style only) asks the model for
//! something it cannot know, and would score the protocol rather than the model. With 0 every
//! other scored style is a target, and the draws are those of the protocol before the rule.

use std::collections::HashMap;

use crate::error::Result;
use stylemotion_data::representation::Start;
use stylemotion_data::{PreparedDataset, Split, Window};
use stylemotion_generate::transfer::root_path_distance;
use stylemotion_generate::windows::default_overlap;
use stylemotion_generate::{
    transfer, Input, Loaded, RootPath, SamplerSettings, Stitching, TransferMethod, TransferRequest,
};
use stylemotion_model::SplitMix64;
use stylemotion_motion::motion_kept::MotionKept;
use stylemotion_motion::postprocess::{postprocess_no_worse, PostProcess};
use stylemotion_motion::Motion;

use crate::feet::{decode_rows, FootFigures};
use crate::kept::kept_between;
use crate::metrics::accuracy;
use crate::reference::group_of;
use crate::sampling::one_hot_style;
use crate::store::Classifiers;
use crate::vocab::SharedLabels;

/// How to restyle.
#[derive(Clone, Copy, Debug)]
pub struct TransferSettings {
    pub pairs: usize,
    pub strength: f64,
    pub method: TransferMethod,
    /// Condition on the input's content label (else `none`).
    pub content_known: bool,
    pub root: RootPath,
    /// Weight of the kept path's guidance (0: off).
    pub path_guidance: f32,
    pub sampler: SamplerSettings,
    pub min_target_clips: usize,
    /// The clean-up `transfer` writes its clips with, scored beside the raw output.
    pub post: PostProcess,
}

/// What one set of transfers scored.
#[derive(Clone, Debug, Default)]
pub struct TransferScores {
    pub style_accuracy: f64,
    pub content_accuracy: f64,
    /// Metres.
    pub root_distance: f64,
    pub input_style_accuracy: f64,
    pub input_content_accuracy: f64,
    pub kept: Vec<MotionKept>,
    /// Input against another real test clip of its content.
    pub reference: Vec<MotionKept>,
    pub feet: FootFigures,
    /// The same after `settings.post` (kept where it does not raise skating, as `transfer` writes
    /// the clips).
    pub post_feet: FootFigures,
    /// Per pair: the target (dataset style index), whether the style classifier agreed with it
    /// and whether the content classifier kept the input's content.
    pub hits: Vec<(usize, bool, bool)>,
    /// With rotations-only classifiers: their style accuracy against the target and content
    /// accuracy against the input's content, on the restyled clips and on the inputs.
    pub rotations_only: Option<RotationsOnly>,
    /// Per pair: the input's subset of the dataset (`reference::group_of`: Bandai-Namco's
    /// dataset-1 or dataset-2).
    pub input_subsets: Vec<String>,
}

/// The rotations-only classifiers' reading of a transfer set.
#[derive(Clone, Copy, Debug, Default)]
pub struct RotationsOnly {
    pub style_accuracy: f64,
    pub content_accuracy: f64,
    pub input_style_accuracy: f64,
    pub input_content_accuracy: f64,
}

/// The windows, labels and yardsticks every transfer set of one evaluation shares.
pub struct TransferData<'a> {
    pub loaded: &'a Loaded,
    pub classifiers: &'a Classifiers,
    pub ds: &'a PreparedDataset,
    pub shared: &'a SharedLabels,
    pub planted: [f64; 4],
    /// Classifiers that see rotations only, with the same labels as `classifiers`.
    pub rotations_only: Option<&'a Classifiers>,
    /// Test windows whose content has a target, and their targets by content.
    inputs: Vec<Window>,
    targets: HashMap<usize, Vec<usize>>,
    test_by_content: HashMap<usize, Vec<Window>>,
}

impl<'a> TransferData<'a> {
    pub fn new(
        loaded: &'a Loaded,
        classifiers: &'a Classifiers,
        ds: &'a PreparedDataset,
        shared: &'a SharedLabels,
        test: &[Window],
        planted: [f64; 4],
        min_target_clips: usize,
    ) -> Self {
        let label_of = |w: &Window| {
            let c = &ds.clips[w.clip as usize];
            (c.content, c.style)
        };
        let mut clips: HashMap<(usize, usize), usize> = HashMap::new();
        for c in ds.clips.iter().filter(|c| c.split == Split::Train && !c.mirrored) {
            *clips.entry((c.content, c.style)).or_default() += 1;
        }
        let styles = shared.styles();
        let mut targets: HashMap<usize, Vec<usize>> = HashMap::new();
        let mut test_by_content: HashMap<usize, Vec<Window>> = HashMap::new();
        for w in test {
            let content = label_of(w).0;
            test_by_content.entry(content).or_default().push(*w);
            targets.entry(content).or_insert_with(|| {
                styles
                    .iter()
                    .copied()
                    .filter(|&s| clips.get(&(content, s)).copied().unwrap_or(0) >= min_target_clips)
                    .collect()
            });
        }
        let inputs = test
            .iter()
            .copied()
            .filter(|w| {
                let (content, style) = label_of(w);
                targets[&content].iter().any(|&s| s != style)
            })
            .collect();
        Self { loaded, classifiers, ds, shared, planted, rotations_only: None, inputs, targets, test_by_content }
    }

    /// Scores the restyled clips a second time with `classifiers` (rotations only).
    pub fn with_rotations_only(self, classifiers: Option<&'a Classifiers>) -> Self {
        Self { rotations_only: classifiers, ..self }
    }

    /// Whether any pair can be drawn.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    fn label_of(&self, w: Window) -> (usize, usize) {
        let c = &self.ds.clips[w.clip as usize];
        (c.content, c.style)
    }

    fn motion_of(&self, w: Window) -> Motion {
        decode_rows(self.ds.window_frames(w), &self.loaded.rig, self.ds.settings.fps)
    }

    /// Draws `settings.pairs` (window, target) pairs from `rng` and restyles them; `reference_rng`
    /// draws the other clips of the same content; `seed` the transfers' noise.
    pub fn run(
        &self,
        settings: &TransferSettings,
        rng: &mut SplitMix64,
        reference_rng: &mut SplitMix64,
        seed: u64,
    ) -> Result<TransferScores> {
        let (loaded, shared, ds) = (self.loaded, self.shared, self.ds);
        let rig = &loaded.rig;
        let th = loaded.info.prepare.encode.contacts;
        let mut scores = TransferScores::default();
        let (mut pairs, mut outs, mut distances, mut restyled_feet) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for k in 0..settings.pairs {
            let w = self.inputs[rng.below(self.inputs.len())];
            let (content, style) = self.label_of(w);
            let others: Vec<usize> = self.targets[&content].iter().copied().filter(|&s| s != style).collect();
            let target = others[rng.below(others.len())];
            let motion = self.motion_of(w);
            let input = Input {
                motion: motion.clone(),
                rows: ds.window_frames(w).to_vec(),
                frames: ds.settings.window,
                start: Start::default(),
            };
            let model_labels = shared.to_model((content, target));
            let req = TransferRequest {
                content: if settings.content_known { model_labels.0 } else { loaded.config.network.n_contents },
                style_weights: one_hot_style(model_labels.1, loaded.config.network.n_styles),
                strength: settings.strength,
                method: settings.method,
                source: (settings.method == TransferMethod::Inversion).then(|| {
                    let own = shared.to_model((content, style));
                    (own.0, one_hot_style(own.1, loaded.config.network.n_styles))
                }),
                root: settings.root,
                path_guidance: settings.path_guidance,
                settings: settings.sampler,
                overlap: default_overlap(ds.settings.window),
                // One window: both stitchings are the same sampler.
                stitching: Stitching::Joint,
                // A stream family of its own, apart from the generation noise of the repeat.
                seed: (seed ^ 0x7472_616E_7366_6572).wrapping_add(k as u64),
            };
            let clip = transfer(loaded, &input, &req)?;
            let restyled = clip.decode(loaded);
            distances.push(root_path_distance(&restyled, &motion, rig.keys.pelvis) / rig.units_per_metre);
            scores.kept.push(kept_between(&motion, &restyled, rig, th));
            let others: Vec<Window> =
                self.test_by_content[&content].iter().copied().filter(|o| o.clip != w.clip).collect();
            if !others.is_empty() {
                let other = self.motion_of(others[reference_rng.below(others.len())]);
                scores.reference.push(kept_between(&motion, &other, rig, th));
            }
            let contacts = clip.contacts(&ds.frame_layout);
            let (post, ..) =
                postprocess_no_worse(&restyled, &rig.keys, &contacts, &settings.post, rig.units_per_metre, th);
            restyled_feet.push((restyled, post, contacts));
            outs.push(clip);
            pairs.push((w, content, style, target));
        }
        let out = self.classifiers.classify(&outs.iter().map(|c| c.rows.as_slice()).collect::<Vec<_>>());
        let targets: Vec<usize> = pairs.iter().map(|p| shared.to_classifiers((p.1, p.3)).1).collect();
        let contents: Vec<usize> = pairs.iter().map(|p| shared.to_classifiers((p.1, p.2)).0).collect();
        let sources: Vec<usize> = pairs.iter().map(|p| shared.to_classifiers((p.1, p.2)).1).collect();
        scores.style_accuracy = accuracy(&out.style, &targets);
        scores.content_accuracy = accuracy(&out.content, &contents);
        scores.root_distance = distances.iter().sum::<f64>() / distances.len().max(1) as f64;
        let inputs = self.classifiers.classify(&pairs.iter().map(|p| ds.window_frames(p.0)).collect::<Vec<_>>());
        scores.input_style_accuracy = accuracy(&inputs.style, &sources);
        scores.input_content_accuracy = accuracy(&inputs.content, &contents);
        if let Some(rot) = self.rotations_only {
            let out = rot.classify(&outs.iter().map(|c| c.rows.as_slice()).collect::<Vec<_>>());
            let inputs = rot.classify(&pairs.iter().map(|p| ds.window_frames(p.0)).collect::<Vec<_>>());
            scores.rotations_only = Some(RotationsOnly {
                style_accuracy: accuracy(&out.style, &targets),
                content_accuracy: accuracy(&out.content, &contents),
                input_style_accuracy: accuracy(&inputs.style, &sources),
                input_content_accuracy: accuracy(&inputs.content, &contents),
            });
        }
        scores.feet = FootFigures::of(restyled_feet.iter().map(|(m, _, c)| (m, c.as_slice())), rig, &self.planted);
        scores.post_feet = FootFigures::of(restyled_feet.iter().map(|(_, m, c)| (m, c.as_slice())), rig, &self.planted);
        scores.hits = pairs
            .iter()
            .enumerate()
            .map(|(i, p)| (p.3, out.style[i] == targets[i], out.content[i] == contents[i]))
            .collect();
        scores.input_subsets = pairs.iter().map(|p| group_of(&ds.source, &ds.clips[p.0.clip as usize].path)).collect();
        Ok(scores)
    }
}
