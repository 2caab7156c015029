//! Running `bench/torch_reference.py` (the same network in PyTorch) from `stylemotion bench`.
//!
//! The script gets the preset's `ModelConfig` as JSON, builds the same network from it, checks
//! that its parameter counts equal ours, and prints one JSON line with its step times.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use stylemotion_model::ModelConfig;

/// Debian's interpreter, whose `python3-torch` package is the reference.
const PYTHON: &str = "/usr/bin/python3";

pub struct TorchReference {
    pub python: PathBuf,
    pub script: PathBuf,
    pub version: String,
}

/// What the script measured.
pub struct TorchRun {
    /// Model and discriminator parameters.
    pub params: (usize, usize),
    pub times_ms: Vec<f64>,
}

/// Why the reference cannot run on this machine (no interpreter, no torch, no script).
#[derive(Debug)]
pub struct Unavailable(pub String);

impl std::fmt::Display for Unavailable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl TorchReference {
    /// The reference, when it can run here.
    pub fn find(script: &Path) -> Result<Self, Unavailable> {
        let python = PathBuf::from(PYTHON);
        if !script.is_file() {
            return Err(Unavailable(format!("no reference script at {}", script.display())));
        }
        let probe = Command::new(&python).args(["-c", "import torch; print(torch.__version__)"]).output();
        let version = match probe {
            Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).trim().to_string(),
            Ok(_) => {
                return Err(Unavailable(format!(
                    "{PYTHON} cannot import torch (install Debian's python3-torch: apt-get install -y python3-torch)"
                )))
            }
            Err(e) => return Err(Unavailable(format!("cannot run {PYTHON}: {e}"))),
        };
        Ok(Self { python, script: script.to_path_buf(), version })
    }

    /// Times `mode` (`train` or `infer`) of `config` at `batch` on `threads` threads; fails when
    /// the parameter counts differ from `expect` (model, discriminator), i.e. when the two
    /// networks are not the same.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        config: &ModelConfig,
        mode: &str,
        batch: usize,
        threads: usize,
        steps: usize,
        warmup: usize,
        expect: (usize, usize),
    ) -> Result<TorchRun> {
        let path = std::env::temp_dir().join(format!("stylemotion-bench-{}.json", std::process::id()));
        std::fs::write(&path, serde_json::to_string(config)?).with_context(|| format!("writing {}", path.display()))?;
        let mut cmd = Command::new(&self.python);
        cmd.arg(&self.script).arg("--config").arg(&path).args(["--mode", mode]);
        for (flag, value) in [("--batch", batch), ("--steps", steps), ("--warmup", warmup), ("--threads", threads)] {
            cmd.arg(flag).arg(value.to_string());
        }
        cmd.arg("--expect-params").arg(expect.0.to_string());
        if mode == "train" {
            cmd.arg("--expect-disc-params").arg(expect.1.to_string());
        }
        let threads = threads.to_string();
        cmd.env("OMP_NUM_THREADS", &threads).env("MKL_NUM_THREADS", &threads);
        let out = cmd.output().with_context(|| format!("running {}", self.script.display()));
        let _ = std::fs::remove_file(&path);
        let out = out?;
        if !out.status.success() {
            bail!("the PyTorch reference failed: {}", String::from_utf8_lossy(&out.stderr).trim());
        }
        let stdout = String::from_utf8_lossy(&out.stdout);
        let line = stdout.lines().last().context("the PyTorch reference printed nothing")?;
        parse(line)
    }
}

fn parse(line: &str) -> Result<TorchRun> {
    let v: serde_json::Value = serde_json::from_str(line).context("the PyTorch reference's output")?;
    let count = |k: &str| v[k].as_u64().map(|n| n as usize).with_context(|| format!("no `{k}` in {line}"));
    let times_ms = v["times_ms"]
        .as_array()
        .with_context(|| format!("no `times_ms` in {line}"))?
        .iter()
        .map(|t| t.as_f64().context("a time that is not a number"))
        .collect::<Result<Vec<_>>>()?;
    Ok(TorchRun { params: (count("params")?, count("disc_params")?), times_ms })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_script_output() {
        let run = parse(r#"{"torch": "1.13.0a0", "params": 10, "disc_params": 3, "times_ms": [1.5, 2.0]}"#).unwrap();
        assert_eq!(run.params, (10, 3));
        assert_eq!(run.times_ms, vec![1.5, 2.0]);
        assert!(parse(r#"{"params": 10}"#).is_err());
    }
}
