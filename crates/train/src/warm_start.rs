//! `--init-from`: start a new run from another model file's weights (e.g. to change the losses
//! after a first stage). The network must be the same; losses, terms and optimiser settings may
//! differ. Adam starts fresh and the EMA restarts its warm-up from the loaded weights.

use std::path::Path;

use anyhow::{bail, Context, Result};
use burn::prelude::*;
use stylemotion_model::{io, Ema, ModelConfig, Trainer};

/// Replaces the trainer's network (and its EMA) by the weights of `path` (a `model.smm`, whose
/// averaged weights are loaded), refusing a file whose network differs from `trainer.config`'s.
pub fn init_from(trainer: &mut Trainer, path: &Path, device: &Device) -> Result<()> {
    let header = io::read_header(path).with_context(|| format!("--init-from {}", path.display()))?;
    let differences = network_differences(&trainer.config, &header.config);
    if !differences.is_empty() {
        bail!(
            "--init-from {}: its network differs from this run's (this run != file):\n  {}",
            path.display(),
            differences.join("\n  ")
        );
    }
    let (model, _) =
        io::load_model(path, &header.kind, device).with_context(|| format!("loading {}", path.display()))?;
    trainer.ema = Ema::new(&model, trainer.config.train.ema_decay);
    trainer.model = model;
    Ok(())
}

/// The differences between two configs in what shapes the network and the diffusion process,
/// ignoring the losses, terms and training settings.
pub fn network_differences(ours: &ModelConfig, file: &ModelConfig) -> Vec<String> {
    let mut comparable = file.clone();
    comparable.weights = ours.weights.clone();
    comparable.terms = ours.terms.clone();
    comparable.physical_form = ours.physical_form;
    comparable.train = ours.train.clone();
    comparable.disc = ours.disc.clone();
    ours.diff(&comparable)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losses_may_differ_but_the_network_may_not() {
        let a = ModelConfig::tiny(12, 3, 4);
        let mut b = a.clone();
        b.terms.disc = false;
        b.train.lr = 1e-3;
        b.physical_form = stylemotion_model::PhysicalForm::Matched;
        assert!(network_differences(&a, &b).is_empty());
        b.net.base_channels = 32;
        let d = network_differences(&a, &b);
        assert!(d.iter().any(|line| line.contains("base_channels")), "{d:?}");
    }
}
