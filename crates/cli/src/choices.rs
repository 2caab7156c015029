//! The command line's closed choices as clap value enums, each turned into the library type it
//! stands for: clap lists the names in `--help` and refuses any other value naming the flag and
//! the names it takes. Shared flag groups (the sampler, the device) live here too, so that every
//! command spells them the same way.

use anyhow::{bail, Result};
use clap::ValueEnum;
use stylemotion_generate::{Method, RootFrom, RootPath, Spacing, Stitching, TransferMethod};
use stylemotion_model::{BetaSchedule, DenoiseWeighting, PhysicalForm, PredictionTarget, Variant};
use stylemotion_motion::postprocess::{PostProcess, SmoothScope};
use stylemotion_train::Ablation;

/// The reverse process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Sampler {
    /// 1000 ancestral steps (paper eq. 3).
    Ddpm,
    /// Deterministic DDIM over `--steps` timesteps.
    Ddim,
}

/// `--sampler` and `--steps`, as `sample`, `transfer` and `eval` take them.
#[derive(clap::Args, Clone, Debug)]
pub struct SamplerArgs {
    /// ddim, or ddpm (1000 ancestral steps, paper eq. 3).
    #[arg(long, value_enum, default_value_t = Sampler::Ddim)]
    pub sampler: Sampler,
    /// DDIM steps (default 20 for `sample` and `transfer`, within noise of 1000 DDPM steps for the
    /// x0 model; 50 for `eval`; docs/sampling.md).
    #[arg(long, value_parser = at_least_one)]
    pub steps: Option<usize>,
    /// DDIM's stochasticity η: 0 (deterministic, the default) to 1 (each jump drawn with the
    /// posterior's variance, as DDPM). ddim only.
    #[arg(long, default_value_t = 0.0, value_parser = unit_interval)]
    pub eta: f64,
    /// Where the pelvis's path over the floor comes from: stance (the default: it moves so that
    /// the feet predicted on the ground stay put) or head (the root head's prediction, as the
    /// paper).
    #[arg(long, value_enum, default_value_t = Root::Stance)]
    pub root_from: Root,
    /// How DDIM spreads its steps: uniform in t (the default) or karras (evenly in σ^(1/7), the
    /// steps crowding at the lowest noise levels). ddim only.
    #[arg(long, value_enum, default_value_t = StepSpacing::Uniform)]
    pub spacing: StepSpacing,
}

/// How DDIM spreads its steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StepSpacing {
    /// Evenly in t.
    Uniform,
    /// Evenly in σ^(1/7) (Karras et al. 2022).
    Karras,
}

impl From<StepSpacing> for Spacing {
    fn from(s: StepSpacing) -> Self {
        match s {
            StepSpacing::Uniform => Spacing::Uniform,
            StepSpacing::Karras => Spacing::Karras,
        }
    }
}

/// Where a generated clip's planar root velocity comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Root {
    /// The feet in contact stay put; the root head's prediction elsewhere.
    Stance,
    /// The root head's prediction (the paper's).
    Head,
}

impl From<Root> for RootFrom {
    fn from(r: Root) -> Self {
        match r {
            Root::Stance => RootFrom::Stance,
            Root::Head => RootFrom::Head,
        }
    }
}

impl SamplerArgs {
    /// The method, with `default_steps` for DDIM when `--steps` is not given.
    pub fn method(&self, default_steps: usize) -> Result<Method> {
        Ok(match (self.sampler, self.steps) {
            (Sampler::Ddpm, Some(_)) => bail!("--steps applies to ddim only; ddpm always takes one step per timestep"),
            (Sampler::Ddpm, None) if self.eta != 0.0 => {
                bail!("--eta applies to ddim only; ddpm always draws fresh noise")
            }
            (Sampler::Ddpm, None) if self.spacing != StepSpacing::Uniform => {
                bail!("--spacing applies to ddim only; ddpm visits every timestep")
            }
            (Sampler::Ddpm, None) => Method::Ddpm,
            (Sampler::Ddim, steps) => Method::Ddim { steps: steps.unwrap_or(default_steps) },
        })
    }
}

/// Which joints post-processing's Gaussian filter smooths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Smooth {
    /// Every joint and the pelvis path (the paper's filter).
    All,
    /// Every joint, then the ankles and toes put back on the network's own paths by IK.
    KeepFeet,
}

impl From<Smooth> for SmoothScope {
    fn from(s: Smooth) -> Self {
        match s {
            Smooth::All => SmoothScope::All,
            Smooth::KeepFeet => SmoothScope::KeepFeet,
        }
    }
}

/// `--smooth` and `--smooth-sigma`, as `sample`, `transfer` and `eval` take them.
#[derive(clap::Args, Clone, Debug)]
pub struct SmoothingArgs {
    /// What post-processing's Gaussian filter smooths: keep-feet (the default) or all (the
    /// paper's, with --smooth-sigma 1.5).
    #[arg(long, value_enum, default_value_t = Smooth::KeepFeet)]
    pub smooth: Smooth,
    /// The filter's σ in frames (0: no smoothing, foot clean-up only).
    #[arg(long, default_value_t = PostProcess::default().sigma, value_parser = non_negative)]
    pub smooth_sigma: f64,
    /// Frames over which a pinned foot eases back onto its own path after a contact (and off it
    /// before one).
    #[arg(long, default_value_t = PostProcess::default().blend_frames)]
    pub foot_blend: usize,
    /// A pinned foot keeps its own movements faster than a Gaussian of this σ in frames (0: held
    /// still at the pin).
    #[arg(long, default_value_t = PostProcess::default().pin_detail_sigma, value_parser = non_negative)]
    pub pin_detail: f64,
    /// How far the blend holds a swinging foot back towards its pin across the floor: 1 by the
    /// blend's share of all the distance to it, 0 only by the pin's offset at the contact's edge
    /// (the swing keeps its shape).
    #[arg(long, default_value_t = PostProcess::default().hold_back, value_parser = unit_interval)]
    pub foot_hold_back: f64,
    /// Contacts shorter than --pin-always-frames whose foot stays within this many metres of
    /// where it landed are left unpinned (0: every contact is pinned; default 0.01).
    #[arg(long, default_value_t = PostProcess::default().pin_min_drift_m, value_parser = non_negative)]
    pub pin_min_drift: f64,
    /// Contacts of at least this many frames are pinned whatever their drift.
    #[arg(long, default_value_t = PostProcess::default().pin_always_frames)]
    pub pin_always_frames: usize,
}

impl SmoothingArgs {
    /// The post-processing these flags ask for.
    pub fn post_process(&self) -> PostProcess {
        PostProcess {
            sigma: self.smooth_sigma,
            scope: self.smooth.into(),
            blend_frames: self.foot_blend,
            pin_detail_sigma: self.pin_detail,
            hold_back: self.foot_hold_back,
            pin_min_drift_m: self.pin_min_drift,
            pin_always_frames: self.pin_always_frames,
            ..PostProcess::default()
        }
    }
}

/// A finite number of at least 0.
pub fn non_negative(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a number of at least 0 (got {v})")),
        Err(e) => Err(e.to_string()),
    }
}

/// A whole number of at least 1, for counts such as `--steps` and `--frames`.
pub fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

/// A number in 0..=1, for strengths and DDIM's η.
pub fn unit_interval(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!("must be between 0 and 1 (got {v})")),
        Err(e) => Err(e.to_string()),
    }
}

/// A finite number, for guidance weights.
pub fn finite(text: &str) -> Result<f32, String> {
    match text.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("must be a finite number".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// The compute backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Device {
    /// burn's CPU backend.
    Flex,
    /// Vulkan, Metal or DirectX 12 (a build with `--features wgpu`).
    Wgpu,
    /// NVIDIA CUDA (a build with `--features cuda`).
    Cuda,
}

impl Device {
    /// The backend's name, as `stylemotion_model::backend` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Device::Flex => "flex",
            Device::Wgpu => "wgpu",
            Device::Cuda => "cuda",
        }
    }
}

/// How a style transfer runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Transfer {
    /// Noise the input part of the way, then denoise under the target labels.
    Sdedit,
    /// DDIB: DDIM-invert under the input's own labels, decode under the target's.
    Inversion,
}

impl From<Transfer> for TransferMethod {
    fn from(t: Transfer) -> Self {
        match t {
            Transfer::Sdedit => TransferMethod::Sdedit,
            Transfer::Inversion => TransferMethod::Inversion,
        }
    }
}

/// How `sample` stitches a clip longer than the model's window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StitchArg {
    /// All windows denoised together, their predictions averaged over the overlaps at every step.
    Joint,
    /// Each window inpaints the one before; the two are cross-faded over the overlap.
    Sequential,
}

impl From<StitchArg> for Stitching {
    fn from(s: StitchArg) -> Self {
        match s {
            StitchArg::Joint => Stitching::Joint,
            StitchArg::Sequential => Stitching::Sequential,
        }
    }
}

/// Where a restyled clip's root goes, from `--free-root` and `--retime-root` (which clap keeps
/// apart: each command declares them as conflicting).
pub fn root_path(free: bool, retime: bool) -> RootPath {
    match (free, retime) {
        (true, _) => RootPath::Free,
        (false, true) => RootPath::Retimed,
        (false, false) => RootPath::Kept,
    }
}

/// A model preset of `ModelConfig::preset`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// A few thousand parameters, for tests.
    Tiny,
    /// What trains in hours on two CPU cores (the default model's).
    Cpu,
    /// The paper's sizes.
    Paper,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::Tiny => "tiny",
            Preset::Cpu => "cpu",
            Preset::Paper => "paper",
        }
    }
}

/// A baseline of paper Table 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Baseline {
    Ddpm,
    Findlay,
}

impl From<Baseline> for Variant {
    fn from(b: Baseline) -> Self {
        match b {
            Baseline::Ddpm => Variant::Ddpm,
            Baseline::Findlay => Variant::Findlay,
        }
    }
}

/// Form of the velocity and acceleration losses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Physical {
    /// The paper's eqs. 9–10 as written.
    Literal,
    /// x̂0's differences against x0's.
    Matched,
}

impl From<Physical> for PhysicalForm {
    fn from(p: Physical) -> Self {
        match p {
            Physical::Literal => PhysicalForm::Literal,
            Physical::Matched => PhysicalForm::Matched,
        }
    }
}

/// What the network predicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Prediction {
    Eps,
    X0,
    V,
}

impl From<Prediction> for PredictionTarget {
    fn from(p: Prediction) -> Self {
        match p {
            Prediction::Eps => PredictionTarget::Eps,
            Prediction::X0 => PredictionTarget::X0,
            Prediction::V => PredictionTarget::V,
        }
    }
}

/// The β schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Schedule {
    Linear,
    Cosine,
}

impl From<Schedule> for BetaSchedule {
    fn from(s: Schedule) -> Self {
        match s {
            Schedule::Linear => BetaSchedule::Linear,
            Schedule::Cosine => BetaSchedule::Cosine,
        }
    }
}

/// The denoising term's weighting over t.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Weighting {
    Uniform,
    AlphaBar,
    MinSnr,
}

impl From<Weighting> for DenoiseWeighting {
    fn from(w: Weighting) -> Self {
        match w {
            Weighting::Uniform => DenoiseWeighting::Uniform,
            Weighting::AlphaBar => DenoiseWeighting::AlphaBar,
            Weighting::MinSnr => DenoiseWeighting::MinSnr,
        }
    }
}

/// A loss term (or group) to switch off (paper Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Ablate {
    Foot,
    Root,
    Physical,
    Disc,
    Geometric,
}

impl From<Ablate> for Ablation {
    fn from(a: Ablate) -> Self {
        match a {
            Ablate::Foot => Ablation::Foot,
            Ablate::Root => Ablation::Root,
            Ablate::Physical => Ablation::Physical,
            Ablate::Disc => Ablation::Disc,
            Ablate::Geometric => Ablation::Geometric,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_match_the_config_names() {
        // The value names the command line takes are the names model configs use in TOML.
        for (p, name) in [(Prediction::Eps, "eps"), (Prediction::X0, "x0"), (Prediction::V, "v")] {
            assert_eq!(p.to_possible_value().unwrap().get_name(), name);
            let t: PredictionTarget = serde_json::from_value(serde_json::json!(name)).unwrap();
            assert_eq!(t, PredictionTarget::from(p));
        }
        for (w, name) in
            [(Weighting::Uniform, "uniform"), (Weighting::AlphaBar, "alpha-bar"), (Weighting::MinSnr, "min-snr")]
        {
            assert_eq!(w.to_possible_value().unwrap().get_name(), name);
            let t: DenoiseWeighting = serde_json::from_value(serde_json::json!(name)).unwrap();
            assert_eq!(t, DenoiseWeighting::from(w));
        }
        for (s, name) in [(Schedule::Linear, "linear"), (Schedule::Cosine, "cosine")] {
            assert_eq!(s.to_possible_value().unwrap().get_name(), name);
            let t: BetaSchedule = serde_json::from_value(serde_json::json!(name)).unwrap();
            assert_eq!(t, BetaSchedule::from(s));
        }
        for p in Preset::value_variants() {
            assert_eq!(p.to_possible_value().unwrap().get_name(), p.name());
        }
        for d in Device::value_variants() {
            assert_eq!(d.to_possible_value().unwrap().get_name(), d.name());
        }
    }

    #[test]
    fn the_sampler_group_gives_the_method() {
        let args = |sampler, steps| SamplerArgs {
            sampler,
            steps,
            eta: 0.0,
            root_from: Root::Stance,
            spacing: StepSpacing::Uniform,
        };
        assert_eq!(args(Sampler::Ddim, None).method(20).unwrap(), Method::Ddim { steps: 20 });
        assert_eq!(args(Sampler::Ddim, Some(7)).method(20).unwrap(), Method::Ddim { steps: 7 });
        assert_eq!(args(Sampler::Ddpm, None).method(20).unwrap(), Method::Ddpm);
        assert!(args(Sampler::Ddpm, Some(7)).method(20).unwrap_err().to_string().contains("--steps applies to ddim"));
        let stochastic = SamplerArgs { eta: 0.5, ..args(Sampler::Ddpm, None) };
        assert!(stochastic.method(20).unwrap_err().to_string().contains("--eta applies to ddim"));
        let spaced = SamplerArgs { spacing: StepSpacing::Karras, ..args(Sampler::Ddpm, None) };
        assert!(spaced.method(20).unwrap_err().to_string().contains("--spacing applies to ddim"));
        assert_eq!(
            SamplerArgs { spacing: StepSpacing::Karras, ..args(Sampler::Ddim, None) }.method(20).unwrap(),
            Method::Ddim { steps: 20 }
        );
        assert!(at_least_one("0").is_err() && at_least_one("x").is_err() && at_least_one("3") == Ok(3));
        assert!(unit_interval("1.5").unwrap_err().contains("between 0 and 1") && unit_interval("0.5") == Ok(0.5));
        assert!(finite("inf").is_err() && finite("2") == Ok(2.0));
    }
}
