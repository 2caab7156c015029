//! The generate crate's one error type: what a request to sample or restyle cannot do, and why.

use std::path::PathBuf;

use stylemotion_data::DataError;
use stylemotion_model::ModelError;
use stylemotion_motion::RigError;

#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A label the model does not know, with the ones it does.
    #[error("unknown {kind} `{name}`; known {kind}s: {} (or `none`)", known.join(", "))]
    UnknownLabel { kind: &'static str, name: String, known: Vec<String> },
    /// A style blend that does not parse, or weighs nothing.
    #[error("{0}")]
    StyleBlend(String),
    /// A request outside what the sampler can do (a strength, a frame count, an overlap).
    #[error("{0}")]
    Request(String),
    /// A clip the model cannot take (another skeleton, too few frames).
    #[error("{0}")]
    Input(String),
    /// A run folder or model file that is missing or does not hold a usable model.
    #[error("{}: {message}", path.display())]
    ModelFile { path: PathBuf, message: String },
    /// A model file that burn's loader or the header checks refuse. Inner errors are part of the
    /// message, not a `source`, so that chain printers (anyhow's `{:#}`) say them once.
    #[error("loading {}: {error}", path.display())]
    Load { path: PathBuf, error: ModelError },
    /// A clip the representation cannot encode.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A rig that cannot be mapped onto the model's, or a clip that cannot be moved between them;
    /// `what` says which rig or step.
    #[error("{what}: {error}")]
    Rig { what: String, error: RigError },
}

impl GenerateError {
    /// A [`RigError`] said of `what` ("the input's rig", "the model's rig", …).
    pub fn rig(what: impl Into<String>) -> impl FnOnce(RigError) -> GenerateError {
        let what = what.into();
        move |error| GenerateError::Rig { what, error }
    }
}

pub type Result<T, E = GenerateError> = std::result::Result<T, E>;
