//! The `stylemotion` command line.

mod choices;
mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use stylemotion_data::PrepareSettings;

#[derive(Parser)]
#[command(
    name = "stylemotion",
    version,
    about = "Styled human motion synthesis and style transfer with one diffusion model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect and check motion datasets.
    #[command(subcommand)]
    Data(DataCommand),
    /// Train a model: checkpoints, metrics log and loss plot in a run folder; resumable.
    Train(Box<commands::train::TrainArgs>),
    /// Preview a BVH file (or two side by side) as an animated GIF or a self-contained HTML player.
    View(commands::view::ViewArgs),
    /// Generate clips of a content in a style (or a blend of styles) with a trained model.
    Sample(Box<commands::sample::SampleArgs>),
    /// Restyle a BVH clip with a trained model (SDEdit or DDIM inversion), keeping its path.
    Transfer(Box<commands::transfer::TransferArgs>),
    /// Carry a BVH clip onto the model's rig (or another rig) by joint correspondence, and
    /// measure the round trip back.
    Retarget(Box<commands::retarget::RetargetArgs>),
    /// List a trained model's content and style labels.
    Labels {
        /// A run folder (or its model.smm); default: the model built into stylemotion.
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Train the frozen content and style classifiers that `eval` scores models with.
    TrainClassifiers(Box<commands::train_classifiers::TrainClassifiersArgs>),
    /// Score a model against real data: FID, recognition accuracy, diversity, multimodality, skating, jitter.
    Eval(Box<commands::eval::EvalArgs>),
    /// Style transfer over a grid of settings (method, strength, guidance, content), every
    /// setting on the same pairs: target style reached against content and motion kept.
    EvalTransfer(Box<commands::eval_transfer::EvalTransferArgs>),
}

#[derive(Subcommand)]
enum DataCommand {
    /// Clips, frames and minutes per content × style, the skeleton and any problems.
    Inspect {
        /// A dataset folder (Bandai-Namco, Xia, or BVH files with a labels.csv).
        dir: PathBuf,
        /// Also time preparing the dataset from its BVH files and loading it from the cache.
        #[arg(long)]
        timings: bool,
        #[command(flatten)]
        prep: PrepArgs,
    },
    /// Round-trip every clip through the representation and report its error; fails above the limit.
    Check {
        /// A dataset folder, or a single BVH file.
        dir: PathBuf,
        /// The largest joint position error allowed, in millimetres.
        #[arg(long, default_value_t = 1.0)]
        max_error_mm: f64,
        /// List every clip, not only the 10 with the largest error.
        #[arg(long)]
        all: bool,
        #[command(flatten)]
        prep: PrepArgs,
    },
    /// Write one clip as the model sees it (encoded and decoded on the dataset's skeleton) as BVH.
    Export {
        dir: PathBuf,
        /// The clip's name (its file name without `.bvh`).
        #[arg(long)]
        clip: String,
        /// The BVH file to write.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        prep: PrepArgs,
    },
    /// Reference values of the motion metrics on real data (foot skating, jitter, foot sliding,
    /// penetration, float, and what one real clip keeps of another of its content), per subset
    /// and split, as a Markdown table (docs/evaluation.md, "Real-data reference").
    Reference {
        dir: PathBuf,
        /// Windows (or window pairs) per set and draw.
        #[arg(short = 'n', long, default_value_t = 1000)]
        n: usize,
        /// Draws with different seeds; figures are mean ± 1.96·σ/√R.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        #[command(flatten)]
        prep: PrepArgs,
    },
}

/// Settings shared by the verbs that prepare a dataset.
#[derive(Args)]
struct PrepArgs {
    /// Folder for prepared-dataset caches (default: $STYLEMOTION_CACHE or ~/.cache/stylemotion).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Skeleton units per metre (default: known for Bandai-Namco and Xia, else estimated from the legs).
    #[arg(long)]
    units_per_metre: Option<f64>,
    /// Add left/right-mirrored copies of the training clips.
    #[arg(long)]
    mirror: bool,
}

impl PrepArgs {
    fn settings(&self) -> PrepareSettings {
        PrepareSettings { units_per_metre: self.units_per_metre, mirror: self.mirror, ..PrepareSettings::default() }
    }
}

/// `STYLEMOTION_CONV=gemm` runs the one-GEMM conv forward without Winograd's F(4, 3),
/// `STYLEMOTION_CONV=burn` burn's own conv1d instead of both and of the one-GEMM weight gradient, and
/// `STYLEMOTION_NORM=burn` burn's GroupNorm and element-wise ops instead of the fused GroupNorm
/// (docs/performance.md), so that old and new paths can be compared on whole training runs.
fn kernels_from_env() -> anyhow::Result<()> {
    use stylemotion_model::conv::{set_conv_path, ConvPath};
    use stylemotion_model::norm::{set_norm_path, NormPath};
    match std::env::var("STYLEMOTION_CONV").as_deref() {
        Err(_) | Ok("") => {}
        Ok(name) => match name.parse::<ConvPath>() {
            Ok(path) => set_conv_path(path),
            Err(_) => anyhow::bail!("STYLEMOTION_CONV must be `winograd`, `gemm` or `burn`, not `{name}`"),
        },
    }
    match std::env::var("STYLEMOTION_NORM").as_deref() {
        Err(_) | Ok("") => {}
        Ok(name) => match name.parse::<NormPath>() {
            Ok(path) => set_norm_path(path),
            Err(_) => anyhow::bail!("STYLEMOTION_NORM must be `fused` or `burn`, not `{name}`"),
        },
    }
    Ok(())
}

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    let cli = Cli::parse();
    if let Err(e) = kernels_from_env() {
        eprintln!("error: {e:#}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::View(args) => commands::view::view(&args),
        Command::Data(DataCommand::Inspect { dir, timings, prep }) => {
            commands::data::inspect(&dir, prep.cache.clone(), &prep.settings(), timings)
        }
        Command::Data(DataCommand::Check { dir, max_error_mm, all, prep }) => {
            commands::data::check(&dir, &prep.settings(), max_error_mm, all)
        }
        Command::Data(DataCommand::Export { dir, clip, out, prep }) => {
            commands::data::export(&dir, &clip, &out, prep.cache.clone(), &prep.settings())
        }
        Command::Data(DataCommand::Reference { dir, n, repeats, json, prep }) => {
            commands::data::reference(&dir, prep.cache.clone(), &prep.settings(), n, repeats, json.as_deref())
        }
        Command::Train(args) => commands::train::run(&args),
        Command::Sample(args) => commands::sample::run(&args),
        Command::Transfer(args) => commands::transfer::run(&args),
        Command::Retarget(args) => commands::retarget::run(&args),
        Command::Labels { model } => commands::sample::labels(model.as_deref()),
        Command::TrainClassifiers(args) => commands::train_classifiers::run(&args),
        Command::Eval(args) => commands::eval::run(&args),
        Command::EvalTransfer(args) => commands::eval_transfer::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", explain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error as the user reads it: the libraries' refusals do not know the command line, so the
/// flag that changes the outcome is added here.
fn explain(e: &anyhow::Error) -> String {
    use stylemotion_train::RunError;
    let hint = match e.downcast_ref::<RunError>() {
        Some(RunError::NothingToResume(_)) => "; run without --resume to start a new run there",
        Some(RunError::AlreadyHoldsRun(_)) => "; pass --resume to continue it or choose another --out",
        Some(RunError::SeedDiffers { .. }) => " (leave out --seed when resuming)",
        _ => "",
    };
    format!("{e:#}{hint}")
}

/// `stylemotion labels | head` closes stdout early: end quietly, as Unix tools do, instead of
/// panicking on the failed write (Rust ignores SIGPIPE by default; this restores the default).
fn quiet_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
