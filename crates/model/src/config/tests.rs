//! Tests of presets, validation, TOML round trips, upgrades and differences.

use super::*;

#[test]
fn presets_validate_and_round_trip_through_toml() {
    for name in ["tiny", "cpu", "paper"] {
        let c = ModelConfig::preset(name, 126, 10, 17).unwrap();
        c.validate().unwrap();
        let back = ModelConfig::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back, c, "{name}");
        for v in [Variant::Ddpm, Variant::Findlay] {
            c.clone().with_variant(v).validate().unwrap();
        }
    }
    assert!(ModelConfig::preset("huge", 126, 10, 17).is_err());
}

#[test]
fn toml_files() {
    let path = std::env::temp_dir().join(format!("stylemotion-config-{}.toml", std::process::id()));
    let c = ModelConfig::paper(126, 10, 17).with_variant(Variant::Findlay);
    c.save(&path).unwrap();
    assert_eq!(ModelConfig::load(&path).unwrap(), c);
    std::fs::write(&path, "n_rot = 3").unwrap();
    let err = ModelConfig::load(&path).unwrap_err().to_string();
    assert!(err.contains("missing field"), "{err}");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn paper_defaults_and_the_two_measured_departures() {
    let c = ModelConfig::cpu(126, 10, 17);
    let w = &c.training.weights;
    assert_eq!((w.noise, w.foot, w.root, w.adv, w.vel, w.acc), (1.0, 1.0, 1.0, 1.0, 0.01, 0.01));
    let t = &c.training.train;
    assert_eq!((t.lr, t.disc_lr, t.batch_size), (2e-4, 1e-4, 128));
    assert_eq!((t.adam_beta1, t.adam_beta2, t.adam_eps), (0.9, 0.999, 1e-8));
    assert_eq!((t.ema_decay, t.cond_dropout), (0.9999, 0.1));
    // The defaults chosen by measurement instead of taken from the paper (results.md,
    // training.md "What the network predicts").
    assert!(t.alpha_bar_weighting);
    assert_eq!((t.denoise_weighting, t.min_snr_gamma), (DenoiseWeighting::MinSnr, 5.0));
    assert_eq!(
        (c.network.diffusion.steps, c.network.diffusion.beta_start, c.network.diffusion.beta_end),
        (1000, 1e-4, 0.02)
    );
    assert_eq!(
        (c.network.diffusion.schedule, c.network.diffusion.prediction),
        (BetaSchedule::Linear, PredictionTarget::X0)
    );
    assert!(!c.network.diffusion.noise_skip && c.network.net.linear_output);
    let eps = c.clone().with_prediction(PredictionTarget::Eps);
    assert!(eps.network.diffusion.noise_skip && eps.training.train.denoise_weighting == DenoiseWeighting::Uniform);
    assert_eq!((c.network.n_root, c.network.n_contact, c.network.window), (4, 4, 32));
    assert_eq!(c.training.physical_form, PhysicalForm::Matched);
}

#[test]
fn variants_set_their_terms_and_channels() {
    let full = ModelConfig::tiny(12, 3, 4);
    assert_eq!(full.diffused_channels(), 12);
    let ddpm = full.clone().with_variant(Variant::Ddpm);
    assert_eq!(ddpm.training.terms, Terms { foot: false, root: false, physical: false, disc: false, geometric: false });
    assert_eq!(ddpm.diffused_channels(), 20);
    assert_eq!(ddpm.network.net, full.network.net);
    let findlay = full.clone().with_variant(Variant::Findlay);
    assert!(findlay.training.terms.disc && !findlay.training.terms.physical);
    assert_eq!(findlay.network.net, barebone(&full.network.net));
    assert!(findlay.network.net.attention_levels.is_empty());
    assert_eq!(findlay.clone().with_variant(Variant::Findlay), findlay, "the network is replaced once");
}

#[test]
fn invalid_configs_say_why() {
    let mut c = ModelConfig::tiny(12, 3, 4);
    c.network.net.groups = 5;
    let msg = c.validate().unwrap_err().to_string();
    assert!(msg.contains("not divisible by 5 groups"), "{msg}");
    let mut c = ModelConfig::tiny(12, 3, 4);
    c.network.window = 30;
    assert!(c.validate().unwrap_err().to_string().contains("window 30"));
    let mut c = ModelConfig::tiny(12, 3, 4);
    c.training.train.style_balance = 1.5;
    assert!(c.validate().unwrap_err().to_string().contains("style_balance must be in [0, 1], got 1.5"));
    let mut c = ModelConfig::tiny(12, 3, 4);
    c.training.train.content_balance = -0.5;
    assert!(c.validate().unwrap_err().to_string().contains("content_balance must be in [0, 1], got -0.5"));
    let text = ModelConfig::tiny(12, 3, 4).to_toml().replace("groups = 4", "groups = 3");
    assert!(ModelConfig::from_toml(&text).is_err());
}

/// A config as the first builds wrote it: the noise skip in the network, no prediction target.
#[test]
fn older_configs_upgrade_to_eps_with_the_skip_in_the_diffusion() {
    let today = ModelConfig::cpu(126, 10, 17).with_prediction(PredictionTarget::Eps);
    let mut old = serde_json::to_value(&today).unwrap();
    old["findlay_net"] = serde_json::to_value(barebone(&today.network.net)).unwrap();
    for net in ["net", "findlay_net"] {
        let net = old[net].as_object_mut().unwrap();
        net.remove("linear_output");
        net.insert("noise_skip".into(), true.into());
    }
    let d = old["diffusion"].as_object_mut().unwrap();
    for field in ["schedule", "prediction", "noise_skip"] {
        d.remove(field);
    }
    let t = old["train"].as_object_mut().unwrap();
    t.remove("denoise_weighting");
    t.remove("min_snr_gamma");
    t.remove("style_balance");
    t.remove("content_balance");
    old.as_object_mut().unwrap().remove("fk_root");
    let back = ModelConfig::from_value(old).unwrap();
    assert_eq!(back.training.train.style_balance, 0.0);
    assert_eq!(back.training.train.content_balance, 0.0);
    assert_eq!(back.training.fk_root, FkRoot::Predicted);
    assert_eq!(back.network.diffusion.prediction, PredictionTarget::Eps);
    assert!(back.network.diffusion.noise_skip);
    assert!(!back.network.net.linear_output);
    assert_eq!(back.training.train.denoise_weighting, DenoiseWeighting::Uniform);
    let mut expected = today;
    expected.network.net.linear_output = false;
    assert_eq!(back, expected);
    // An old `findlay` config held its network in `findlay_net`.
    let findlay = ModelConfig::tiny(12, 3, 4).with_variant(Variant::Findlay);
    let mut old = serde_json::to_value(&findlay).unwrap();
    old["findlay_net"] = old["net"].clone();
    old["net"] = serde_json::to_value(&ModelConfig::tiny(12, 3, 4).network.net).unwrap();
    assert_eq!(ModelConfig::from_value(old).unwrap(), findlay);
}

#[test]
fn the_stored_form_is_flat() {
    // The two halves' fields side by side, as in files written before they were named.
    let value = serde_json::to_value(ModelConfig::tiny(12, 3, 4)).unwrap();
    let keys: Vec<&str> = value.as_object().unwrap().keys().map(String::as_str).collect();
    for key in ["n_rot", "net", "diffusion", "disc", "weights", "terms", "physical_form", "train"] {
        assert!(keys.contains(&key), "{key} missing from {keys:?}");
    }
    assert!(!keys.contains(&"network") && !keys.contains(&"training"), "{keys:?}");
}

#[test]
fn diff_names_the_fields() {
    let a = ModelConfig::tiny(12, 3, 4);
    let mut b = a.clone();
    assert!(a.diff(&b).is_empty());
    b.network.net.base_channels = 32;
    b.training.train.lr = 1e-3;
    let d = a.diff(&b);
    assert_eq!(d.len(), 2, "{d:?}");
    assert!(d[0].starts_with("net.base_channels: 16 != 32"), "{d:?}");
    assert!(d[1].starts_with("train.lr"), "{d:?}");
}

#[test]
fn the_detail_skip_is_written_only_when_on_and_needs_the_x0_target() {
    let mut c = ModelConfig::cpu(126, 10, 17);
    assert!(!c.to_toml().contains("detail_skip"), "files without it stay as they were");
    c.network.diffusion.detail_skip = 0.006;
    c.validate().unwrap();
    assert_eq!(ModelConfig::from_toml(&c.to_toml()).unwrap(), c);
    let eps = c.clone().with_prediction(PredictionTarget::Eps);
    let err = eps.validate().unwrap_err().to_string();
    assert!(err.contains("detail_skip needs prediction = \"x0\""), "{err}");
    c.network.diffusion.detail_skip = -1.0;
    assert!(c.validate().is_err());
}

#[test]
fn a_low_noise_experts_timestep_limit_is_written_only_when_set_and_must_lie_inside_the_process() {
    let mut c = ModelConfig::cpu(126, 10, 17);
    assert!(!c.to_toml().contains("max_timestep"), "files without it stay as they were");
    assert_eq!(c.training.train.timestep_range(1000), 1000);
    c.training.train.max_timestep = Some(30);
    c.validate().unwrap();
    assert_eq!(ModelConfig::from_toml(&c.to_toml()).unwrap(), c);
    assert_eq!(c.training.train.timestep_range(1000), 31, "timesteps 0 to 30 inclusive");
    c.training.train.max_timestep = Some(1000);
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("max_timestep must be below the process's 1000 steps"), "{err}");
}
