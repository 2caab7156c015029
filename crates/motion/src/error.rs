//! Errors of the rig layer besides BVH parsing ([`crate::BvhError`]): a skeleton that lacks what
//! an operation needs, and a rig map file with a problem on a line.

use std::fmt;
use std::path::PathBuf;

/// A skeleton that lacks what an operation needs (a head, a hand, a joint for a role, legs with a
/// length), or a clip that does not fit the rig it is used with. The message says which.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RigError {
    pub message: String,
}

impl RigError {
    pub fn new(message: impl Into<String>) -> Self {
        RigError { message: message.into() }
    }
}

impl fmt::Display for RigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for RigError {}

impl From<String> for RigError {
    fn from(message: String) -> Self {
        RigError { message }
    }
}

impl From<&str> for RigError {
    fn from(message: &str) -> Self {
        RigError::new(message)
    }
}

/// A rig map file that cannot be read or does not describe the rig: the file (when read from
/// one), the 1-based line where it applies, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MapFileError {
    pub path: Option<PathBuf>,
    pub line: Option<usize>,
    pub message: String,
}

impl MapFileError {
    pub fn new(line: Option<usize>, message: impl Into<String>) -> Self {
        MapFileError { path: None, line, message: message.into() }
    }
}

impl fmt::Display for MapFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(path) = &self.path {
            write!(f, "{}: ", path.display())?;
        }
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for MapFileError {}
