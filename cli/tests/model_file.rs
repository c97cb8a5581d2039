//! `verify --model FILE` and `eval --model FILE`: a user's model file is checked through the C
//! the generator emits for it, compiled with the system C compiler; the check exercises that
//! compiled code (a planted error in it is caught), and its values are the Rust output's.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ARM: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../generated/models/two_link_arm.rs"
);

fn dynsurf(args: &[&str], cc: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dynsurf"));
    c.args(args);
    if let Some(cc) = cc {
        c.env("CC", cc);
    }
    c.output().expect("dynsurf runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynsurf-modelfile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// `dynsurf verify --model ARM --points N --out dir/report`; with `planting`, through a C
/// compiler that first applies that `sed` expression to the emitted `model.c`.
fn verify_arm(dir: &Path, points: usize, planting: Option<&str>) -> Output {
    let cc = planting.map(|expression| {
        let cc = dir.join("cc-planting");
        std::fs::write(
            &cc,
            format!(
                "#!/bin/sh\nfor a in \"$@\"; do case \"$a\" in *model.c) \
                 sed -i '{expression}' \"$a\";; esac; done\nexec cc \"$@\"\n"
            ),
        )
        .expect("write");
        assert!(
            Command::new("chmod")
                .args(["+x"])
                .arg(&cc)
                .status()
                .expect("chmod")
                .success()
        );
        cc
    });
    let out = dir.join("report");
    dynsurf(
        &[
            "verify",
            "--model",
            ARM,
            "--points",
            &points.to_string(),
            "--out",
            out.to_str().expect("utf-8"),
        ],
        cc.as_deref(),
    )
}

#[test]
fn a_model_file_verifies_through_its_compiled_c() {
    let dir = scratch("pass");
    let run = verify_arm(&dir, 100, None);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(dir.join("report/verify_two_link_arm.md").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_error_planted_in_the_compiled_c_is_caught() {
    let dir = scratch("planted");
    // Adds 1e-3 to the first entry of f in the emitted source.
    let run = verify_arm(&dir, 50, Some(r"0,/f\[0\] = /s//f[0] = 1e-3 + /"));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("failed: f_g f[0]"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sparse_value_planted_in_the_compiled_c_is_caught() {
    let dir = scratch("planted-sparse");
    // Adds 1e-3 to the first nonzero of the Jacobian's sparse form.
    let run = verify_arm(&dir, 20, Some(r"0,/J_nz\[0\] = /s//J_nz[0] = 1e-3 + /"));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("failed: dynamics_jacobian pattern, sparse != dense J["),
        "{stderr}"
    );
    let report =
        std::fs::read_to_string(dir.join("report/verify_two_link_arm.md")).expect("report");
    assert!(report.contains("## Sparsity patterns"), "{report}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_compiled_c_gives_the_values_of_the_rust_output() {
    let values = |model: &str| -> Vec<f64> {
        let run = dynsurf(
            &["eval", "--model", model, "--json", "--x", "dq1=0.4,q2=1.1"],
            None,
        );
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("json");
        v["functions"]
            .as_array()
            .expect("functions")
            .iter()
            .flat_map(|f| f["blocks"].as_array().expect("blocks").clone())
            .flat_map(|b| b["values"].as_array().expect("values").clone())
            .map(|x| x.as_f64().expect("finite"))
            .collect()
    };
    let rust = values("two_link_arm");
    let c = values(ARM);
    assert_eq!(rust.len(), c.len());
    for (k, (a, b)) in rust.iter().zip(&c).enumerate() {
        assert!(
            (a - b).abs() <= 1e-14 * a.abs().max(1.0),
            "entry {k}: Rust {a}, C {b}"
        );
    }
}

#[test]
fn a_model_file_with_an_error_names_its_line() {
    let dir = scratch("bad");
    let file = dir.join("bad.rs");
    std::fs::write(
        &file,
        "model! {\n    name = bad;\n    state z: \"1\" = 0.0;\n    der z = w;\n}\n",
    )
    .expect("write");
    let run = dynsurf(&["eval", "--model", file.to_str().expect("utf-8")], None);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("bad.rs:4:"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
