//! `dynsurf trim` and `dynsurf simulate` end to end.

mod common;

use common::dynsurf;

#[test]
fn trim_prints_the_reference_trim_as_json() {
    let out = dynsurf(&["trim", "--V", "15060", "--h", "110000", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let get = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    assert!((get("alpha") - 0.0312267).abs() < 1e-6);
    assert!((get("beta") - 0.176188).abs() < 1e-6);
    assert!((get("delta_e") + 0.0069454).abs() < 1e-6);
    assert!(get("residual") < 1e-12);
}

#[test]
fn simulate_writes_results_for_a_scenario_file() {
    let dir = std::env::temp_dir().join(format!("dynsurf-cli-simulate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("short.toml");
    std::fs::write(
        &file,
        "duration = 2.0\ndt = 0.002\n[disturbance]\nenabled = true\n",
    )
    .expect("write");
    let out_dir = dir.join("out");
    let out = dynsurf(&[
        "simulate",
        "--scenario",
        file.to_str().unwrap_or_default(),
        "--controller",
        "dsc-plain",
        "--out",
        out_dir.to_str().unwrap_or_default(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["scenario"], "short");
    assert_eq!(v["controller"], "dsc-plain");
    assert_eq!(v["run"]["complete"], true);
    for f in [
        "timeseries.csv",
        "summary.json",
        "responses.svg",
        "comparison.svg",
        "internals.svg",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    // The plots name what they draw, with units: the commands beside the outputs, the
    // three controllers' surface errors and the DSC's network weights.
    let svg = |f: &str| std::fs::read_to_string(out_dir.join(f)).expect("svg");
    let comparison = svg("comparison.svg");
    for text in [
        "prefiltered command",
        "raw step command",
        "input limit",
        "dsc-plain",
        "feedback-linearization",
        "V error (ft/s)",
        "alpha (deg)",
        "beta_c (1)",
        "beta_c (limits 0.05 to 0.95)",
    ] {
        assert!(comparison.contains(text), "comparison.svg lacks {text:?}");
    }
    let internals = svg("internals.svg");
    for text in [
        "surface error w1 of V",
        "w1_V (ft/s)",
        "w2_h_dot (ft/s^2)",
        "w3_h_dot (ft/s^3)",
        "network 1 weight norm (the others: no networks)",
        "|W1|_F (ft/s^2)",
        "|W3|_F (ft/s^4)",
        "feedback-linearization",
    ] {
        assert!(internals.contains(text), "internals.svg lacks {text:?}");
    }
    // Each controller's time series beside it; the chosen one's is timeseries.csv.
    for c in ["dsc", "dsc-plain", "feedback-linearization"] {
        assert!(out_dir.join(format!("timeseries-{c}.csv")).is_file(), "{c}");
    }
    assert_eq!(
        std::fs::read(out_dir.join("timeseries.csv")).expect("csv"),
        std::fs::read(out_dir.join("timeseries-dsc-plain.csv")).expect("csv")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_names_an_unknown_field() {
    let dir = std::env::temp_dir().join(format!("dynsurf-cli-unknown-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[uncertainty]\nlfit = 0.8\n").expect("write");
    let out = dynsurf(&[
        "simulate",
        "--scenario",
        file.to_str().unwrap_or_default(),
        "--out",
        dir.to_str().unwrap_or_default(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "invalid scenario file {}: [uncertainty]: `lfit` is not a parameter of model \
             winged_cone (valid keys: m, I_yy,",
            file.display()
        )),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
