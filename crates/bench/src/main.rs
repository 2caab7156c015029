//! `stylemotion-bench`: how fast stylemotion trains, infers and samples, printed as tables, with
//! PyTorch on the same network in the same run where asked. Kept apart from the `stylemotion`
//! command line, which is for users; results and how to read them are in docs/performance.md.

mod kernels;
mod sample;
mod torch_ref;
mod train_infer;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "stylemotion-bench", version, about = "Time stylemotion's training step, inference and sampling")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    #[command(flatten)]
    TrainInfer(train_infer::BenchCommand),
    /// Milliseconds per generated clip for each sampler and batch size.
    Sample(sample::SampleBench),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::TrainInfer(command) => train_infer::run(command),
        Command::Sample(args) => sample::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
