//! The data layer's one error type: what went wrong, with the file and (where it applies) the
//! 1-based line, so that a user can find the problem.

use std::fmt;
use std::path::{Path, PathBuf};

use stylemotion_motion::{BvhError, RigError};

#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A BVH file that does not parse.
    #[error(transparent)]
    Bvh(#[from] BvhError),
    /// A skeleton the representation cannot use (no recognisable feet, hands or head).
    #[error(transparent)]
    Rig(#[from] RigError),
    /// A clip that does not fit the representation (another skeleton, too few frames).
    #[error("{0}")]
    Clip(String),
    /// A file or folder that cannot be read or written, or whose contents are wrong.
    #[error("{}", Located(path, *line, message))]
    File { path: PathBuf, line: Option<usize>, message: String },
    /// A problem with one clip of a dataset, and the clip's file. The inner error is part of
    /// the message, not a `source`, so that chain printers (anyhow's `{:#}`) say it once.
    #[error("{}: {error}", path.display())]
    InClip { path: PathBuf, error: Box<DataError> },
}

impl DataError {
    /// A problem with the file or folder at `path`.
    pub fn file(path: &Path, message: impl Into<String>) -> Self {
        DataError::File { path: path.to_path_buf(), line: None, message: message.into() }
    }

    /// A problem on `line` (1-based) of the file at `path`.
    pub fn at_line(path: &Path, line: usize, message: impl Into<String>) -> Self {
        DataError::File { path: path.to_path_buf(), line: Some(line), message: message.into() }
    }

    /// This error, said of the clip at `path`.
    pub fn in_clip(self, path: &Path) -> Self {
        DataError::InClip { path: path.to_path_buf(), error: Box::new(self) }
    }
}

/// `path:line: message`, or `path: message` without a line (the form of [`BvhError`]).
struct Located<'a>(&'a PathBuf, Option<usize>, &'a String);

impl fmt::Display for Located<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(line) => write!(f, "{}:{line}: {}", self.0.display(), self.2),
            None => write!(f, "{}: {}", self.0.display(), self.2),
        }
    }
}
