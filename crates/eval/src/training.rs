//! Training the content and style classifiers on a prepared dataset's real training windows
//! (Adam, cross-entropy, shuffled mini-batches), then scoring them on its test windows.

use std::time::Instant;

use crate::error::{EvalError, Result};
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use burn::tensor::activation::log_softmax;
use stylemotion_data::{PreparedDataset, Window};
use stylemotion_model::SplitMix64;

use crate::classifier::{Classifier, ClassifierConfig};
use crate::input::channels;
use crate::metrics::{accuracy, confusion, per_class_accuracy};
use crate::store::{to_bytes, ClassifierReport, ClassifierTraining, Classifiers, Meta, FORMAT, FORMAT_VERSION};

/// Which label a classifier learns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Content,
    Style,
}

/// Mean cross-entropy of `logits [B, K]` against class indices.
fn cross_entropy(logits: Tensor<2>, labels: &[usize]) -> Tensor<1> {
    let [b, k] = logits.dims();
    let mut one_hot = vec![0.0f32; b * k];
    for (i, &l) in labels.iter().enumerate() {
        one_hot[i * k + l] = 1.0;
    }
    let one_hot = Tensor::<2>::from_data(TensorData::new(one_hot, [b, k]), &logits.device());
    (log_softmax(logits, 1) * one_hot).sum().neg() / b as f32
}

/// The classifier input of a batch of windows, `[B, rotations + root, T]` (the root channels at
/// their mean, 0, for rotations-only classifiers).
fn inputs(
    ds: &PreparedDataset,
    windows: &[Window],
    rotations_only: bool,
    device: &Device,
) -> (Tensor<3>, Vec<usize>, Vec<usize>) {
    let b = ds.batch(windows);
    let (r, t) = (ds.frame_layout.rotations, b.frames);
    let rot = Tensor::<3>::from_data(TensorData::new(b.rotations, [b.batch, r, t]), device);
    let root = if rotations_only {
        Tensor::<3>::zeros([b.batch, 4, t], device)
    } else {
        Tensor::<3>::from_data(TensorData::new(b.root, [b.batch, 4, t]), device)
    };
    (Tensor::cat(vec![rot, root], 1), b.content, b.style)
}

/// Trains one classifier; returns its weights and per-epoch mean losses.
fn train_one(
    ds: &PreparedDataset,
    target: Target,
    config: &ClassifierConfig,
    settings: &ClassifierTraining,
    log: &mut dyn FnMut(&str),
) -> Result<(Vec<u8>, Vec<f64>)> {
    let device = Device::flex().autodiff();
    let mut net = stylemotion_model::seeded_module(&device, settings.seed, || Classifier::new(config, &device));
    let mut opt = AdamConfig::new().init();
    let train = ds.train_windows();
    let mut rng = SplitMix64::new(settings.seed ^ (target as u64 + 1).wrapping_mul(0x9E37_79B9));
    let mut epoch_losses = Vec::new();
    for epoch in 0..settings.epochs {
        let mut order: Vec<usize> = (0..train.len()).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.below(i + 1));
        }
        let (mut sum, mut batches) = (0.0, 0usize);
        for chunk in order.chunks(settings.batch) {
            let windows: Vec<Window> = chunk.iter().map(|&i| train[i]).collect();
            let (x, content, style) = inputs(ds, &windows, settings.rotations_only, &device);
            let labels = if target == Target::Content { content } else { style };
            let loss = cross_entropy(net.logits(net.features(x)), &labels);
            sum += loss.clone().into_scalar::<f32>() as f64;
            batches += 1;
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = opt.step(settings.lr, net, grads);
        }
        let mean = sum / batches.max(1) as f64;
        if !mean.is_finite() {
            return Err(EvalError::Diverged(format!(
                "the {target:?} classifier's loss is {mean} in epoch {}",
                epoch + 1
            )));
        }
        log(&format!("{target:?} classifier: epoch {}/{}, cross-entropy {mean:.4}", epoch + 1, settings.epochs));
        epoch_losses.push(mean);
    }
    Ok((to_bytes(&net.valid())?, epoch_losses))
}

fn report(
    ds: &PreparedDataset,
    classifiers: &Classifiers,
    target: Target,
    losses: Vec<f64>,
    seconds: f64,
) -> ClassifierReport {
    let score = |windows: &[Window]| {
        let rows: Vec<&[f32]> = windows.iter().map(|w| ds.window_frames(*w)).collect();
        let out = classifiers.classify(&rows);
        let truth: Vec<usize> = windows
            .iter()
            .map(|w| {
                let clip = &ds.clips[w.clip as usize];
                if target == Target::Content {
                    clip.content
                } else {
                    clip.style
                }
            })
            .collect();
        (if target == Target::Content { out.content } else { out.style }, truth)
    };
    let (labels, config) = match target {
        Target::Content => (&ds.contents, &classifiers.meta.content.config),
        Target::Style => (&ds.styles, &classifiers.meta.style.config),
    };
    let (train_pred, train_truth) = score(&ds.train_windows());
    let (pred, truth) = score(&ds.test_windows());
    ClassifierReport {
        config: config.clone(),
        labels: labels.clone(),
        train_accuracy: accuracy(&train_pred, &train_truth),
        test_accuracy: accuracy(&pred, &truth),
        test_windows: truth.len(),
        confusion: confusion(&pred, &truth, labels.len()),
        per_class_test_accuracy: per_class_accuracy(&pred, &truth, labels.len()),
        epoch_losses: losses,
        train_seconds: seconds,
    }
}

/// Trains both classifiers on `ds`'s training windows and scores them on its test windows.
pub fn train_classifiers(
    ds: &PreparedDataset,
    settings: &ClassifierTraining,
    log: &mut dyn FnMut(&str),
) -> Result<Classifiers> {
    if ds.train_windows().is_empty() {
        return Err(EvalError::Dataset {
            path: ds.source.clone(),
            message: "the dataset has no training windows".into(),
        });
    }
    if settings.epochs == 0 || settings.batch == 0 {
        return Err(EvalError::Request("epochs and batch size must be at least 1".into()));
    }
    let c = channels(&ds.frame_layout);
    let configs = [ClassifierConfig::standard(c, ds.contents.len()), ClassifierConfig::standard(c, ds.styles.len())];
    let mut trained = Vec::new();
    for (target, config) in [Target::Content, Target::Style].into_iter().zip(&configs) {
        let clock = Instant::now();
        let (bytes, losses) = train_one(ds, target, config, settings, log)?;
        trained.push((bytes, losses, clock.elapsed().as_secs_f64()));
    }
    let placeholder = |config: &ClassifierConfig, labels: &[String]| ClassifierReport {
        config: config.clone(),
        labels: labels.to_vec(),
        train_accuracy: 0.0,
        test_accuracy: 0.0,
        test_windows: 0,
        confusion: vec![],
        per_class_test_accuracy: vec![],
        epoch_losses: vec![],
        train_seconds: 0.0,
    };
    let meta = Meta {
        format: FORMAT.into(),
        version: FORMAT_VERSION,
        source: ds.source.display().to_string(),
        contents: ds.contents.clone(),
        styles: ds.styles.clone(),
        stats: ds.stats.clone(),
        frame_layout: ds.frame_layout,
        prepare: ds.settings.clone(),
        training: settings.clone(),
        train_windows: ds.train_windows().len(),
        content: placeholder(&configs[0], &ds.contents),
        style: placeholder(&configs[1], &ds.styles),
    };
    // Load the weights back through the same path `eval` uses, then score them.
    let meta_bytes = serde_json::to_vec(&meta)?;
    let mut classifiers =
        Classifiers::load_from_bytes(&meta_bytes, &trained[0].0, &trained[1].0, "<just trained>", &Device::flex())?;
    let [(_, content_losses, content_s), (_, style_losses, style_s)] =
        <[_; 2]>::try_from(trained).map_err(|_| EvalError::Request("two classifiers expected".into()))?;
    classifiers.meta.content = report(ds, &classifiers, Target::Content, content_losses, content_s);
    classifiers.meta.style = report(ds, &classifiers, Target::Style, style_losses, style_s);
    Ok(classifiers)
}
