//! The low-noise expert (`Loaded::with_expert`): which timesteps it takes, its prediction read in
//! the main model's target, the files it refuses, and sampling through it; untrained tiny models.

mod common;

use common::{floats, temp_dir, tiny_loaded_with};
use stylemotion_generate::labels::style_weights;
use stylemotion_generate::{sample, Conditions, Denoiser, Method, Noise, Request, SamplerSettings, Stitching};
use stylemotion_model::config::PredictionTarget;

fn conditions(loaded: &stylemotion_generate::Loaded) -> Conditions {
    Conditions::repeat(0, style_weights(&loaded.info.styles, "old").unwrap(), 2)
}

#[test]
fn the_expert_takes_its_timesteps_and_answers_in_the_main_models_target() {
    let dir = temp_dir("expert-steps");
    let main = tiny_loaded_with(&dir.join("main"), |_| {});
    let expert_dir = dir.join("expert");
    tiny_loaded_with(&expert_dir, |c| {
        c.network.diffusion.prediction = PredictionTarget::V;
        c.training.train.max_timestep = Some(30);
    });
    let staged = main.with_expert(&expert_dir.join("model.smm"), None).unwrap();
    let expert = staged.expert.as_ref().unwrap();
    assert_eq!(expert.below, 30, "by default the expert takes the timesteps it was trained on");
    let x_t = Noise::new(1, 2).next(staged.config.network.n_rot, 32, &staged.device);
    let cond = conditions(&staged);
    let denoiser = staged.denoiser();
    // At its timesteps the expert's v, read as x0 by its own process; the main model's x0 above.
    for (t, from_expert) in [(0, true), (30, true), (31, false), (900, false)] {
        let got = floats(denoiser.predict(x_t.clone(), t, &cond).pred);
        let want = if from_expert {
            let raw = expert.model.predict(x_t.clone(), t, &cond).pred;
            floats(expert.diffusion.x0_from_v(x_t.clone(), raw, &[t, t]))
        } else {
            floats(staged.model.predict(x_t.clone(), t, &cond).pred)
        };
        assert_eq!(got, want, "t = {t}");
    }
    // The same weights under another target are another prediction: the conversion is not a no-op.
    let raw = floats(expert.model.predict(x_t.clone(), 10, &cond).pred);
    assert_ne!(floats(denoiser.predict(x_t, 10, &cond).pred), raw);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_expert_of_another_schedule_or_of_every_timestep_is_refused_with_its_reason() {
    let dir = temp_dir("expert-refused");
    let main = || tiny_loaded_with(&dir.join("main"), |_| {});
    let refusal = |name: &str, edit: fn(&mut stylemotion_model::ModelConfig), below: Option<usize>| {
        tiny_loaded_with(&dir.join(name), edit);
        let path = dir.join(name).join("model.smm");
        let err = main().with_expert(&path, below).err().expect("refused").to_string();
        assert!(err.contains(&path.display().to_string()), "{err}");
        err
    };
    let schedule = refusal(
        "schedule",
        |c| {
            c.network.diffusion.beta_start = 1e-6;
            c.training.train.max_timestep = Some(30);
        },
        None,
    );
    assert!(schedule.contains("noise schedule differs"), "{schedule}");
    let baseline = refusal(
        "baseline",
        |c| {
            c.network.variant = stylemotion_model::config::Variant::Ddpm;
            c.training.train.max_timestep = Some(30);
        },
        None,
    );
    assert!(baseline.contains("its variant, channels or window differ"), "{baseline}");
    let every = refusal("every", |_| {}, None);
    assert!(every.contains("trained on every timestep"), "{every}");
    let above = refusal("above", |c| c.training.train.max_timestep = Some(30), Some(40));
    assert!(above.contains("trained on timesteps up to 30, not 40"), "{above}");
    // An expert of every timestep may still be given where to take over.
    tiny_loaded_with(&dir.join("told"), |_| {});
    assert_eq!(main().with_expert(&dir.join("told").join("model.smm"), Some(5)).unwrap().expert.unwrap().below, 5);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sampling reaches the network through the staged denoiser: an expert with the main model's
/// own weights and target changes nothing, the same weights read as v change the clips.
#[test]
fn sampling_goes_through_the_expert_at_its_timesteps() {
    let dir = temp_dir("expert-sample");
    let main = tiny_loaded_with(&dir.join("main"), |_| {});
    tiny_loaded_with(&dir.join("expert"), |c| c.training.train.max_timestep = Some(30));
    tiny_loaded_with(&dir.join("v"), |c| {
        c.network.diffusion.prediction = PredictionTarget::V;
        c.training.train.max_timestep = Some(30);
    });
    let request = |loaded: &stylemotion_generate::Loaded| Request {
        content: 0,
        style_weights: style_weights(&loaded.info.styles, "old").unwrap(),
        n: 2,
        frames: 32,
        overlap: 8,
        stitching: Stitching::Joint,
        settings: SamplerSettings { method: Method::Ddim { steps: 10 }, ..SamplerSettings::default() },
        seed: 4,
    };
    let rows = |loaded: &stylemotion_generate::Loaded| {
        sample(loaded, &request(loaded)).unwrap().clips.into_iter().map(|c| c.rows).collect::<Vec<_>>()
    };
    let plain = rows(&main);
    let with = |name: &str| {
        tiny_loaded_with(&dir.join("main"), |_| {}).with_expert(&dir.join(name).join("model.smm"), None).unwrap()
    };
    assert_eq!(rows(&with("expert")), plain);
    assert_ne!(rows(&with("v")), plain);
    std::fs::remove_dir_all(&dir).unwrap();
}
