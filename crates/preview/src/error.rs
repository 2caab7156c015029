//! The preview layer's error type.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum PreviewError {
    #[error("nothing to preview")]
    NoViews,
    /// A view with no frames, by its label.
    #[error("`{0}` has no frames")]
    NoFrames(String),
    #[error("a {width} × {height} image is out of range")]
    Size { width: usize, height: usize },
    #[error("{}: the preview must be a .gif or .html file", .0.display())]
    Extension(PathBuf),
    #[error("encoding the GIF: {0}")]
    Gif(#[from] gif::EncodingError),
    #[error("encoding the PNG: {0}")]
    Png(#[from] png::EncodingError),
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Any of the above, said of the file being written (part of the message, not a `source`,
    /// so that chain printers say it once).
    #[error("{}: {error}", path.display())]
    Writing { path: PathBuf, error: Box<PreviewError> },
}
