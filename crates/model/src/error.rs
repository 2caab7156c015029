//! The crate's one error type.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ModelError {
    #[error("invalid model config: {0}")]
    Config(String),
    #[error("model file {path}: {message}")]
    File { path: String, message: String },
    /// The I/O error is part of the message, not a `source`, so that chain printers (anyhow's
    /// `{:#}`) say it once.
    #[error("I/O error on {path}: {error}")]
    Io { path: String, error: std::io::Error },
}
