//! The metrics log of a run: `metrics.jsonl`, one JSON object per step with the step number,
//! every loss term, the learning rate and the seconds since the run (or its resumption) started.
//!
//! On resume the lines after the checkpoint's step are dropped (they were logged after the last
//! checkpoint by the interrupted process), so the log reads as one uninterrupted run.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use crate::error::{Result, RunError};
use serde::{Deserialize, Serialize};
use stylemotion_model::StepLosses;

/// One line of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Steps completed, counting from 1.
    pub step: u64,
    /// Every loss term, as top-level fields of the JSON line.
    #[serde(flatten)]
    pub losses: StepLosses,
    /// Wall-clock seconds since this process started training.
    pub seconds: f64,
    /// The generator's learning rate of this step (absent in logs written before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lr: Option<f64>,
}

/// How many terms [`terms`] lists (the loss plot has a colour for each).
pub const TERM_COUNT: usize = 14;

/// The names and values of every loss term, in log order.
pub fn terms(l: &StepLosses) -> [(&'static str, f32); TERM_COUNT] {
    [
        ("noise", l.noise),
        ("foot", l.foot),
        ("root", l.root),
        ("vel", l.vel),
        ("acc", l.acc),
        ("adv", l.adv),
        ("disc", l.disc),
        ("position", l.position),
        ("joint_velocity", l.joint_velocity),
        ("foot_velocity", l.foot_velocity),
        ("joint_acceleration", l.joint_acceleration),
        ("planted_feet", l.planted_feet),
        ("joint_dynamics", l.joint_dynamics),
        ("total", l.total),
    ]
}

impl Record {
    pub fn new(step: u64, l: &StepLosses, seconds: f64) -> Self {
        Self { step, losses: *l, seconds, lr: None }
    }

    pub fn losses(&self) -> StepLosses {
        self.losses
    }
}

/// Reads every record of a log (an empty list when the file does not exist).
pub fn read(path: &Path) -> Result<Vec<Record>> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(RunError::io(format!("reading {}", path.display()))(e)),
    };
    let mut out = Vec::new();
    for (i, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(RunError::io(format!("reading {}", path.display())))?;
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(&line) {
            Ok(r) => out.push(r),
            // A line cut short by a kill mid-write is the last one; anything else is damage.
            Err(_) if i + 1 == count_lines(path)? => break,
            Err(e) => return Err(RunError::Metrics { path: path.to_path_buf(), line: i + 1, message: e.to_string() }),
        }
    }
    Ok(out)
}

fn count_lines(path: &Path) -> Result<usize> {
    Ok(std::fs::read_to_string(path).map_err(RunError::io(format!("reading {}", path.display())))?.lines().count())
}

/// Appends records to a log, one flushed line per step.
pub struct Log {
    file: std::fs::File,
}

impl Log {
    /// Opens `path` for a run that continues after `step` completed steps: existing records up to
    /// `step` are kept (rewritten atomically), later ones dropped. A fresh run passes 0.
    pub fn open(path: &Path, step: u64) -> Result<Self> {
        let kept: Vec<Record> = read(path)?.into_iter().filter(|r| r.step <= step).collect();
        let mut text = String::new();
        for r in &kept {
            text.push_str(&serde_json::to_string(r).expect("a record serialises"));
            text.push('\n');
        }
        crate::atomic::write_atomic(path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(RunError::io(format!("opening {}", path.display())))?;
        Ok(Self { file })
    }

    pub fn append(&mut self, record: &Record) -> Result<()> {
        let mut line = serde_json::to_string(record).expect("a record serialises");
        line.push('\n');
        self.file.write_all(line.as_bytes()).map_err(RunError::io("writing the metrics log"))?;
        self.file.flush().map_err(RunError::io("writing the metrics log"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(step: u64) -> Record {
        Record::new(step, &StepLosses { noise: step as f32, total: 1.0, ..Default::default() }, 0.5)
    }

    #[test]
    fn reopening_drops_steps_after_the_checkpoint_and_tolerates_a_cut_line() {
        let dir = std::env::temp_dir().join(format!("stylemotion-metrics-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("metrics.jsonl");
        let mut log = Log::open(&p, 0).unwrap();
        for s in 1..=5 {
            log.append(&rec(s)).unwrap();
        }
        drop(log);
        // A process killed mid-line leaves a partial last record.
        std::fs::OpenOptions::new().append(true).open(&p).unwrap().write_all(b"{\"step\":6,\"noi").unwrap();
        assert_eq!(read(&p).unwrap().len(), 5);
        let mut log = Log::open(&p, 3).unwrap();
        log.append(&rec(4)).unwrap();
        let back = read(&p).unwrap();
        assert_eq!(back.iter().map(|r| r.step).collect::<Vec<_>>(), vec![1, 2, 3, 4]);
        assert_eq!(back[1], rec(2));
        std::fs::write(&p, "not json\n{}\n").unwrap();
        assert!(read(&p).unwrap_err().to_string().contains(":1: not a metrics record"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
