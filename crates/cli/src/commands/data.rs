//! `stylemotion data inspect`, `data check`, `data export` and `data reference`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Result};
use stylemotion_data::check::{round_trip, RoundTrip};
use stylemotion_data::prepare::{load_clip, parallel_map};
use stylemotion_data::representation::decode;
use stylemotion_data::sources::{known_units_per_metre, SourceList};
use stylemotion_data::{
    default_cache_dir, list_clips, load_or_prepare, ClipSource, Layout, PrepareSettings, PreparedDataset, Split,
};
use stylemotion_motion::write_bvh;
use stylemotion_preview::table::Table;

fn minutes(frames: usize, fps: f64) -> String {
    format!("{:.2}", frames as f64 / fps / 60.0)
}

/// Clips, frames and minutes per content × style, the skeleton, and every problem found.
pub fn inspect(dir: &Path, cache: Option<PathBuf>, settings: &PrepareSettings, timings: bool) -> Result<()> {
    let cache_dir = cache.unwrap_or_else(default_cache_dir);
    let (ds, outcome) = load_or_prepare(dir, settings, &cache_dir).map_err(anyhow::Error::msg)?;
    print_summary(&ds)?;
    if timings {
        println!("\nTimings");
        println!("  listing clips and labels: {:.2} s", outcome.list_s);
        if outcome.hit {
            println!("  loading the cache:        {:.2} s ({})", outcome.load_s, outcome.path.display());
            // Measure a fresh preparation too, so that both figures come from one run.
            let t = Instant::now();
            let (layout, list) = list_clips(dir).map_err(anyhow::Error::msg)?;
            stylemotion_data::prepare::prepare(dir, layout, &list, settings).map_err(anyhow::Error::msg)?;
            println!("  preparing from the BVHs:  {:.2} s (not cached)", t.elapsed().as_secs_f64());
        } else {
            println!("  preparing from the BVHs:  {:.2} s (written to {})", outcome.prepare_s, outcome.path.display());
            let t = Instant::now();
            let (_, again) = load_or_prepare(dir, settings, &cache_dir).map_err(anyhow::Error::msg)?;
            if again.hit {
                println!("  loading the cache:        {:.2} s", t.elapsed().as_secs_f64());
            }
        }
    }
    Ok(())
}

fn print_summary(ds: &PreparedDataset) -> Result<()> {
    let fps = ds.settings.fps;
    let originals: Vec<_> = ds.clips.iter().filter(|c| !c.mirrored).collect();
    let total_frames: usize = originals.iter().map(|c| c.frames).sum();
    println!("{} dataset at {}", ds.layout, ds.source.display());
    println!(
        "{} clips, {} frames, {} minutes at {} fps; {} contents, {} styles",
        originals.len(),
        total_frames,
        minutes(total_frames, fps),
        fps,
        ds.contents.len(),
        ds.styles.len()
    );
    let mut rates: BTreeMap<String, usize> = BTreeMap::new();
    for c in &originals {
        *rates.entry(format!("{:.2}", c.source_fps)).or_default() += 1;
    }
    let rates: Vec<String> = rates.iter().map(|(r, n)| format!("{r} fps ({n} clips)")).collect();
    println!("Source frame rates: {} (resampled to {fps} fps)", rates.join(", "));
    let rig = ds.rig().map_err(anyhow::Error::msg)?;
    let names: Vec<&str> = rig.skeleton.joint_names();
    println!(
        "Skeleton: {} joints ({} animated, {} features per frame), {:.2} units per metre",
        names.len(),
        rig.animated.len(),
        ds.frame_layout.width(),
        ds.units_per_metre
    );
    println!("  {}", names.join(" "));
    let k = rig.keys;
    let name = |j: usize| names[j];
    println!(
        "  pelvis {}; feet {} {} {} {}; facing from {}/{} and {}/{}",
        name(k.pelvis),
        name(k.feet[0]),
        name(k.feet[1]),
        name(k.feet[2]),
        name(k.feet[3]),
        name(k.left_hip),
        name(k.right_hip),
        name(k.left_shoulder),
        name(k.right_shoulder)
    );
    let train = ds.train_windows().len();
    let test = ds.test_windows().len();
    let test_clips = originals.iter().filter(|c| c.split == Split::Test).count();
    println!(
        "Split: {} train / {} test clips; {} train / {} test windows of {} frames (stride {}){}",
        originals.len() - test_clips,
        test_clips,
        train,
        test,
        ds.settings.window,
        ds.settings.stride,
        if ds.settings.mirror { ", with mirrored training copies" } else { "" }
    );

    let mut cells: BTreeMap<(usize, usize), (usize, usize, usize)> = BTreeMap::new();
    for c in &originals {
        let e = cells.entry((c.content, c.style)).or_default();
        e.0 += 1;
        e.1 += c.frames;
        if c.split == Split::Test {
            e.2 += 1;
        }
    }
    println!("\nClips per content (rows) × style (columns)");
    let mut matrix = Table::new(std::iter::once("content".to_string()).chain(ds.styles.iter().cloned()));
    for (ci, content) in ds.contents.iter().enumerate() {
        let row =
            (0..ds.styles.len()).map(|si| cells.get(&(ci, si)).map(|e| e.0.to_string()).unwrap_or_else(|| ".".into()));
        matrix.row(std::iter::once(content.clone()).chain(row));
    }
    print!("{}", matrix.render());

    println!("\nClips, frames and minutes per content × style");
    let mut table = Table::new(["content", "style", "clips", "frames", "minutes", "test clips"]);
    for ((ci, si), (n, frames, test)) in &cells {
        table.row([
            ds.contents[*ci].clone(),
            ds.styles[*si].clone(),
            n.to_string(),
            frames.to_string(),
            minutes(*frames, fps),
            test.to_string(),
        ]);
    }
    table.row([
        "all".into(),
        "".into(),
        originals.len().to_string(),
        total_frames.to_string(),
        minutes(total_frames, fps),
        test_clips.to_string(),
    ]);
    print!("{}", table.render());

    if ds.problems.is_empty() {
        println!("\nNo problems found.");
    } else {
        println!("\n{} problems:", ds.problems.len());
        for p in &ds.problems {
            println!("  {p}");
        }
    }
    Ok(())
}

/// A single BVH file, checked like a one-clip folder.
fn single_file(path: &Path) -> (Layout, SourceList) {
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let clip = ClipSource { path: path.to_path_buf(), name, content: String::new(), style: String::new() };
    (Layout::LabelsCsv, SourceList { clips: vec![clip], ..SourceList::default() })
}

/// Writes one clip of a dataset as the model sees it: encoded, rounded to f32, decoded onto the
/// dataset's reference skeleton, as a BVH.
pub fn export(
    dir: &Path,
    clip_name: &str,
    out: &Path,
    cache: Option<PathBuf>,
    settings: &PrepareSettings,
) -> Result<()> {
    let (ds, _) =
        load_or_prepare(dir, settings, &cache.unwrap_or_else(default_cache_dir)).map_err(anyhow::Error::msg)?;
    let Some(clip) = ds.clips.iter().find(|c| c.name == clip_name) else {
        let mut close: Vec<&str> =
            ds.clips.iter().map(|c| c.name.as_str()).filter(|n| n.contains(clip_name)).take(10).collect();
        if close.is_empty() {
            close = ds.clips.iter().take(5).map(|c| c.name.as_str()).collect();
        }
        bail!("no clip named `{clip_name}` in {}; for example: {}", dir.display(), close.join(", "));
    };
    let rig = ds.rig().map_err(anyhow::Error::msg)?;
    let values: Vec<f64> = clip.features.iter().map(|v| *v as f64).collect();
    let motion = decode(&values, &rig, clip.start, ds.settings.fps);
    write_bvh(&motion.to_bvh(), out)?;
    println!(
        "wrote {} ({} joints, {} frames at {} fps; {} / {})",
        out.display(),
        rig.skeleton.len(),
        motion.frames(),
        ds.settings.fps,
        ds.contents[clip.content],
        ds.styles[clip.style]
    );
    Ok(())
}

/// Round-trip error and foot-contact ratio of every clip; fails when a clip cannot be read or
/// its error exceeds `max_error_mm`.
pub fn check(dir: &Path, settings: &PrepareSettings, max_error_mm: f64, all: bool) -> Result<()> {
    let t = Instant::now();
    let (layout, list) = if dir.is_file() { single_file(dir) } else { list_clips(dir).map_err(anyhow::Error::msg)? };
    let upm = settings.units_per_metre.or_else(|| known_units_per_metre(layout));
    let results: Vec<Result<RoundTrip, String>> = parallel_map(&list.clips, |src| {
        let clip = load_clip(src, settings.fps).map_err(|e| e.to_string())?;
        round_trip(&clip.motion, upm, &settings.encode).map_err(|e| e.in_clip(&src.path).to_string())
    });
    let mut table = Table::new(["clip", "frames", "max joint err mm", "pose err mm", "root drift mm", "contacts %"]);
    let mut notes = Vec::new();
    let mut failures = list.problems.clone();
    let mut ok: Vec<(usize, RoundTrip)> = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(rt) => {
                if rt.max_joint_error_mm > max_error_mm || !rt.max_joint_error_mm.is_finite() {
                    failures.push(format!(
                        "{}: round-trip error {:.4} mm exceeds {max_error_mm} mm",
                        list.clips[i].path.display(),
                        rt.max_joint_error_mm
                    ));
                }
                if rt.above_pelvis_motion_mm > max_error_mm {
                    notes.push(format!(
                        "{}: joints above the pelvis move {:.0} mm in the source; decoding holds them at their first-frame pose (the body is exact)",
                        list.clips[i].path.display(),
                        rt.above_pelvis_motion_mm
                    ));
                }
                ok.push((i, rt));
            }
            Err(e) => failures.push(e),
        }
    }
    let mut shown = ok.clone();
    if !all {
        shown.sort_by(|a, b| b.1.max_joint_error_mm.total_cmp(&a.1.max_joint_error_mm));
        shown.truncate(10);
    }
    for (i, rt) in &shown {
        table.row([
            list.clips[*i].name.clone(),
            rt.frames.to_string(),
            format!("{:.6}", rt.max_joint_error_mm),
            format!("{:.6}", rt.max_pose_error_mm),
            format!("{:.6}", rt.root_drift_mm),
            format!("{:.1}", 100.0 * rt.contact_ratio),
        ]);
    }
    let what = if dir.is_file() { "BVH file".to_string() } else { format!("{layout} dataset") };
    println!("{what} at {}: {} clips checked in {:.1} s", dir.display(), ok.len(), t.elapsed().as_secs_f64());
    println!("{}", if all { "Every clip:" } else { "The 10 clips with the largest error (--all lists every clip):" });
    print!("{}", table.render());
    let worst = ok.iter().map(|(_, r)| r.max_joint_error_mm).fold(0.0, f64::max);
    let drift = ok.iter().map(|(_, r)| r.root_drift_mm).fold(0.0, f64::max);
    let frames: usize = ok.iter().map(|(_, r)| r.frames).sum();
    let contact =
        0.0f64.max(ok.iter().map(|(_, r)| r.contact_ratio * r.frames as f64).sum::<f64>() / frames.max(1) as f64);
    println!("Max body-joint position error over all clips: {worst:.6} mm (limit {max_error_mm} mm); max root drift {drift:.6} mm; foot contacts {:.1} % of foot-frames", 100.0 * contact);
    for n in &notes {
        println!("note: {n}");
    }
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("FAIL {f}");
        }
        bail!("{} of {} clips failed the check", failures.len(), list.clips.len() + list.problems.len());
    }
    println!("All {} clips pass.", ok.len());
    Ok(())
}

/// Prints the real-data reference of the motion metrics ([`stylemotion_eval::reference`]).
pub fn reference(
    dir: &Path,
    cache: Option<PathBuf>,
    settings: &PrepareSettings,
    n: usize,
    repeats: usize,
    json: Option<&Path>,
) -> Result<()> {
    use stylemotion_eval::reference::{real_reference, ReferenceSettings};
    let (ds, _) =
        load_or_prepare(dir, settings, &cache.unwrap_or_else(default_cache_dir)).map_err(anyhow::Error::msg)?;
    let reference = real_reference(&ds, &ReferenceSettings { n, repeats, ..ReferenceSettings::default() })?;
    print!("{}", reference.markdown());
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_vec_pretty(&reference)?)
            .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    }
    Ok(())
}
