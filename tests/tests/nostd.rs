//! The generated code builds in a `no_std` crate with the math through `libm`: the fixture
//! `tests/fixtures/nostd` (a workspace of its own) uses both the `dynsurf-generated` crate
//! without `std` and the emitted file copied into it.

use dynsurf_tests::ROOT;
use std::path::Path;
use std::process::Command;

fn build_fixture(extra: &[&str]) -> std::process::Output {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = Path::new(ROOT).join("tests/fixtures/nostd/Cargo.toml");
    // A target directory of its own: the workspace's is locked by the running `cargo test`.
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).join("nostd-target");
    let output = Command::new(&cargo)
        .arg("build")
        .arg("--quiet")
        .arg("--manifest-path")
        .arg(&manifest)
        .arg("--target-dir")
        .arg(&target)
        .args(extra)
        .env_remove("RUSTFLAGS")
        .output();
    match output {
        Ok(o) => o,
        Err(e) => panic!("cannot run {cargo}: {e}"),
    }
}

#[test]
fn generated_code_builds_under_no_std_with_libm() {
    let out = build_fixture(&[]);
    assert!(
        out.status.success(),
        "the no_std fixture does not build:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Without the feature `libm` the copied file falls back on the `f64` methods of `std`,
/// which a `no_std` crate does not have: the fixture is really `no_std`.
#[test]
fn without_libm_the_no_std_fixture_lacks_the_float_methods() {
    let out = build_fixture(&["--no-default-features"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "built without libm");
    assert!(
        stderr.contains("no method named `exp` found for type `f64`"),
        "{stderr}"
    );
}
