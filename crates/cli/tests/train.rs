//! `stylemotion train` end to end: a run killed with SIGKILL mid-way and resumed logs exactly
//! the losses of an uninterrupted run with the same seed.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use stylemotion_motion::synthetic::write_labelled_folder;

fn folder() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-train-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let labels = [("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud")];
    write_labelled_folder(&d.join("data"), &labels, 80).unwrap();
    d
}

fn train(d: &Path, run: &str, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_stylemotion"));
    let (data, out) = (d.join("data"), d.join(run));
    c.args(["train", "--data", data.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--preset", "tiny", "--batch", "4", "--steps", "60", "--checkpoint-every", "4", "--seed", "5"])
        .args(extra)
        .env("STYLEMOTION_CACHE", d.join("cache"));
    c
}

/// Each logged step's losses with the seconds field removed.
fn losses(run: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|mut v| {
            v.as_object_mut().unwrap().remove("seconds");
            v.to_string()
        })
        .collect()
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_losses() {
    let d = folder();
    let o = train(&d, "full", &[]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("total loss"));

    let mut child = train(&d, "split", &[]).spawn().unwrap();
    let metrics = d.join("split/metrics.jsonl");
    let start = Instant::now();
    // Kill once a checkpoint exists and some steps were logged after it (they must be dropped).
    while std::fs::read_to_string(&metrics).map_or(0, |t| t.lines().count()) < 14 {
        assert!(start.elapsed() < Duration::from_secs(120), "the run logged nothing");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run finished before the kill");
    let logged = losses(&d.join("split")).len();
    assert!(logged < 60, "{logged} steps were logged before the kill");

    let o = train(&d, "split", &["--resume"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (losses(&d.join("full")), losses(&d.join("split")));
    assert_eq!(a.len(), 60);
    assert_eq!(a, b);

    let o = train(&d, "split", &["--baseline", "gan"]).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("invalid value 'gan' for '--baseline <BASELINE>'") && e.contains("ddpm, findlay"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
