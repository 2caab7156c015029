//! The evaluation protocol (docs/design.md §7, docs/evaluation.md): R repeats, each drawing N real test
//! windows whose labels condition N generated clips, and scoring both sets with the same frozen
//! classifiers and motion metrics; then style transfer of real test windows to other styles.

use std::time::Instant;

use crate::error::{EvalError, Result};
use stylemotion_data::representation::FrameLayout;
use stylemotion_data::{PreparedDataset, Window};
use stylemotion_generate::{Clip, Loaded, SamplerSettings};
use stylemotion_model::SplitMix64;
use stylemotion_motion::postprocess::{postprocess_no_worse, smooth, Kept, PostProcess};
use stylemotion_motion::Motion;

use crate::dynamics_gap::{by_content, DynamicsGap, LabelledRows};
use crate::dynamics_table::{DynamicsSet, DynamicsTable};
use crate::feet::{decode_rows, row_contacts, training_planted_heights, FootFigures, FootRepeats};
use crate::fid::{frechet_distance, Gaussian};
use crate::figure::PerStyle;
use crate::kept::KeptRepeats;
use crate::metrics::{
    accuracy, diversity, dynamics_features, motion_jitter, motion_metrics, multimodality, MeanCi, DIVERSITY_PAIRS,
    MULTIMODALITY_PAIRS,
};
use crate::report::{
    KeptShares, PostProcessedMetrics, Report, RotationsOnlyMetrics, SetMetrics, TransferGroup, TransferMetrics,
};
use crate::sampling::sample_labelled;
use crate::settings::EvalSettings;
use crate::store::{Classifiers, Outputs};
use crate::transfer_set::{TransferData, TransferSettings};
use crate::vocab::SharedLabels;

/// The labels classifiers, model and dataset share (matched by name); refuses them when they
/// share no label, or differ in representation.
pub fn check_compatible(loaded: &Loaded, classifiers: &Classifiers, ds: &PreparedDataset) -> Result<SharedLabels> {
    let m = &classifiers.meta;
    let (model, cls) = (loaded.path.display(), "the classifiers");
    if ds.frame_layout != m.frame_layout {
        return Err(EvalError::Mismatch(format!(
            "{}: the dataset's skeleton differs from the one {cls} were trained on",
            ds.source.display()
        )));
    }
    let shared = SharedLabels::new(
        (&ds.contents, &ds.styles),
        (&loaded.info.contents, &loaded.info.styles),
        (&m.contents, &m.styles),
    )?;
    if loaded.config.network.n_rot != m.frame_layout.rotations {
        return Err(EvalError::Mismatch(format!(
            "{model}: {} rotation channels, {cls} expect {}",
            loaded.config.network.n_rot, m.frame_layout.rotations
        )));
    }
    if loaded.config.network.window != ds.settings.window {
        return Err(EvalError::Mismatch(format!(
            "{model}: {}-frame windows, the dataset has {}",
            loaded.config.network.window, ds.settings.window
        )));
    }
    Ok(shared)
}

/// `n` distinct indices below `len` when `n ≤ len`, else `n` drawn with replacement.
fn draw(len: usize, n: usize, rng: &mut SplitMix64) -> Vec<usize> {
    if n <= len {
        let mut all: Vec<usize> = (0..len).collect();
        for i in 0..n {
            all.swap(i, i + rng.below(len - i));
        }
        all.truncate(n);
        all
    } else {
        (0..n).map(|_| rng.below(len)).collect()
    }
}

/// Mean foot-skating ratio and jitter over clips.
fn motion_means(motions: &[Motion], loaded: &Loaded) -> (f64, f64) {
    let th = loaded.info.prepare.encode.contacts;
    let (mut s, mut j) = (0.0, 0.0);
    for m in motions {
        let (a, b) = motion_metrics(m, &loaded.rig, th);
        s += a;
        j += b;
    }
    let n = motions.len().max(1) as f64;
    (s / n, j / n)
}

/// Mean foot-skating ratio and jitter of clips after post-processing by `settings` (kept where it
/// does not raise skating, as `sample` writes them), the post-processed clips themselves, and how
/// which clean-up each clip kept.
fn post_processed_means(
    clips: &[Clip],
    motions: &[Motion],
    loaded: &Loaded,
    settings: &PostProcess,
) -> ((f64, f64), Vec<Motion>, Vec<Kept>) {
    let th = loaded.info.prepare.encode.contacts;
    let layout = FrameLayout { rotations: loaded.config.network.n_rot };
    let (mut s, mut j) = (0.0, 0.0);
    let mut posts = Vec::with_capacity(clips.len());
    let mut kept = Vec::with_capacity(clips.len());
    for (clip, raw) in clips.iter().zip(motions) {
        let rig = &loaded.rig;
        let contacts = clip.contacts(&layout);
        // Its skating ratio is measured on the raw clip's floor levels, so the edit does not move
        // the yardstick.
        let (post, outcome, _, skating) =
            postprocess_no_worse(raw, &rig.keys, &contacts, settings, rig.units_per_metre, th);
        kept.push(outcome);
        s += skating;
        j += motion_jitter(&post, rig);
        posts.push(post);
    }
    let n = motions.len().max(1) as f64;
    ((s / n, j / n), posts, kept)
}

/// The dynamics features of `motions`, row-major `motions × 3·joints`, each clip first smoothed
/// by a Gaussian of `sigma` frames where `sigma` > 0 (`EvalSettings::dynamics_sigma`).
fn dynamics_rows(motions: &[Motion], loaded: &Loaded, sigma: f64) -> Vec<f32> {
    motions
        .iter()
        .flat_map(|m| {
            if sigma > 0.0 {
                dynamics_features(&smooth(m, sigma), &loaded.rig)
            } else {
                dynamics_features(m, &loaded.rig)
            }
        })
        .collect()
}

/// The Gaussian of the dynamics features of `motions` (smoothed as [`dynamics_rows`]).
fn dynamics_gaussian(motions: &[Motion], loaded: &Loaded, sigma: f64) -> Gaussian {
    Gaussian::of(&dynamics_rows(motions, loaded, sigma), 3 * loaded.rig.skeleton.len())
}

/// The real test windows' dynamics, which every generated set's is compared with.
struct RealDynamics<'a> {
    gaussian: Gaussian,
    rows: Vec<f32>,
    contents: Vec<usize>,
    joints: Vec<String>,
    /// The pelvis's and the four foot joints' indices.
    keys: (usize, [usize; 4]),
    content_names: &'a [String],
}

impl RealDynamics<'_> {
    /// The pooled gap of generated `rows` (with their contents), whole and per content; with
    /// `floor` (the matched floor's rows, row for row, over `repeats` repeats), what each content
    /// costs ([`DynamicsGap::with_floor_windows`]).
    fn gap(&self, rows: &[f32], contents: &[usize], floor: Option<(&[f32], usize)>) -> Option<DynamicsGap> {
        let d = self.gaussian.d;
        (rows.len() >= 2 * d).then(|| {
            let real = LabelledRows { rows: &self.rows, contents: &self.contents };
            let generated = LabelledRows { rows, contents };
            let per_content = by_content(&generated, &real, &self.joints, self.keys, self.content_names);
            let gap = DynamicsGap::of(&Gaussian::of(rows, d), &self.gaussian, &self.joints).with_contents(per_content);
            match floor.filter(|(f, _)| f.len() == rows.len()) {
                Some((floor, repeats)) => gap.with_floor_windows(&generated, floor, &self.gaussian, repeats, |name| {
                    self.content_names.iter().position(|c| c == name)
                }),
                None => gap,
            }
        })
    }
}

/// The per-repeat figures of one set.
#[derive(Default)]
struct RepeatFigures {
    fid_test: Vec<f64>,
    fid_train: Vec<f64>,
    content_accuracy: Vec<f64>,
    style_accuracy: Vec<f64>,
    diversity: Vec<f64>,
    multimodality: Vec<f64>,
    foot_skating: Vec<f64>,
    jitter: Vec<f64>,
    post_skating: Vec<f64>,
    post_jitter: Vec<f64>,
    fid_floor_matched: Vec<f64>,
    fid_dynamics: Vec<f64>,
    fid_dynamics_matched: Vec<f64>,
    post_fid_dynamics: Vec<f64>,
    /// Every repeat's dynamics features, pooled for [`DynamicsGap`] (raw and post-processed);
    /// for the real set, those of the label-matched floor's training windows.
    dynamics_rows: Vec<f32>,
    post_dynamics_rows: Vec<f32>,
    /// The content of each of those rows (the same for both).
    dynamics_contents: Vec<usize>,
    /// Which clean-up each post-processed clip kept, all repeats.
    post_kept: Vec<Kept>,
    feet: FootRepeats,
    post_feet: FootRepeats,
}

impl RepeatFigures {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        out: &Outputs,
        labels: &[(usize, usize)],
        n_styles: usize,
        fids: (f64, f64),
        motions: (f64, f64),
        rng: &mut SplitMix64,
    ) {
        let contents: Vec<usize> = labels.iter().map(|l| l.0).collect();
        let styles: Vec<usize> = labels.iter().map(|l| l.1).collect();
        let pairs: Vec<usize> = labels.iter().map(|l| l.0 * n_styles + l.1).collect();
        self.fid_test.push(fids.0);
        self.fid_train.push(fids.1);
        self.content_accuracy.push(accuracy(&out.content, &contents));
        self.style_accuracy.push(accuracy(&out.style, &styles));
        self.diversity.push(diversity(&out.content_features, out.d, DIVERSITY_PAIRS, rng));
        self.multimodality.push(multimodality(&out.content_features, out.d, &pairs, MULTIMODALITY_PAIRS, rng));
        self.foot_skating.push(motions.0);
        self.jitter.push(motions.1);
    }

    /// The figures as means ± CI; `dynamics` (the real test windows') takes the pooled dynamics
    /// features apart, and `floor` (the matched floor's rows of the same labels) says what each
    /// content costs a generated set.
    fn finish(self, dynamics: &RealDynamics, floor: Option<&[f32]>) -> SetMetrics {
        let contents = self.dynamics_contents;
        let repeats = self.fid_test.len();
        let gap = |rows: &[f32]| dynamics.gap(rows, &contents, floor.map(|f| (f, repeats)));
        SetMetrics {
            fid_test: MeanCi::of(self.fid_test),
            fid_train: MeanCi::of(self.fid_train),
            content_accuracy: MeanCi::of(self.content_accuracy),
            style_accuracy: MeanCi::of(self.style_accuracy),
            diversity: MeanCi::of(self.diversity),
            multimodality: MeanCi::of(self.multimodality),
            foot_skating: MeanCi::of(self.foot_skating),
            jitter: MeanCi::of(self.jitter),
            fid_floor_label_matched: (!self.fid_floor_matched.is_empty()).then(|| MeanCi::of(self.fid_floor_matched)),
            fid_dynamics: (!self.fid_dynamics.is_empty()).then(|| MeanCi::of(self.fid_dynamics)),
            dynamics_gap: gap(&self.dynamics_rows),
            feet: (!self.feet.is_empty()).then(|| self.feet.finish()),
            fid_dynamics_label_matched: (!self.fid_dynamics_matched.is_empty())
                .then(|| MeanCi::of(self.fid_dynamics_matched)),
            post_processed: (!self.post_skating.is_empty()).then(|| PostProcessedMetrics {
                foot_skating: MeanCi::of(self.post_skating),
                jitter: MeanCi::of(self.post_jitter),
                fid_dynamics: (!self.post_fid_dynamics.is_empty()).then(|| MeanCi::of(self.post_fid_dynamics)),
                dynamics_gap: gap(&self.post_dynamics_rows),
                feet: (!self.post_feet.is_empty()).then(|| self.post_feet.finish()),
                kept: Some(KeptShares::of(&self.post_kept)),
            }),
        }
    }
}

/// Transfer hits (pairs, style reached, content kept) per label, as rates.
fn per_label(hits: &std::collections::BTreeMap<String, (usize, usize, usize)>) -> Vec<TransferGroup> {
    hits.iter()
        .map(|(label, &(pairs, style, content))| TransferGroup {
            label: label.clone(),
            pairs,
            style_accuracy: style as f64 / pairs as f64,
            content_accuracy: content as f64 / pairs as f64,
        })
        .collect()
}

/// Per-style hit counts of the style classifier, summed over repeats.
struct StyleHits {
    hits: Vec<usize>,
    total: Vec<usize>,
}

impl StyleHits {
    fn new(n: usize) -> Self {
        Self { hits: vec![0; n], total: vec![0; n] }
    }
    fn add(&mut self, predicted: &[usize], labels: &[(usize, usize)]) {
        for (&p, &(_, s)) in predicted.iter().zip(labels) {
            self.total[s] += 1;
            self.hits[s] += usize::from(p == s);
        }
    }
    fn rate(&self, s: usize) -> Option<f64> {
        (self.total[s] > 0).then(|| self.hits[s] as f64 / self.total[s] as f64)
    }
}

/// Runs the whole protocol; `log` receives progress lines.
/// `rotations_only`: classifiers that see rotations only (`train-classifiers --rotations-only`),
/// trained on the same labels, to score the restyled clips a second time.
pub fn evaluate(
    loaded: &Loaded,
    classifiers: &Classifiers,
    rotations_only: Option<&Classifiers>,
    ds: &PreparedDataset,
    settings: &EvalSettings,
    log: &mut dyn FnMut(&str),
) -> Result<Report> {
    let shared = check_compatible(loaded, classifiers, ds)?;
    if let Some(rot) = rotations_only {
        if rot.meta.contents != classifiers.meta.contents || rot.meta.styles != classifiers.meta.styles {
            return Err(EvalError::Mismatch(format!(
                "{}: the rotations-only classifiers have other labels than {}",
                rot.origin, classifiers.origin
            )));
        }
        if rot.meta.frame_layout != classifiers.meta.frame_layout {
            return Err(EvalError::Mismatch(format!(
                "{}: the rotations-only classifiers read another skeleton",
                rot.origin
            )));
        }
    }
    if !shared.left_out().is_empty() {
        log(&format!("scoring the labels all three share; left out: {}", shared.left_out().join(", ")));
    }
    if settings.n < 2 || settings.repeats == 0 {
        return Err(EvalError::Request(
            "an evaluation needs at least 2 samples per repeat and at least 1 repeat".into(),
        ));
    }
    let clock = Instant::now();
    let label_of = |w: Window| {
        let c = &ds.clips[w.clip as usize];
        (c.content, c.style)
    };
    let kept = |ws: Vec<Window>| -> Vec<Window> { ws.into_iter().filter(|w| shared.keeps(label_of(*w))).collect() };
    let (train, test) = (kept(ds.train_windows()), kept(ds.test_windows()));
    if train.len() < 2 || test.len() < 2 {
        return Err(EvalError::Dataset {
            path: ds.source.clone(),
            message: "FID needs at least two training and two test windows".into(),
        });
    }
    let classify = |ws: &[Window]| {
        let rows: Vec<&[f32]> = ws.iter().map(|w| ds.window_frames(*w)).collect();
        classifiers.classify(&rows)
    };
    let (train_out, test_out) = (classify(&train), classify(&test));
    let d = train_out.d;
    let (train_g, test_g) = (Gaussian::of(&train_out.content_features, d), Gaussian::of(&test_out.content_features, d));
    let rig = &loaded.rig;
    let fps = ds.settings.fps;
    let window_motion = |w: Window| decode_rows(ds.window_frames(w), rig, fps);
    let sigma = settings.dynamics_sigma;
    let test_rows = dynamics_rows(&test.iter().map(|w| window_motion(*w)).collect::<Vec<_>>(), loaded, sigma);
    let test_labels: Vec<(usize, usize)> = test.iter().map(|w| label_of(*w)).collect();
    let real_dynamics = RealDynamics {
        gaussian: Gaussian::of(&test_rows, 3 * rig.skeleton.len()),
        rows: test_rows,
        contents: test_labels.iter().map(|l| l.0).collect(),
        joints: rig.skeleton.joints.iter().map(|j| j.name.clone()).collect(),
        keys: (rig.keys.pelvis, rig.keys.feet),
        content_names: &ds.contents,
    };
    let test_dynamics = &real_dynamics.gaussian;
    let mut table = DynamicsTable::new(&real_dynamics.joints);
    table.push(DynamicsSet::Test, 0, &test_labels, &real_dynamics.rows);
    let planted = training_planted_heights(ds, rig)?;
    let layout = ds.frame_layout;
    let mut train_by_label: std::collections::HashMap<(usize, usize), Vec<Window>> = Default::default();
    for w in &train {
        train_by_label.entry(label_of(*w)).or_default().push(*w);
    }
    let n_styles = classifiers.meta.styles.len();
    let for_classifiers = |labels: &[(usize, usize)]| -> Vec<(usize, usize)> {
        labels.iter().map(|l| shared.to_classifiers(*l)).collect()
    };
    let shared_styles = shared.styles();
    let (mut gen, mut real) = (RepeatFigures::default(), RepeatFigures::default());
    let (mut gen_hits, mut real_hits) = (StyleHits::new(n_styles), StyleHits::new(n_styles));
    let mut transfer_sets = (Vec::new(), Vec::new(), Vec::new());
    let (mut kept, mut kept_reference) = (KeptRepeats::default(), KeptRepeats::default());
    let (mut transfer_feet, mut transfer_post_feet) = (FootRepeats::default(), FootRepeats::default());
    let mut target_hits: std::collections::BTreeMap<String, (usize, usize, usize)> = Default::default();
    let mut rotations_sets = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut subset_hits: std::collections::BTreeMap<String, (usize, usize, usize)> = Default::default();
    let transfer_settings = TransferSettings {
        pairs: settings.transfer_pairs,
        strength: settings.strength,
        method: settings.transfer_method,
        content_known: settings.transfer_content,
        root: settings.root,
        path_guidance: settings.path_guidance,
        sampler: SamplerSettings { style_guidance: settings.transfer_style_guidance, ..settings.sampler },
        min_target_clips: settings.min_target_clips,
        post: settings.post,
    };
    let transfer_data = (settings.transfer_pairs > 0 && shared_styles.len() > 1)
        .then(|| TransferData::new(loaded, classifiers, ds, &shared, &test, planted, settings.min_target_clips))
        .filter(|d| !d.is_empty())
        .map(|d| d.with_rotations_only(rotations_only));
    let mut input_sets = (Vec::new(), Vec::new());
    let (mut sampling_s, mut transfer_s) = (0.0, 0.0);
    for r in 0..settings.repeats {
        let mut rng = SplitMix64::new(settings.seed.wrapping_mul(1_000_003).wrapping_add(r as u64));
        let picked: Vec<Window> = draw(test.len(), settings.n, &mut rng).into_iter().map(|i| test[i]).collect();
        let labels: Vec<(usize, usize)> = picked.iter().map(|w| label_of(*w)).collect();
        let scored = for_classifiers(&labels);
        let model_labels: Vec<(usize, usize)> = labels.iter().map(|l| shared.to_model(*l)).collect();

        // Real: the drawn test windows, against all training windows; the floor of FID_test is
        // N drawn training windows against all test windows.
        let real_out = classify(&picked);
        let floor_windows: Vec<Window> =
            draw(train.len(), settings.n, &mut rng).into_iter().map(|i| train[i]).collect();
        let floor = classify(&floor_windows);
        // The same floor with the repeat's test label mix: for each drawn test window, a random
        // training window of the same (content, style), or any training window when the training
        // split has none of that pair.
        // Its own generator, so that adding it left every other draw of the protocol unchanged.
        let mut matched_rng =
            SplitMix64::new(settings.seed.wrapping_mul(1_000_033).wrapping_add(0x6d61_7463 + r as u64));
        let matched_windows: Vec<Window> = labels
            .iter()
            .map(|l| match train_by_label.get(l) {
                Some(ws) => ws[matched_rng.below(ws.len())],
                None => train[matched_rng.below(train.len())],
            })
            .collect();
        let matched = classify(&matched_windows);
        real.fid_floor_matched.push(frechet_distance(&Gaussian::of(&matched.content_features, d), &test_g));
        let motions_of = |ws: &[Window]| ws.iter().map(|w| window_motion(*w)).collect::<Vec<_>>();
        real.fid_dynamics
            .push(frechet_distance(&dynamics_gaussian(&motions_of(&floor_windows), loaded, sigma), test_dynamics));
        let matched_rows = dynamics_rows(&motions_of(&matched_windows), loaded, sigma);
        real.fid_dynamics_matched.push(frechet_distance(&Gaussian::of(&matched_rows, test_dynamics.d), test_dynamics));
        // Pooled over repeats, the matched floor taken apart as the generated set is: where a
        // content's shift is the floor's, no model trained on these windows could close it.
        table.push(DynamicsSet::Floor, r, &labels, &matched_rows);
        real.dynamics_rows.extend(matched_rows);
        real.dynamics_contents.extend(labels.iter().map(|l| l.0));
        let real_fids = (
            frechet_distance(&Gaussian::of(&floor.content_features, d), &test_g),
            frechet_distance(&Gaussian::of(&real_out.content_features, d), &train_g),
        );
        let real_motions: Vec<Motion> = picked.iter().map(|w| window_motion(*w)).collect();
        real.push(&real_out, &scored, n_styles, real_fids, motion_means(&real_motions, loaded), &mut rng);
        let real_contacts: Vec<Vec<[f64; 4]>> =
            picked.iter().map(|w| row_contacts(ds.window_frames(*w), &layout)).collect();
        real.feet.push(FootFigures::of(
            real_motions.iter().zip(real_contacts.iter().map(Vec::as_slice)),
            rig,
            &planted,
        ));
        real_hits.add(&real_out.style, &scored);

        // Generated with the same labels.
        let t = Instant::now();
        let seed = settings.seed.wrapping_mul(7919).wrapping_add(1000 * r as u64);
        let clips = sample_labelled(loaded, &model_labels, &settings.sampler, seed, settings.batch)?;
        sampling_s += t.elapsed().as_secs_f64();
        let gen_out = classifiers.classify(&clips.iter().map(|c| c.rows.as_slice()).collect::<Vec<_>>());
        let g = Gaussian::of(&gen_out.content_features, d);
        let gen_fids = (frechet_distance(&g, &test_g), frechet_distance(&g, &train_g));
        let motions: Vec<Motion> = clips.iter().map(|c| c.decode(loaded)).collect();
        gen.push(&gen_out, &scored, n_styles, gen_fids, motion_means(&motions, loaded), &mut rng);
        let rows = dynamics_rows(&motions, loaded, sigma);
        gen.fid_dynamics.push(frechet_distance(&Gaussian::of(&rows, test_dynamics.d), test_dynamics));
        table.push(DynamicsSet::Generated, r, &labels, &rows);
        gen.dynamics_rows.extend(rows);
        gen.dynamics_contents.extend(labels.iter().map(|l| l.0));
        let ((skating, jitter), posts, outcomes) = post_processed_means(&clips, &motions, loaded, &settings.post);
        let predicted: Vec<Vec<[f64; 4]>> = clips.iter().map(|c| c.contacts(&layout)).collect();
        gen.feet.push(FootFigures::of(motions.iter().zip(predicted.iter().map(Vec::as_slice)), rig, &planted));
        gen.post_feet.push(FootFigures::of(posts.iter().zip(predicted.iter().map(Vec::as_slice)), rig, &planted));
        let rows = dynamics_rows(&posts, loaded, sigma);
        gen.post_fid_dynamics.push(frechet_distance(&Gaussian::of(&rows, test_dynamics.d), test_dynamics));
        table.push(DynamicsSet::PostProcessed, r, &labels, &rows);
        gen.post_dynamics_rows.extend(rows);
        gen.post_skating.push(skating);
        gen.post_jitter.push(jitter);
        gen.post_kept.extend(outcomes);
        gen_hits.add(&gen_out.style, &scored);
        log(&format!(
            "repeat {}/{}: FID test {:.3} (real floor {:.3}), content acc {:.3}, style acc {:.3}",
            r + 1,
            settings.repeats,
            gen_fids.0,
            real_fids.0,
            gen.content_accuracy[r],
            gen.style_accuracy[r]
        ));

        // Style transfer: random test windows to another style.
        if let Some(data) = &transfer_data {
            let t = Instant::now();
            // The "any clip of the same content" end of the scale; its own generator, so that the
            // pairs drawn are those of reports made before it was added.
            let mut reference_rng =
                SplitMix64::new(settings.seed.wrapping_mul(1_000_037).wrapping_add(0x616e_7963 + r as u64));
            let scores = data.run(&transfer_settings, &mut rng, &mut reference_rng, seed)?;
            transfer_sets.0.push(scores.style_accuracy);
            transfer_sets.1.push(scores.content_accuracy);
            transfer_sets.2.push(scores.root_distance);
            input_sets.0.push(scores.input_style_accuracy);
            input_sets.1.push(scores.input_content_accuracy);
            kept.start_repeat();
            scores.kept.iter().for_each(|k| kept.push(*k));
            kept_reference.start_repeat();
            scores.reference.iter().for_each(|k| kept_reference.push(*k));
            transfer_feet.push(scores.feet);
            transfer_post_feet.push(scores.post_feet);
            if let Some(r) = scores.rotations_only {
                rotations_sets.0.push(r.style_accuracy);
                rotations_sets.1.push(r.content_accuracy);
                rotations_sets.2.push(r.input_style_accuracy);
                rotations_sets.3.push(r.input_content_accuracy);
            }
            for ((target, style_hit, content_hit), subset) in scores.hits.into_iter().zip(scores.input_subsets) {
                for row in [target_hits.entry(ds.styles[target].clone()), subset_hits.entry(subset)] {
                    let row = row.or_insert((0, 0, 0));
                    *row = (row.0 + 1, row.1 + usize::from(style_hit), row.2 + usize::from(content_hit));
                }
            }
            transfer_s += t.elapsed().as_secs_f64();
        }
    }
    let per_style = (0..n_styles)
        .map(|s| PerStyle {
            style: classifiers.meta.styles[s].clone(),
            samples: gen_hits.total[s],
            generated: gen_hits.rate(s),
            real: real_hits.rate(s),
        })
        .collect();
    let transfer = transfer_data.as_ref().map(|_| TransferMetrics {
        pairs_per_repeat: settings.transfer_pairs,
        strength: settings.strength,
        content_conditioned: settings.transfer_content,
        root_path: settings.root.name().into(),
        method: settings.transfer_method.name().into(),
        guidance: settings.sampler.guidance,
        style_guidance: settings.transfer_style_guidance,
        style_accuracy: MeanCi::of(transfer_sets.0),
        content_accuracy: MeanCi::of(transfer_sets.1),
        root_distance_m: MeanCi::of(transfer_sets.2),
        input_style_accuracy: MeanCi::of(input_sets.0),
        input_content_accuracy: MeanCi::of(input_sets.1),
        kept: Some(kept.finish()),
        same_content_reference: Some(kept_reference.finish()),
        feet: Some(transfer_feet.finish()),
        post_processed_feet: Some(transfer_post_feet.finish()),
        min_target_clips: settings.min_target_clips,
        per_target: per_label(&target_hits),
        per_input_subset: per_label(&subset_hits),
        rotations_only: (!rotations_sets.0.is_empty()).then(|| RotationsOnlyMetrics {
            classifiers: rotations_only.map(|c| c.origin.clone()).unwrap_or_default(),
            style_accuracy: MeanCi::of(rotations_sets.0.clone()),
            content_accuracy: MeanCi::of(rotations_sets.1.clone()),
            input_style_accuracy: MeanCi::of(rotations_sets.2.clone()),
            input_content_accuracy: MeanCi::of(rotations_sets.3.clone()),
        }),
    });
    let mut report = Report::new(
        loaded,
        classifiers,
        ds,
        settings,
        gen.finish(&real_dynamics, Some(&real.dynamics_rows)),
        real.finish(&real_dynamics, None),
        transfer,
        per_style,
        (sampling_s, transfer_s, clock.elapsed().as_secs_f64()),
    );
    report.labels_left_out = shared.left_out();
    report.dynamics_table = table;
    Ok(report)
}
