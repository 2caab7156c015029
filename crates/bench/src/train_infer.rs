//! `stylemotion-bench train` and `infer`: the time of one training step (`Trainer::step`:
//! forward, every loss, backward, both Adam updates, EMA) and of a no-grad forward, per preset,
//! next to the same network in PyTorch (`bench/torch_reference.py`, run by Debian's
//! `python3-torch` through `/usr/bin/python3`) measured in the same run.
//!
//! Sizes are Bandai-Namco's (`stylemotion_data::sizes::BANDAI_NAMCO`), with 4 root and 4
//! contact channels and 32-frame windows. Inputs are synthetic (normal noise, random contacts and labels);
//! the time does not depend on the values. Each figure is the median of `steps` after `warmup`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Result};
use burn::prelude::*;
use burn::tensor::Distribution;
use clap::{Args, Subcommand};
use stylemotion_data::sizes::BANDAI_NAMCO;
use stylemotion_model::conv::ConvPath;
use stylemotion_model::norm::NormPath;
use stylemotion_model::{seeded_module, Batch, Model, ModelConfig, SplitMix64, Trainer};
use stylemotion_preview::table::Table;

use crate::kernels::Kernels;
use crate::torch_ref::{TorchReference, TorchRun};

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Milliseconds per training step, ours and PyTorch's.
    Train {
        /// Presets to time, comma-separated (tiny, cpu, paper).
        #[arg(long, value_delimiter = ',', default_value = "tiny,cpu")]
        presets: Vec<String>,
        /// Windows per batch, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "128")]
        batch: Vec<usize>,
        /// Also time each phase of our step (forward, D step, G losses + backward + Adam, EMA),
        /// unsharded.
        #[arg(long)]
        phases: bool,
        /// Shard counts, comma-separated, each in its own rows: the batch cut into that many
        /// shards whose forward and backward passes run in parallel (1: the whole batch at once).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        shards: Vec<usize>,
        #[command(flatten)]
        common: Common,
    },
    /// Milliseconds per no-grad forward pass, ours and PyTorch's.
    Infer {
        #[arg(long, value_delimiter = ',', default_value = "cpu")]
        presets: Vec<String>,
        /// Batch sizes, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,64")]
        batches: Vec<usize>,
        #[command(flatten)]
        common: Common,
    },
}

#[derive(Args)]
pub struct Common {
    /// Timed steps per row (the median is reported).
    #[arg(long, default_value_t = 5)]
    steps: usize,
    /// Untimed steps before them.
    #[arg(long, default_value_t = 2)]
    warmup: usize,
    /// Also run the PyTorch reference (needs Debian's python3-torch).
    #[arg(long)]
    torch: bool,
    /// The reference script.
    #[arg(long, default_value_os_t = default_script())]
    torch_script: PathBuf,
    /// Thread counts, comma-separated, each in its own rows, for both sides: a rayon pool of that
    /// size for burn/flex and PyTorch's intra-op pool.
    #[arg(long, value_delimiter = ',', default_values_t = [cores()])]
    threads: Vec<usize>,
    /// Convolution paths to time, comma-separated, each in its own rows: `winograd` (F(4, 3)
    /// forward where it applies, the one-GEMM weight gradient; what training uses), `gemm` (the
    /// one-GEMM forward everywhere) and `burn` (burn's Conv1d as it is).
    #[arg(long, value_delimiter = ',', default_value = "winograd")]
    conv: Vec<ConvPath>,
    /// GroupNorm paths to time, comma-separated, each in its own rows: `fused` (GroupNorm, scale,
    /// shift and SiLU as one op with its own backward; what training uses) and `burn` (burn's
    /// GroupNorm and separate element-wise ops).
    #[arg(long, value_delimiter = ',', default_value = "fused")]
    norm: Vec<NormPath>,
}

/// A rayon pool of `threads` threads: flex's parallel loops and its GEMMs run on the pool they are
/// called from.
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    Ok(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?)
}

fn default_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/torch_reference.py")
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

pub fn run(command: BenchCommand) -> Result<()> {
    let result = match command {
        BenchCommand::Train { presets, batch, phases, shards, common } => {
            train(&presets, &batch, &shards, phases, &common)
        }
        BenchCommand::Infer { presets, batches, common } => infer(&presets, &batches, &common),
    };
    Kernels::DEFAULT.select();
    result
}

fn config(preset: &str) -> Result<ModelConfig> {
    let sizes = BANDAI_NAMCO;
    ModelConfig::preset(preset, sizes.rotation_channels, sizes.contents, sizes.styles).map_err(anyhow::Error::msg)
}

/// The reference, or `None` (and why, on stderr) when it was not asked for or cannot run.
fn reference(common: &Common) -> Result<Option<TorchReference>> {
    if !common.torch {
        return Ok(None);
    }
    match TorchReference::find(&common.torch_script) {
        Ok(reference) => Ok(Some(reference)),
        Err(why) => {
            eprintln!("PyTorch reference skipped: {why}; printing ours only");
            Ok(None)
        }
    }
}

fn header(reference: &Option<TorchReference>, common: &Common) {
    println!("CPU: {}, {} cores; load average {}", cpu_model(), cores(), load_average());
    let threads: Vec<String> = common.threads.iter().map(usize::to_string).collect();
    println!("threads: {} (each row's count for burn/flex and for PyTorch)", threads.join(", "));
    if let Some(r) = reference {
        println!("PyTorch {} ({})", r.version, r.python.display());
    }
    println!("median of {} steps after {} warm-up steps\n", common.steps, common.warmup);
}

/// `ours ms` and `torch ms` are medians; `ours min` is the fastest step, the figure that
/// other work on a shared machine can only make slower.
const COLUMNS: [&str; 10] = [
    "preset",
    "kernels",
    "threads",
    "params (ours)",
    "params (torch)",
    "batch",
    "ours ms",
    "ours min",
    "torch ms",
    "ours/torch",
];

fn train(presets: &[String], batches: &[usize], shard_counts: &[usize], phases: bool, common: &Common) -> Result<()> {
    let rows = Kernels::every(&common.conv, &common.norm);
    if shard_counts.contains(&0) {
        bail!("--shards must be at least 1");
    }
    let reference = reference(common)?;
    header(&reference, common);
    let mut columns = COLUMNS.to_vec();
    columns.insert(3, "shards");
    let mut table = Table::new(columns);
    let mut phase_table = Table::new([
        "preset",
        "kernels",
        "threads",
        "batch",
        "forward",
        "D step",
        "G losses+backward+Adam+EMA",
        "EMA alone",
    ]);
    for preset in presets {
        let config = config(preset)?;
        for &batch in batches {
            // Every row of this preset and batch takes its steps in turn, one step each per
            // round, so that a busier or quieter minute of the machine falls on all of them alike.
            let mut specs = Vec::new();
            for &threads in &common.threads {
                for &kernels in &rows {
                    for &shards in shard_counts {
                        specs.push(TrainRow { threads, kernels, shards });
                    }
                }
            }
            let measured = ours_train_interleaved(&config, batch, &specs, common)?;
            let mut torch: Vec<(usize, TorchRun)> = Vec::new();
            for (spec, ours) in specs.iter().zip(&measured) {
                let name = spec.kernels.name();
                let (threads, shards) = (spec.threads, spec.shards);
                eprintln!(
                    "{preset} train b{batch} {threads} threads {name} {shards} shards: ours {}",
                    spread(&ours.times)
                );
                // PyTorch runs once per preset, batch and thread count; every row of ours is set
                // against it.
                if let Some(r) = reference.as_ref().filter(|_| !torch.iter().any(|(t, _)| *t == threads)) {
                    let t = r.run(&config, "train", batch, threads, common.steps, common.warmup, ours.params)?;
                    eprintln!("{preset} train b{batch} {threads} threads: torch {}", spread(&t.times_ms));
                    torch.push((threads, t));
                }
                let theirs = torch.iter().find(|(t, _)| *t == threads).map(|(_, run)| run);
                let mut cells = row(preset, &name, threads, ours, theirs, batch);
                cells.insert(3, shards.to_string());
                table.row(cells);
            }
            if phases {
                for &threads in &common.threads {
                    let pool = pool(threads)?;
                    for &kernels in &rows {
                        kernels.select();
                        let p = pool.install(|| ours_phases(&config, batch, common))?;
                        phase_table.row([
                            preset.clone(),
                            kernels.name(),
                            threads.to_string(),
                            batch.to_string(),
                            ms(p[0]),
                            ms(p[1]),
                            ms(p[2]),
                            ms(p[3]),
                        ]);
                    }
                }
            }
        }
    }
    print!("{}", table.render());
    if phases {
        println!("\nour step by phase, ms (median of each phase over the timed steps)");
        print!("{}", phase_table.render());
    }
    Ok(())
}

fn infer(presets: &[String], batches: &[usize], common: &Common) -> Result<()> {
    let rows = Kernels::every(&common.conv, &common.norm);
    let reference = reference(common)?;
    header(&reference, common);
    let mut table = Table::new(COLUMNS);
    for preset in presets {
        let config = config(preset)?;
        for &batch in batches {
            for &threads in &common.threads {
                let pool = pool(threads)?;
                let mut torch = None;
                for &kernels in &rows {
                    kernels.select();
                    let ours = pool.install(|| ours_infer(&config, batch, common))?;
                    let name = kernels.name();
                    eprintln!("{preset} infer b{batch} {threads} threads {name}: ours {}", spread(&ours.times));
                    if torch.is_none() {
                        if let Some(r) = &reference {
                            // The script builds the discriminator too; inference uses the model alone.
                            let t =
                                r.run(&config, "infer", batch, threads, common.steps, common.warmup, ours.params)?;
                            eprintln!("{preset} infer b{batch} {threads} threads: torch {}", spread(&t.times_ms));
                            torch = Some(TorchRun { params: (t.params.0, 0), ..t });
                        }
                    }
                    table.row(row(preset, &name, threads, &ours, torch.as_ref(), batch));
                }
            }
        }
    }
    print!("{}", table.render());
    Ok(())
}

/// Our side of one row: parameter counts (model, discriminator) and step times in ms.
struct Measured {
    params: (usize, usize),
    times: Vec<f64>,
}

fn row(
    preset: &str,
    kernels: &str,
    threads: usize,
    ours: &Measured,
    torch: Option<&TorchRun>,
    batch: usize,
) -> Vec<String> {
    let params = |(m, d): (usize, usize)| if d == 0 { m.to_string() } else { format!("{m} + {d}") };
    let ours_ms = median(&ours.times);
    let (torch_params, torch_ms, ratio) = match torch {
        Some(t) => {
            let t_ms = median(&t.times_ms);
            (params(t.params), ms(t_ms), format!("{:.2}", ours_ms / t_ms))
        }
        None => (String::new(), String::new(), String::new()),
    };
    vec![
        preset.to_string(),
        kernels.to_string(),
        threads.to_string(),
        params(ours.params),
        torch_params,
        batch.to_string(),
        ms(ours_ms),
        ms(ours.times.iter().copied().fold(f64::INFINITY, f64::min)),
        torch_ms,
        ratio,
    ]
}

fn steps_of(common: &Common) -> Result<usize> {
    if common.steps == 0 {
        bail!("--steps must be at least 1");
    }
    Ok(common.warmup + common.steps)
}

/// A synthetic batch with Bandai-Namco's sizes on `device`.
fn random_batch(config: &ModelConfig, b: usize, device: &Device, rng: &mut SplitMix64) -> Batch {
    let frames = config.network.window;
    let normal = |c: usize| Tensor::<3>::random([b, c, frames], Distribution::Normal(0.0, 1.0), device);
    let contacts = Tensor::<3>::random([b, config.network.n_contact, frames], Distribution::Bernoulli(0.5), device);
    let content = (0..b).map(|_| rng.below(config.network.n_contents)).collect();
    let style = (0..b).map(|_| rng.below(config.network.n_styles)).collect();
    Batch::with_random_noise(
        config,
        normal(config.network.n_rot),
        normal(config.network.n_root),
        contacts,
        content,
        style,
        rng,
    )
}

/// One row of `bench train`: the thread count, the kernels and the shards of a step.
#[derive(Clone, Copy)]
struct TrainRow {
    threads: usize,
    kernels: Kernels,
    shards: usize,
}

/// Each row's step times, the rows taking their steps in turn (round-robin).
fn ours_train_interleaved(
    config: &ModelConfig,
    batch: usize,
    rows: &[TrainRow],
    common: &Common,
) -> Result<Vec<Measured>> {
    let total = steps_of(common)?;
    let device = Device::flex().autodiff();
    struct Running {
        trainer: Trainer,
        pool: rayon::ThreadPool,
        rng: SplitMix64,
        times: Vec<f64>,
    }
    let mut running = rows
        .iter()
        .map(|row| {
            let mut trainer = Trainer::new(config, &device, 1);
            trainer.body = Some(stylemotion_model::Body::chain(config.network.n_rot));
            trainer.shards = row.shards;
            Ok(Running { trainer, pool: pool(row.threads)?, rng: SplitMix64::new(2), times: Vec::new() })
        })
        .collect::<Result<Vec<_>>>()?;
    for round in 0..total {
        for (row, run) in rows.iter().zip(&mut running) {
            row.kernels.select();
            let data = random_batch(config, batch, &device, &mut run.rng);
            let (trainer, rng) = (&mut run.trainer, &mut run.rng);
            let (elapsed, losses) = run.pool.install(|| {
                let start = Instant::now();
                // Every loss is read back inside the step, and flex runs eagerly.
                let losses = trainer.step(&data, rng);
                (start.elapsed().as_secs_f64() * 1e3, losses)
            });
            if !losses.total.is_finite() {
                bail!("{losses:?}: the loss is not finite");
            }
            if round >= common.warmup {
                run.times.push(elapsed);
            }
        }
    }
    Ok(running
        .into_iter()
        .map(|run| Measured {
            params: (run.trainer.model.num_params(), run.trainer.disc.as_ref().map_or(0, |d| d.num_params())),
            times: run.times,
        })
        .collect())
}

/// Medians of forward (`predict`), the D step, the generator step (losses, backward, Adam,
/// EMA) and a separate EMA update, over the timed steps.
fn ours_phases(config: &ModelConfig, batch: usize, common: &Common) -> Result<[f64; 4]> {
    let total = steps_of(common)?;
    let device = Device::flex().autodiff();
    let mut trainer = Trainer::new(config, &device, 1);
    trainer.body = Some(stylemotion_model::Body::chain(config.network.n_rot));
    let mut rng = SplitMix64::new(2);
    let mut phases: [Vec<f64>; 4] = Default::default();
    for i in 0..total {
        let batch = random_batch(config, batch, &device, &mut rng);
        let mut clock = Instant::now();
        let mut lap = || {
            let now = Instant::now();
            let ms = (now - clock).as_secs_f64() * 1e3;
            clock = now;
            ms
        };
        let (content, style) = stylemotion_model::step::drop_conditions(config, &batch.content, &batch.style, &mut rng);
        let prediction = trainer.predict(&batch, &content, &style);
        let _ = prediction.x0_hat.clone().sum().into_scalar::<f32>();
        let forward = lap();
        trainer.disc_step(&prediction, &batch);
        let disc = lap();
        trainer.generator_step(prediction, &batch);
        let generator = lap();
        let model = trainer.model.clone();
        trainer.ema.update(&model);
        let ema = lap();
        if i >= common.warmup {
            for (v, t) in phases.iter_mut().zip([forward, disc, generator, ema]) {
                v.push(t);
            }
        }
    }
    Ok(phases.map(|v| median(&v)))
}

fn ours_infer(config: &ModelConfig, batch: usize, common: &Common) -> Result<Measured> {
    let total = steps_of(common)?;
    let device = Device::flex();
    let model = seeded_module(&device, 1, || Model::new(config, &device));
    let mut rng = SplitMix64::new(2);
    let ints = |v: Vec<usize>| {
        let v: Vec<i64> = v.into_iter().map(|x| x as i64).collect();
        Tensor::<1, Int>::from_ints(v.as_slice(), &device)
    };
    let mut times = Vec::new();
    for i in 0..total {
        let x_t = Tensor::<3>::random(
            [batch, config.network.n_rot, config.network.window],
            Distribution::Normal(0.0, 1.0),
            &device,
        );
        let t = ints((0..batch).map(|_| rng.below(config.network.diffusion.steps)).collect());
        let content = ints((0..batch).map(|_| rng.below(config.network.n_contents)).collect());
        let style = ints((0..batch).map(|_| rng.below(config.network.n_styles)).collect());
        let start = Instant::now();
        let out = model.forward(x_t, t, content, style);
        let _ = out.pred.sum().into_scalar::<f32>();
        let elapsed = start.elapsed().as_secs_f64() * 1e3;
        if i >= common.warmup {
            times.push(elapsed);
        }
    }
    Ok(Measured { params: (model.num_params(), 0), times })
}

pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn ms(value: f64) -> String {
    if value < 10.0 {
        format!("{value:.2}")
    } else {
        format!("{value:.1}")
    }
}

fn spread(times: &[f64]) -> String {
    let all: Vec<String> = times.iter().map(|t| format!("{t:.1}")).collect();
    format!("median {} ms of [{}]", ms(median(times)), all.join(", "))
}

/// The 1-minute load average: other work on the machine skews every figure.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn presets_have_bandai_namco_sizes() {
        let c = config("cpu").unwrap();
        assert_eq!(
            (
                c.network.n_rot,
                c.network.n_root,
                c.network.n_contact,
                c.network.n_contents,
                c.network.n_styles,
                c.network.window
            ),
            (126, 4, 4, 21, 19, 32)
        );
        assert!(config("huge").is_err());
    }
}
