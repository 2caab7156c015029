//! One training run: load the data, start or resume, step, log, checkpoint.
//!
//! Step `k` (0-based) draws everything from (seed, k) ([`crate::draws`]), so resuming from a
//! checkpoint at step `s` replays exactly the steps `s+1..` an uninterrupted run would take.

use std::path::Path;
use std::time::Instant;

use crate::error::{Result, RunError};
use burn::prelude::*;
use stylemotion_data::RunInfo;
use stylemotion_data::{load_or_prepare, PreparedDataset, Window};
use stylemotion_model::{backend, io, Batch, ModelConfig, RunPaths, StepLosses, Trainer};

use crate::atomic::{rename, temp_path, write_atomic};
use crate::body::body_of;
use crate::checkpoint;
use crate::draws::{dropout_rng, label_shares, noise, timesteps, window_weights, BatchPicker};
use crate::metrics::{terms, Log, Record};
use crate::options::RunOptions;
use crate::plot::plot_losses;
use crate::progress::{describe, Progress};
use crate::setup::{build_config, check_fits};

/// What a run did.
#[derive(Clone, Debug)]
pub struct Summary {
    /// Steps completed before this process started (0 for a fresh run).
    pub started_at: u64,
    pub finished_at: u64,
    pub first: Option<StepLosses>,
    pub last: Option<StepLosses>,
    /// Seconds spent stepping in this process.
    pub seconds: f64,
}

/// Trains as `opts` says and returns what happened; every failure is an error naming its cause.
pub fn train(opts: &RunOptions) -> Result<Summary> {
    if opts.checkpoint_every == 0 {
        return Err(RunError::NoCheckpointInterval);
    }
    let paths = RunPaths::new(&opts.out);
    std::fs::create_dir_all(&paths.dir)
        .map_err(RunError::io(format!("creating the run folder {}", paths.dir.display())))?;
    let (ds, _) = load_or_prepare(&opts.data, &opts.prepare, &opts.cache_dir)?;
    let info = RunInfo::of(&ds);
    let device = backend::training_device(&opts.device).map_err(RunError::model("the device"))?;
    let (mut trainer, seed) = start(opts, &paths, &ds, &info, &device)?;
    trainer.shards = opts.shards.max(1);
    write_atomic(&paths.config, trainer.config.to_toml().as_bytes())?;
    let started_at = trainer.steps;
    if let Some(d) = trainer.config.training.train.lr_decay.filter(|d| opts.steps > d.to) {
        eprintln!(
            "{}: the learning rates reach zero at step {} and stay there up to --steps {}",
            paths.dir.display(),
            d.to,
            opts.steps
        );
    }
    let mut summary = Summary { started_at, finished_at: started_at, first: None, last: None, seconds: 0.0 };
    if started_at >= opts.steps {
        eprintln!("{}: already at step {started_at} of {}; nothing to do", paths.dir.display(), opts.steps);
        return Ok(summary);
    }

    let mut log = Log::open(&paths.metrics, started_at)?;
    let windows = ds.train_windows();
    let mut picker = batch_picker(&trainer.config, &ds, &windows, seed);
    let progress = Progress::new(started_at, opts.steps, opts.progress);
    let mut last_saved = (started_at > 0).then_some(started_at);
    let clock = Instant::now();
    for k in started_at..opts.steps {
        let batch = make_batch(&trainer, &ds, &windows, &mut picker, seed, k, &device);
        let lr = trainer.config.training.train.lr * trainer.lr_scale();
        let losses = trainer.step(&batch, &mut dropout_rng(seed, k));
        let step = k + 1;
        if let Err(e) = check_finite(step, &losses, last_saved, &paths.checkpoint) {
            progress.finish();
            return Err(e);
        }
        log.append(&Record { lr: Some(lr), ..Record::new(step, &losses, clock.elapsed().as_secs_f64()) })?;
        progress.step(step, &losses);
        summary.first.get_or_insert(losses);
        summary.last = Some(losses);
        summary.finished_at = step;
        if step % opts.checkpoint_every == 0 || step == opts.steps {
            save_all(&paths, &trainer, seed, &info)?;
            last_saved = Some(step);
            let rate = (step - started_at) as f64 / clock.elapsed().as_secs_f64();
            progress.note(&format!("step {step}: {} ({rate:.2} steps/s), checkpoint saved", describe(&losses)));
        }
    }
    progress.finish();
    summary.seconds = clock.elapsed().as_secs_f64();
    Ok(summary)
}

/// A fresh trainer, or the checkpoint's when resuming, with the run's seed.
fn start(
    opts: &RunOptions,
    paths: &RunPaths,
    ds: &PreparedDataset,
    info: &RunInfo,
    device: &Device,
) -> Result<(Trainer, u64)> {
    let dir = paths.dir.display();
    if !paths.checkpoint.exists() {
        if opts.resume {
            return Err(RunError::NothingToResume(paths.dir.clone()));
        }
        let seed = opts.seed.unwrap_or(0);
        let mut trainer = Trainer::new(&build_config(opts, ds)?, device, seed);
        if let Some(from) = &opts.init_from {
            let carry = crate::warm_start::init_from(&mut trainer, from, info, device)?;
            for (what, labels) in [
                ("new contents start from the none row", &carry.new_contents),
                ("new styles start from the none row", &carry.new_styles),
                ("contents of the file this run lacks, dropped", &carry.dropped_contents),
                ("styles of the file this run lacks, dropped", &carry.dropped_styles),
            ] {
                if !labels.is_empty() {
                    eprintln!("warm start from {}: {what}: {}", from.display(), labels.join(", "));
                }
            }
            if !carry.schedule_changes.is_empty() {
                eprintln!(
                    "warm start from {}: the diffusion process changes (this run != file), the network is fine-tuned onto it: {}",
                    from.display(),
                    carry.schedule_changes.join("; ")
                );
            }
        }
        trainer.body = Some(body_of(info)?);
        return Ok((trainer, seed));
    }
    if !opts.resume {
        return Err(RunError::AlreadyHoldsRun(paths.dir.clone()));
    }
    let ckpt = checkpoint::read(&paths.checkpoint)?;
    let h = &ckpt.header;
    let changed = h.info.differences(info);
    if !changed.is_empty() {
        return Err(RunError::Mismatch(format!(
            "the dataset differs from the one {dir} was trained on:\n  {}",
            changed.join("\n  ")
        )));
    }
    if let Some(seed) = opts.seed.filter(|&s| s != h.seed) {
        return Err(RunError::SeedDiffers { dir: paths.dir.clone(), run: h.seed, asked: seed });
    }
    let expected = if opts.shapes_config() { build_config(opts, ds)? } else { h.config.clone() };
    check_fits(&expected, ds)?;
    let mut trainer =
        ckpt.restore(&expected, device).map_err(|e| RunError::Checkpoint(format!("resuming {dir}: {e}")))?;
    trainer.body = Some(body_of(info)?);
    Ok((trainer, h.seed))
}

/// The run's batch picker: every window once per epoch, or drawn by the config's style and
/// content balances, each of which (when on) it reports with the rarest and commonest labels'
/// shares of the draws before and after both.
fn batch_picker(config: &ModelConfig, ds: &PreparedDataset, windows: &[Window], seed: u64) -> BatchPicker {
    let train = &config.training.train;
    let (style_p, content_p, batch) = (train.style_balance, train.content_balance, train.batch_size);
    if style_p == 0.0 && content_p == 0.0 {
        return BatchPicker::new(seed, windows.len(), batch);
    }
    let styles: Vec<usize> = windows.iter().map(|w| ds.clips[w.clip as usize].style).collect();
    let contents: Vec<usize> = windows.iter().map(|w| ds.clips[w.clip as usize].content).collect();
    let weights = window_weights(&styles, &contents, style_p, content_p);
    if style_p > 0.0 {
        report_balance("style", style_p, &label_shares(&styles, &weights), &ds.styles);
    }
    if content_p > 0.0 {
        report_balance("content", content_p, &label_shares(&contents, &weights), &ds.contents);
    }
    BatchPicker::weighted(seed, &weights, batch)
}

/// Prints what the balanced draws do to the rarest and commonest labels of one kind.
fn report_balance(kind: &str, p: f64, shares: &[(usize, f64, f64)], names: &[String]) {
    let by_before = |a: &&(usize, f64, f64), b: &&(usize, f64, f64)| a.1.total_cmp(&b.1);
    if let (Some(rarest), Some(commonest)) = (shares.iter().min_by(by_before), shares.iter().max_by(by_before)) {
        let name = |s: usize| names.get(s).cloned().unwrap_or_else(|| s.to_string());
        eprintln!(
            "{kind} balance {p}: {} from {:.2} % of the draws to {:.2} %, {} from {:.1} % to {:.1} %",
            name(rarest.0),
            100.0 * rarest.1,
            100.0 * rarest.2,
            name(commonest.0),
            100.0 * commonest.1,
            100.0 * commonest.2
        );
    }
}

/// The batch of step `k`: its windows, t and ε, all from (seed, k).
fn make_batch(
    trainer: &Trainer,
    ds: &PreparedDataset,
    windows: &[Window],
    picker: &mut BatchPicker,
    seed: u64,
    k: u64,
    device: &Device,
) -> Batch {
    let cfg = &trainer.config;
    let chosen: Vec<Window> = picker.pick(k).into_iter().map(|i| windows[i]).collect();
    let b = ds.batch(&chosen);
    let (n, t) = (b.batch, b.frames);
    let tensor = |v: Vec<f32>, c: usize| Tensor::<3>::from_data(TensorData::new(v, [n, c, t]), device);
    let c = cfg.diffused_channels();
    Batch {
        x0: tensor(b.rotations, cfg.network.n_rot),
        root: tensor(b.root, cfg.network.n_root),
        contacts: tensor(b.contacts, cfg.network.n_contact),
        content: b.content,
        style: b.style,
        t: timesteps(seed, k, n, cfg.training.train.timestep_range(cfg.network.diffusion.steps)),
        eps: tensor(noise(seed, k, n * c * t), c),
    }
}

/// Stops the run at the first NaN or infinite term, naming the step, the term and the last good
/// checkpoint (which is left as it was).
pub fn check_finite(step: u64, losses: &StepLosses, last_saved: Option<u64>, checkpoint: &Path) -> Result<()> {
    let Some((name, value)) = terms(losses).into_iter().find(|(_, v)| !v.is_finite()) else {
        return Ok(());
    };
    let kept = match last_saved {
        Some(s) => format!("the last good checkpoint, step {s}, is kept in {}", checkpoint.display()),
        None => "no checkpoint had been written yet".into(),
    };
    Err(RunError::NotFinite(format!("step {step}: the `{name}` loss is {value}; training stopped ({kept})")))
}

/// Writes the checkpoint, then the sampler's model file, then the loss curve.
fn save_all(paths: &RunPaths, trainer: &Trainer, seed: u64, info: &RunInfo) -> Result<()> {
    checkpoint::save(&paths.checkpoint, trainer, seed, info)?;
    let extra = serde_json::json!({ "step": trainer.steps, "seed": seed, "info": info });
    let tmp = temp_path(&paths.model);
    io::save_model(&tmp, trainer.ema.module(), "ema", &trainer.config, extra)
        .map_err(RunError::model(format!("writing {}", tmp.display())))?;
    rename(&tmp, &paths.model)?;
    let records = crate::metrics::read(&paths.metrics)?;
    let png = plot_losses(&records)?;
    write_atomic(&paths.plot, &png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_losses_name_the_step_and_term() {
        let ok = StepLosses { noise: 1.0, total: 1.0, ..Default::default() };
        check_finite(3, &ok, None, Path::new("run/checkpoint.smck")).unwrap();
        let bad = StepLosses { root: f32::NAN, ..ok };
        let e = check_finite(7, &bad, Some(5), Path::new("run/checkpoint.smck")).unwrap_err().to_string();
        assert!(e.contains("step 7") && e.contains("`root` loss is NaN") && e.contains("step 5"), "{e}");
        let inf = StepLosses { total: f32::INFINITY, ..ok };
        let e = check_finite(1, &inf, None, Path::new("c")).unwrap_err().to_string();
        assert!(e.contains("`total` loss is inf") && e.contains("no checkpoint"), "{e}");
    }
}
