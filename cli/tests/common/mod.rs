//! What the binary's tests share: running `dynsurf`, and a fresh scratch folder. Each test
//! file is its own crate and uses a part of it (`mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `dynsurf` binary with `args` (no backtrace on a panic, so that standard error
/// holds the message alone).
pub fn dynsurf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap_or_else(|e| panic!("cannot run dynsurf: {e}"))
}

/// An empty folder `name` under cargo's scratch folder for tests, made anew.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create the test directory");
    d
}

/// A path as the `&str` a command line takes.
pub fn text(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}
