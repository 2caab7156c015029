//! The evaluation crate's one error type.

use std::path::PathBuf;

use stylemotion_data::DataError;
use stylemotion_generate::GenerateError;
use stylemotion_preview::PreviewError;

#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The model, the classifiers and the dataset do not fit together.
    #[error("{0}")]
    Mismatch(String),
    /// A request the protocol cannot run (too few samples or repeats, no setting).
    #[error("{0}")]
    Request(String),
    /// A dataset without what the protocol needs.
    #[error("{}: {message}", path.display())]
    Dataset { path: PathBuf, message: String },
    /// Classifiers (a folder, or the built-in ones) that cannot be used; `origin` says where.
    #[error("{origin}: {message}")]
    Classifiers { origin: String, message: String },
    /// A file that cannot be read or written (the I/O error is part of the message, not a
    /// `source`, so that chain printers say it once).
    #[error("{what} {}: {error}", path.display())]
    Io { what: &'static str, path: PathBuf, error: std::io::Error },
    /// Classifier training whose loss left the finite numbers.
    #[error("{0}")]
    Diverged(String),
    #[error(transparent)]
    Generate(#[from] GenerateError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Preview(#[from] PreviewError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl EvalError {
    /// Reading or writing `path` failed; `what` is the verb ("reading", "writing", "creating").
    pub fn io(what: &'static str, path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> EvalError {
        let path = path.into();
        move |error| EvalError::Io { what, path, error }
    }
}

pub type Result<T, E = EvalError> = std::result::Result<T, E>;
