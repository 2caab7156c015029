//! `--init-from`: start a new run from another model file's weights (e.g. to change the losses
//! after a first stage, or to continue on a dataset that gained labels). The network must be the
//! same apart from its label tables; losses, terms and optimiser settings may differ. Labels are
//! matched by name: a label both runs know keeps its embedding row, a new label starts from the
//! "none" row (the model's unconditional behaviour) and a label the new run lacks is dropped.
//! A run that diffuses the root may start from a file that does not: the input conv gains zero
//! weights for the root channels ([`stylemotion_model::Model::with_diffused_root`]). The noise
//! schedule (β range and shape) may change too: the network reads the timestep, not ᾱ_t, and is
//! fine-tuned onto the new noise levels; the number of steps may not. The prediction target may
//! change between x0 and v, whose networks agree where the noise dominates up to a sign
//! ([`stylemotion_model::Model::with_negated_prediction`]); ε is refused either way.
//! Adam starts fresh and the EMA restarts its warm-up from the loaded weights.

use std::path::Path;

use crate::error::{Result, RunError};
use burn::prelude::*;
use stylemotion_data::RunInfo;
use stylemotion_model::config::NetworkConfig;
use stylemotion_model::{io, Ema, ModelConfig, Trainer};

/// How the label tables were carried over by [`init_from`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LabelCarry {
    /// Labels of the new run that start from the "none" row.
    pub new_contents: Vec<String>,
    pub new_styles: Vec<String>,
    /// Labels of the file that the new run does not have.
    pub dropped_contents: Vec<String>,
    pub dropped_styles: Vec<String>,
    /// How this run's diffusion process (noise schedule, an x0 ↔ v switch) differs from the
    /// file's (`path: ours != theirs` lines).
    pub schedule_changes: Vec<String>,
}

/// Replaces the trainer's network (and its EMA) by the weights of `path` (a `model.smm`, whose
/// averaged weights are loaded), with its label rows matched by name to `info`'s vocabulary;
/// refuses a file whose network differs otherwise from `trainer.config`'s.
pub fn init_from(trainer: &mut Trainer, path: &Path, info: &RunInfo, device: &Device) -> Result<LabelCarry> {
    let refused = |message: String| RunError::WarmStart { path: path.to_path_buf(), message };
    let header = io::read_header(path).map_err(|e| refused(e.to_string()))?;
    let differences = network_differences(&trainer.config, &header.config);
    if !differences.is_empty() {
        return Err(refused(format!(
            "its network differs from this run's (this run != file):\n  {}",
            differences.join("\n  ")
        )));
    }
    let theirs: RunInfo = header
        .extra
        .get("info")
        .cloned()
        .map(serde_json::from_value)
        .transpose()
        .map_err(|e| refused(format!("bad `info` in the header: {e}")))?
        .ok_or_else(|| refused("the file has no label vocabulary".into()))?;
    let (model, _) =
        io::load_model(path, &header.kind, device).map_err(RunError::model(format!("loading {}", path.display())))?;
    let (content_rows, new_contents, dropped_contents) = carry(&info.contents, &theirs.contents);
    let (style_rows, new_styles, dropped_styles) = carry(&info.styles, &theirs.styles);
    let mut model = model.remap_labels(&content_rows, &style_rows);
    if trainer.config.network.diffuse_root && !header.config.network.diffuse_root {
        model = model.with_diffused_root(trainer.config.network.n_root);
    }
    let mut schedule_changes = trainer.config.network.diffusion.diff_schedule(&header.config.network.diffusion);
    if switches_between_x0_and_v(&trainer.config, &header.config) {
        model = model.with_negated_prediction();
        schedule_changes.push(format!(
            "diffusion.prediction: {:?} != {:?} (the output layer negated: v = -x0 where the noise dominates)",
            trainer.config.network.diffusion.prediction, header.config.network.diffusion.prediction
        ));
    }
    trainer.ema = Ema::new(&model, trainer.config.training.train.ema_decay);
    trainer.model = model;
    Ok(LabelCarry { new_contents, new_styles, dropped_contents, dropped_styles, schedule_changes })
}

/// For each of `ours` (then "none"), the row of `theirs` it starts from: the same name, else
/// their "none" row. Also the labels that are new, and those of `theirs` that are dropped.
fn carry(ours: &[String], theirs: &[String]) -> (Vec<usize>, Vec<String>, Vec<String>) {
    let none = theirs.len();
    let mut rows: Vec<usize> = ours.iter().map(|l| theirs.iter().position(|t| t == l).unwrap_or(none)).collect();
    rows.push(none);
    let new = ours.iter().filter(|l| !theirs.contains(l)).cloned().collect();
    let dropped = theirs.iter().filter(|t| !ours.contains(t)).cloned().collect();
    (rows, new, dropped)
}

/// The differences between two configs' networks ([`NetworkConfig`]: the network and the
/// diffusion process), ignoring the label counts (labels are carried by name), a root this run
/// diffuses where the file's did not, the noise schedule, and a switch between the x0 and v
/// targets; how the network is trained may differ.
pub fn network_differences(ours: &ModelConfig, file: &ModelConfig) -> Vec<String> {
    let mut diffusion = file.network.diffusion.with_schedule_of(&ours.network.diffusion);
    if switches_between_x0_and_v(ours, file) {
        diffusion.prediction = ours.network.diffusion.prediction;
    }
    let theirs = NetworkConfig {
        n_contents: ours.network.n_contents,
        n_styles: ours.network.n_styles,
        diffuse_root: file.network.diffuse_root || ours.network.diffuse_root,
        diffusion,
        ..file.network.clone()
    };
    ours.network.diff(&theirs)
}

/// Whether this run predicts v where the file predicted x0, or the other way round.
fn switches_between_x0_and_v(ours: &ModelConfig, file: &ModelConfig) -> bool {
    use stylemotion_model::config::PredictionTarget::{V, X0};
    matches!((ours.network.diffusion.prediction, file.network.diffusion.prediction), (X0, V) | (V, X0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losses_and_label_counts_may_differ_but_the_network_may_not() {
        let a = ModelConfig::tiny(12, 3, 4);
        let mut b = a.clone();
        b.training.terms.disc = false;
        b.training.train.lr = 1e-3;
        b.training.physical_form = stylemotion_model::PhysicalForm::Matched;
        b.network.n_contents = 5;
        assert!(network_differences(&a, &b).is_empty());
        b.network.net.base_channels = 32;
        let d = network_differences(&a, &b);
        assert!(d.iter().any(|line| line.contains("base_channels")), "{d:?}");
    }

    #[test]
    fn a_run_may_diffuse_the_root_of_a_file_that_did_not_but_not_the_other_way() {
        let plain = ModelConfig::tiny(12, 3, 4);
        let mut diffused = plain.clone();
        diffused.network.diffuse_root = true;
        assert!(network_differences(&diffused, &plain).is_empty());
        let d = network_differences(&plain, &diffused);
        assert!(d.iter().any(|line| line.contains("diffuse_root")), "{d:?}");
    }

    #[test]
    fn the_noise_schedule_may_change_but_not_the_steps_or_the_target() {
        let file = ModelConfig::tiny(12, 3, 4);
        let mut ours = file.clone();
        ours.network.diffusion.beta_start = 1e-6;
        ours.network.diffusion.schedule = stylemotion_model::config::BetaSchedule::Cosine;
        assert!(network_differences(&ours, &file).is_empty());
        let changes = ours.network.diffusion.diff_schedule(&file.network.diffusion);
        assert_eq!(changes.len(), 2, "{changes:?}");
        assert!(changes.iter().any(|l| l.starts_with("diffusion.beta_start: 1e-6 != ")), "{changes:?}");
        assert!(changes.iter().any(|l| l.starts_with("diffusion.schedule: ")), "{changes:?}");
        assert!(file.network.diffusion.diff_schedule(&file.network.diffusion).is_empty());
        ours.network.diffusion.steps = 500;
        ours.network.diffusion.prediction = stylemotion_model::config::PredictionTarget::Eps;
        let d = network_differences(&ours, &file);
        assert!(d.iter().any(|l| l.contains("diffusion.steps")) && d.iter().any(|l| l.contains("prediction")), "{d:?}");
        assert!(!d.iter().any(|l| l.contains("beta_start") || l.contains("schedule")), "{d:?}");
    }

    #[test]
    fn the_target_may_switch_between_x0_and_v_but_not_to_or_from_eps() {
        use stylemotion_model::config::PredictionTarget::{Eps, V, X0};
        let with = |p| {
            let mut c = ModelConfig::tiny(12, 3, 4);
            c.network.diffusion.prediction = p;
            c
        };
        for (ours, file) in [(V, X0), (X0, V)] {
            assert!(network_differences(&with(ours), &with(file)).is_empty(), "{ours:?} from {file:?}");
        }
        for (ours, file) in [(Eps, X0), (X0, Eps), (Eps, V), (V, Eps)] {
            let d = network_differences(&with(ours), &with(file));
            assert!(d.iter().any(|l| l.contains("prediction")), "{ours:?} from {file:?}: {d:?}");
        }
    }

    #[test]
    fn labels_are_carried_by_name() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let theirs = names(&["walk", "run", "kick"]);
        let ours = names(&["run", "walk", "wave", "raise"]);
        let (rows, new, dropped) = carry(&ours, &theirs);
        // run ← 1, walk ← 0, wave and raise ← their none (3), our none ← their none.
        assert_eq!(rows, vec![1, 0, 3, 3, 3]);
        assert_eq!(new, names(&["wave", "raise"]));
        assert_eq!(dropped, names(&["kick"]));
    }
}
