//! The BVH file format: raw channel values exactly as a file holds them.

mod read;
mod write;

use std::fmt;
use std::path::{Path, PathBuf};

pub use read::{parse_bvh, read_bvh};
pub use write::{to_bvh_string, write_bvh};

use crate::skeleton::Skeleton;

/// A BVH file: a skeleton and `frames` rows of channel values (degrees and file units).
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    pub skeleton: Skeleton,
    /// Seconds per frame.
    pub frame_time: f64,
    pub frames: usize,
    /// Frame-major: `values[frame * skeleton.channel_count() + channel]`.
    pub values: Vec<f64>,
}

impl Bvh {
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    pub fn frame(&self, f: usize) -> &[f64] {
        let n = self.skeleton.channel_count();
        &self.values[f * n..(f + 1) * n]
    }
}

/// A BVH problem, with the file and (where it applies) the 1-based line it is on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BvhError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub message: String,
}

impl BvhError {
    pub fn new(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        BvhError { path: path.to_path_buf(), line, message: message.into() }
    }
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.path.display(), line, self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for BvhError {}
