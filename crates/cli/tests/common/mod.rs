//! Running the `stylemotion` binary from the CLI tests.

use std::path::Path;
use std::process::{Command, Output};

/// `stylemotion ARGS` with its dataset cache inside the test folder `d`.
pub fn run(d: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(args)
        .env("STYLEMOTION_CACHE", d.join("cache"))
        .output()
        .unwrap()
}

/// Stdout of a command that must succeed (both streams shown if it did not).
pub fn ok(o: &Output) -> String {
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "stdout:\n{out}\nstderr:\n{err}");
    out.into_owned()
}

/// Stderr of a command that must fail cleanly: a non-zero exit and no panic.
pub fn failed(o: &Output) -> String {
    assert!(!o.status.success(), "expected a failure: {}", String::from_utf8_lossy(&o.stdout));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    err
}
