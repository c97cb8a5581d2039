//! `dynsurf verify`: the command writes both files, and a folder it cannot write gets no
//! partial report.

use dynsurf::results::write_verification;
use dynsurf_verify::{Model, Verification, VerifyOptions};
use std::path::PathBuf;

fn options(points: usize) -> VerifyOptions {
    VerifyOptions {
        points,
        seed: 11,
        functions: Vec::new(),
        trajectory: true,
        ..VerifyOptions::default()
    }
}

fn winged_cone() -> Model {
    match Model::builtin("winged_cone") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn an_unwritable_folder_leaves_no_partial_report() {
    let dir = scratch("unwritable");
    assert!(std::fs::create_dir_all(&dir).is_ok());
    let file = dir.join("a_file");
    assert!(std::fs::write(&file, "not a folder").is_ok());
    let mut opts = options(2);
    opts.trajectory = false;
    let report = Verification::new(winged_cone(), opts).map(|v| v.run());
    let Ok(report) = report else {
        panic!("verification")
    };
    let written = write_verification(&file.join("report"), &report);
    assert!(written.is_err());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.file_name())).collect())
        .unwrap_or_default();
    assert_eq!(left, vec![std::ffi::OsString::from("a_file")]);
}

#[test]
fn the_command_writes_both_files_and_fails_on_bad_arguments() {
    let bin = env!("CARGO_BIN_EXE_dynsurf");
    let dir = scratch("command");
    let out = std::process::Command::new(bin)
        .args([
            "verify",
            "--points",
            "3",
            "--function",
            "w1",
            "--no-trajectory",
            "--out",
        ])
        .arg(&dir)
        .output();
    let Ok(out) = out else {
        panic!("cannot run {bin}")
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.join("verify_winged_cone.md")).unwrap_or_default();
    assert!(
        md.starts_with("# Verification of `winged_cone`: PASS"),
        "{md}"
    );
    assert!(dir.join("verify_winged_cone.json").is_file());

    let bad = scratch("command_bad");
    for args in [
        vec!["verify", "--points", "0"],
        vec!["verify", "--model", "nope"],
        vec!["verify", "--function", "nope", "--points", "2"],
    ] {
        let out = std::process::Command::new(bin)
            .args(&args)
            .arg("--out")
            .arg(&bad)
            .output();
        let Ok(out) = out else {
            panic!("cannot run {bin}")
        };
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("nope") || stderr.contains("at least 1"),
            "{args:?}: {stderr}"
        );
        assert!(!bad.exists(), "{args:?} left {}", bad.display());
    }
}
