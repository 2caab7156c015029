//! Which model a sampling command uses: `--model RUN`, or the default model built into the
//! binary (trained on Bandai-Namco; docs/model-card.md), so that an installed `stylemotion`
//! makes motion from any folder with no dataset and no training.

use std::path::Path;

use anyhow::Result;
use burn::prelude::Device;
use stylemotion_generate::{load, load_bytes, Loaded};

/// What messages call the built-in model.
pub const BUILTIN_NAME: &str = "built-in model (models/default/model.smm)";

/// The default model's file, compiled in.
static BUILTIN_MODEL: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default/model.smm"));

/// Loads `--model` when given, else the built-in model.
pub fn load_model(model: Option<&Path>, device: &Device) -> Result<Loaded> {
    match model {
        Some(run) => load(run, device),
        None => load_bytes(Path::new(BUILTIN_NAME), BUILTIN_MODEL, device),
    }
}
