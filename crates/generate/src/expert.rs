//! A low-noise expert: a second network, trained on the last timesteps only
//! (`train.max_timestep`), that the sampler hands those steps to (eDiff-I's expert denoisers,
//! SDXL's refiner). A model of every noise level spends its capacity where the noise is large
//! and, as an x0 predictor, has no exact path from x_t to its output: below the noise of its last
//! steps it averages the frame-level detail away (docs/evaluation.md, "What each content costs
//! the dynamics FID"). An expert that predicts v (or ε) passes x_t through where the noise is
//! small and learns only the correction.

use std::path::Path;

use burn::prelude::*;
use stylemotion_model::{Diffusion, Heads, Model, ModelOutput};

use crate::denoiser::{Conditions, Denoiser};
use crate::error::Result;
use crate::model_file::{file_error, load, Loaded};

/// The expert and the timesteps it takes.
pub struct Expert {
    pub model: Model,
    /// Its own process: the same noise levels as the main model's, perhaps another target.
    pub diffusion: Diffusion,
    /// It denoises timesteps `0..=below`; the main model the rest.
    pub below: usize,
    pub path: std::path::PathBuf,
}

impl Expert {
    /// Loads the expert at `path` for `main`: the same noise schedule, window, channels and label
    /// vocabulary, else refused with what differs. `below` defaults to the highest timestep the
    /// expert was trained on.
    pub fn load_for(main: &Loaded, path: &Path, below: Option<usize>) -> Result<Self> {
        let expert = load(path, &main.device)?;
        let refuse = |why: String| {
            file_error(path, format!("cannot serve as the low-noise expert of {}: {why}", main.path.display()))
        };
        let d = &main.config.network.diffusion;
        if d.noise_skip || d.detail_skip > 0.0 {
            return Err(refuse(
                "the model reads its output through a skip from x_t, which the expert's steps would not".into(),
            ));
        }
        if expert.diffusion.alpha_bars() != main.diffusion.alpha_bars() {
            return Err(refuse("its noise schedule differs from the model's".into()));
        }
        let (a, b) = (&expert.config.network, &main.config.network);
        if (a.variant, a.n_rot, a.n_root, a.n_contact, a.window, a.diffuse_root)
            != (b.variant, b.n_rot, b.n_root, b.n_contact, b.window, b.diffuse_root)
        {
            return Err(refuse("its variant, channels or window differ from the model's".into()));
        }
        if expert.info.contents != main.info.contents || expert.info.styles != main.info.styles {
            return Err(refuse("its contents or styles differ from the model's".into()));
        }
        let trained_below = expert.config.training.train.max_timestep;
        let below = match (below, trained_below) {
            (Some(t), Some(max)) if t > max => {
                return Err(refuse(format!("it was trained on timesteps up to {max}, not {t}")));
            }
            (Some(t), _) => t,
            (None, Some(max)) => max,
            (None, None) => return Err(refuse("it was trained on every timestep; say where it takes over".into())),
        };
        Ok(Self { model: expert.model, diffusion: expert.diffusion, below, path: path.to_path_buf() })
    }
}

/// The main model above the expert's timesteps and the expert at and below them, each prediction
/// returned in the main model's target so that the sampler reads them alike.
pub struct Staged<'a> {
    pub main: &'a Model,
    pub main_diffusion: &'a Diffusion,
    pub expert: Option<&'a Expert>,
}

impl Denoiser for Staged<'_> {
    fn predict_with(&self, x_t: Tensor<3>, t: usize, cond: &Conditions, heads: Heads) -> ModelOutput {
        match self.expert {
            Some(expert) if t <= expert.below => {
                let out = expert.model.predict_with(x_t.clone(), t, cond, heads);
                let ts = vec![t; cond.batch()];
                let (x0, eps) = expert.diffusion.interpret(x_t, out.pred, &ts);
                ModelOutput { pred: self.main_diffusion.target(x0, eps, &ts), ..out }
            }
            _ => self.main.predict_with(x_t, t, cond, heads),
        }
    }

    fn none_content(&self) -> usize {
        self.main.none_content()
    }
}
