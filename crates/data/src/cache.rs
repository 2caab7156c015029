//! The on-disk cache of prepared datasets: a versioned binary file per (folder, settings),
//! rebuilt when a source file or a setting changes, written atomically.
//!
//! File layout: `SMDS` magic, format version (u32 LE), cache key (u64 LE), then the dataset in
//! bincode. The key hashes the format version, the settings, and the path, size and modification
//! time of every clip and label file.

use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Instant, UNIX_EPOCH};

use crate::dataset::{PrepareSettings, PreparedDataset};
use crate::error::DataError;
use crate::prepare::prepare;
use crate::sources::{list_clips, SourceList};
use crate::split::fnv1a;

const MAGIC: &[u8; 4] = b"SMDS";
/// Bump whenever the representation, the windows or the file layout change.
pub const FORMAT_VERSION: u32 = 1;

/// How a dataset was obtained, with timings for `data inspect --timings`.
#[derive(Clone, Debug)]
pub struct CacheOutcome {
    pub path: PathBuf,
    /// True when the cache file was valid and loaded; false when the dataset was (re)built.
    pub hit: bool,
    pub list_s: f64,
    pub prepare_s: f64,
    pub load_s: f64,
}

/// The cache folder: `$STYLEMOTION_CACHE`, else `$XDG_CACHE_HOME/stylemotion`, else
/// `~/.cache/stylemotion`, else `.stylemotion-cache` in the working folder.
pub fn default_cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("STYLEMOTION_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("stylemotion");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache/stylemotion");
    }
    PathBuf::from(".stylemotion-cache")
}

fn cache_key(dir: &Path, list: &SourceList, settings: &PrepareSettings) -> u64 {
    let mut text =
        format!("v{FORMAT_VERSION}\n{}\n{}\n", dir.display(), serde_json::to_string(settings).unwrap_or_default());
    let files = list.clips.iter().map(|c| &c.path).chain(&list.label_files);
    for p in files {
        let meta = std::fs::metadata(p).ok();
        let size = meta.as_ref().map(|m| m.len()).unwrap_or(0);
        let mtime = meta
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        text.push_str(&format!("{}\t{size}\t{mtime}\n", p.display()));
    }
    for c in &list.clips {
        text.push_str(&format!("{}\t{}\t{}\n", c.name, c.content, c.style));
    }
    fnv1a(text.as_bytes())
}

/// Loads the prepared dataset of `dir` from the cache, or prepares and caches it.
pub fn load_or_prepare(
    dir: &Path,
    settings: &PrepareSettings,
    cache_dir: &Path,
) -> Result<(PreparedDataset, CacheOutcome), DataError> {
    let t0 = Instant::now();
    let (layout, list) = list_clips(dir)?;
    let key = cache_key(&dir.canonicalize().unwrap_or(dir.to_path_buf()), &list, settings);
    let stem = dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "dataset".into());
    let path = cache_dir.join(format!("{stem}-{key:016x}.smds"));
    let list_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    if let Ok(ds) = read_cache(&path, key) {
        let load_s = t1.elapsed().as_secs_f64();
        return Ok((ds, CacheOutcome { path, hit: true, list_s, prepare_s: 0.0, load_s }));
    }
    let ds = prepare(dir, layout, &list, settings)?;
    let prepare_s = t1.elapsed().as_secs_f64();
    // A cache that cannot be written (read-only disk) only costs time on the next run.
    if let Err(e) = write_cache(&path, key, &ds) {
        eprintln!("warning: {e}");
    }
    Ok((ds, CacheOutcome { path, hit: false, list_s, prepare_s, load_s: 0.0 }))
}

/// Writes the dataset to `path` through a temporary file and a rename, so that a crash never
/// leaves a half-written cache.
pub fn write_cache(path: &Path, key: u64, ds: &PreparedDataset) -> Result<(), DataError> {
    let err = |e: &dyn std::fmt::Display| DataError::file(path, format!("cannot write the dataset cache: {e}"));
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| err(&e))?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let write = || -> Result<(), DataError> {
        let mut w = BufWriter::new(std::fs::File::create(&tmp).map_err(|e| err(&e))?);
        w.write_all(MAGIC).map_err(|e| err(&e))?;
        w.write_all(&FORMAT_VERSION.to_le_bytes()).map_err(|e| err(&e))?;
        w.write_all(&key.to_le_bytes()).map_err(|e| err(&e))?;
        bincode::serialize_into(&mut w, ds).map_err(|e| err(&e))?;
        w.into_inner().map_err(|e| err(&e))?.sync_all().map_err(|e| err(&e))?;
        std::fs::rename(&tmp, path).map_err(|e| err(&e))
    };
    let r = write();
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

/// Reads a cache file; any mismatch (magic, version, key) or corruption is an error.
pub fn read_cache(path: &Path, key: u64) -> Result<PreparedDataset, DataError> {
    let err = |message: String| DataError::file(path, message);
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut r = BufReader::with_capacity(1 << 20, f);
    let mut head = [0u8; 16];
    r.read_exact(&mut head).map_err(|e| err(e.to_string()))?;
    if &head[..4] != MAGIC {
        return Err(err("not a stylemotion dataset cache".into()));
    }
    let version = u32::from_le_bytes(head[4..8].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(err(format!("cache format {version}, this build reads {FORMAT_VERSION}")));
    }
    if u64::from_le_bytes(head[8..16].try_into().expect("8 bytes")) != key {
        return Err(err("the cache is for other sources or settings".into()));
    }
    bincode::deserialize_from(r).map_err(|e| err(format!("corrupt dataset cache: {e}")))
}
