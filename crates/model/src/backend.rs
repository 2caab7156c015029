//! Choosing the compute device by name, so the command line needs no backend code of its own.
//!
//! `flex` (pure-Rust CPU) is always built; `wgpu` and `cuda` exist only when the cargo features
//! of the same names are on. Training wants [`training_device`] (autodiff enabled); sampling and
//! evaluation use [`device`].

use burn::prelude::*;

use crate::error::ModelError;

/// The backends this build supports, by name.
pub fn available() -> Vec<&'static str> {
    let mut names = vec!["flex"];
    if cfg!(feature = "wgpu") {
        names.push("wgpu");
    }
    if cfg!(feature = "cuda") {
        names.push("cuda");
    }
    names
}

/// The plain (no autodiff) device of backend `name`: `flex`, `wgpu` or `cuda` (GPU 0).
pub fn device(name: &str) -> Result<Device, ModelError> {
    match name {
        "flex" => Ok(Device::flex()),
        #[cfg(feature = "wgpu")]
        "wgpu" => Ok(Device::wgpu(DeviceKind::DefaultDevice)),
        #[cfg(feature = "cuda")]
        "cuda" => Ok(Device::cuda(0)),
        other => Err(ModelError::Config(format!(
            "backend `{other}` is not in this build (available: {})",
            available().join(", ")
        ))),
    }
}

/// [`device`] with autodiff enabled, for training.
pub fn training_device(name: &str) -> Result<Device, ModelError> {
    Ok(device(name)?.autodiff())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert!(device("flex").is_ok());
        assert!(training_device("flex").unwrap().is_autodiff());
        let err = device("tpu").unwrap_err().to_string();
        assert!(err.contains("backend `tpu`") && err.contains("flex"), "{err}");
    }
}
