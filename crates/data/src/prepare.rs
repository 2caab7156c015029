//! Building a prepared dataset from a folder: every clip read, resampled, encoded and windowed,
//! in parallel; unusable clips are reported with their path and the rest still load.

use std::path::Path;

use rayon::prelude::*;
use stylemotion_motion::mirror::mirror;
use stylemotion_motion::resample::resample;
use stylemotion_motion::{read_bvh, Motion};

use crate::dataset::{PrepareSettings, PreparedClip, PreparedDataset, Window};
use crate::error::DataError;
use crate::representation::{encode, FrameLayout, Start, CONTACT_CHANNELS};
use crate::rig::Rig;
use crate::sources::{known_units_per_metre, vocabularies, ClipSource, Layout, SourceList};
use crate::split::{stratified_split, Split};
use crate::stats::NormStats;

/// A clip read from disk and resampled, before encoding.
pub struct LoadedClip {
    pub source: ClipSource,
    pub source_fps: f64,
    pub motion: Motion,
}

/// Reads one clip and resamples it to `fps`.
pub fn load_clip(source: &ClipSource, fps: f64) -> Result<LoadedClip, DataError> {
    let bvh = read_bvh(&source.path)?;
    let motion = Motion::from_bvh(&bvh);
    Ok(LoadedClip { source: source.clone(), source_fps: bvh.fps(), motion: resample(&motion, fps) })
}

/// Runs `work` on every item on rayon's pool (one thread per core), keeping the input order.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], work: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    items.par_iter().map(work).collect()
}

/// Encodes every clip of `list` into a prepared dataset.
pub fn prepare(
    dir: &Path,
    layout: Layout,
    list: &SourceList,
    settings: &PrepareSettings,
) -> Result<PreparedDataset, DataError> {
    let upm = settings.units_per_metre.or_else(|| known_units_per_metre(layout));
    let mut problems = list.problems.clone();
    struct Encoded {
        source: ClipSource,
        source_fps: f64,
        rig: Rig,
        clip: Vec<(bool, Vec<f32>, Start, usize)>,
    }
    let encoded = parallel_map(&list.clips, |src| -> Result<Encoded, DataError> {
        let loaded = load_clip(src, settings.fps)?;
        let rig = Rig::from_motion(&loaded.motion, upm).map_err(|e| e.in_clip(&src.path))?;
        let mut versions = vec![(false, loaded.motion)];
        if settings.mirror {
            let m = mirror(&versions[0].1);
            versions.push((true, m));
        }
        let mut clip = Vec::new();
        for (mirrored, m) in versions {
            let enc = encode(&m, &rig, &settings.encode).map_err(|e| e.in_clip(&src.path))?;
            clip.push((mirrored, enc.values.iter().map(|&v| v as f32).collect(), enc.start, enc.frames));
        }
        Ok(Encoded { source: src.clone(), source_fps: loaded.source_fps, rig, clip })
    });
    let mut usable = Vec::new();
    let mut reference: Option<Rig> = None;
    for e in encoded {
        match e {
            Err(e) => problems.push(e.to_string()),
            Ok(e) => {
                let reference = reference.get_or_insert_with(|| e.rig.clone());
                if !e.rig.skeleton.same_topology(&reference.skeleton) {
                    problems.push(format!(
                        "{}: its skeleton differs from the dataset's first clip (joint names or hierarchy); skipped",
                        e.source.path.display()
                    ));
                    continue;
                }
                usable.push(e);
            }
        }
    }
    let rig = reference
        .ok_or_else(|| DataError::file(dir, format!("no clip could be read ({} problems)", problems.len())))?;
    let frame_layout = FrameLayout::of(&rig);
    let sources: Vec<ClipSource> = usable.iter().map(|e| e.source.clone()).collect();
    let (contents, styles) = vocabularies(&sources);
    let index = |v: &[String], s: &str| v.iter().position(|x| x == s).expect("label is in its vocabulary");
    let keys: Vec<(String, usize, usize)> =
        sources.iter().map(|s| (s.name.clone(), index(&contents, &s.content), index(&styles, &s.style))).collect();
    let splits = stratified_split(&keys, settings.test_fraction);
    let mut clips = Vec::new();
    for ((e, split), (_, content, style)) in usable.into_iter().zip(splits).zip(&keys) {
        for (mirrored, features, start, frames) in e.clip {
            if mirrored && split == Split::Test {
                continue;
            }
            let name = if mirrored { format!("{}~mirrored", e.source.name) } else { e.source.name.clone() };
            clips.push(PreparedClip {
                name,
                path: e.source.path.clone(),
                content: *content,
                style: *style,
                split,
                mirrored,
                source_fps: e.source_fps,
                frames,
                features,
                start,
            });
        }
    }
    let mut windows = Vec::new();
    for (ci, clip) in clips.iter().enumerate() {
        if clip.frames < settings.window {
            if !clip.mirrored {
                problems.push(format!(
                    "{}: {} frames at {} fps is shorter than one {}-frame window; kept for evaluation only",
                    clip.path.display(),
                    clip.frames,
                    settings.fps,
                    settings.window
                ));
            }
            continue;
        }
        let mut s = 0;
        while s + settings.window <= clip.frames {
            windows.push(Window { clip: ci as u32, start: s as u32 });
            s += settings.stride;
        }
    }
    let width = frame_layout.width();
    let mut dataset = PreparedDataset {
        source: dir.to_path_buf(),
        layout,
        settings: settings.clone(),
        rig_bvh: rig.to_bvh_text(),
        units_per_metre: rig.units_per_metre,
        frame_layout,
        contents,
        styles,
        clips,
        windows,
        stats: NormStats { mean: vec![0.0; width], std: vec![1.0; width] },
        problems,
    };
    let train = dataset.train_windows();
    let rows = train.iter().flat_map(|w| dataset.window_frames(*w).chunks_exact(width));
    dataset.stats = NormStats::from_rows(rows, width, CONTACT_CHANNELS);
    Ok(dataset)
}
