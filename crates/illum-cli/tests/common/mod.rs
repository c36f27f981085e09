//! Helpers shared by the CLI's integration tests (each test file is its own crate and uses a
//! part of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run the `illum` binary in `dir`.
pub fn illum(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot run illum")
}

/// A fresh, empty directory for one test, named after the test file (`CARGO_CRATE_NAME`) and
/// `name`, so test binaries running side by side never share one.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "illum-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
