//! Helpers for driving the binary in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn snowscape() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_snowscape"));
    c.env("NO_COLOR", "1");
    c
}

/// Runs the binary with `args`, returning its output.
pub fn run(args: &[&str]) -> Output {
    snowscape().args(args).output().expect("the binary runs")
}

/// A fresh temporary folder.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temp dir")
}

/// Path of a fixture file.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// stdout and stderr as text, for assertion messages.
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
