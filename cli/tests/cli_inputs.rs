//! Hostile and careless inputs through the library and the `dynsurf` binary: sizes nobody
//! checks are refused up front, overflow and out-of-limit trims are errors, and every message
//! names the value and says each thing once.

use dynsurf_verify::gains::{CheckFile, GainError, GainQuery};
use dynsurf_verify::{Model, Verification, VerifyError, VerifyOptions};
mod common;

use common::dynsurf;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `dynsurf args`, asserts a nonzero exit, and returns standard error.
#[track_caller]
fn fails(args: &[&str]) -> String {
    let out = dynsurf(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} succeeded: {stderr}");
    stderr
}

fn dir(name: &str) -> PathBuf {
    common::scratch(&format!("inputs-{name}"))
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path.to_str().expect("utf-8 path").to_string()
}

/// `dynsurf simulate --scenario FILE --out DIR`, which must fail: standard error.
#[track_caller]
/// `simulate` of `file` into `dir/out`, which must fail (and leave no `out`).
fn simulate_fails(file: &str, dir: &Path) -> String {
    let out = dir.join("out");
    let err = fails(&[
        "simulate",
        "--scenario",
        file,
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(!out.exists(), "a refused run left {}", out.display());
    err
}

/// The names of everything under `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

const PAPER_GAINS: &str = "k2 = 3\nk3 = 3\n[network1]\ngamma = 10\n[network2]\ngamma = 10\n\
                           [network3]\ngamma = 8\n";

// --- sizes -----------------------------------------------------------------------------------

#[test]
fn simulate_refuses_a_run_of_1e7_seconds_before_allocating() {
    let d = dir("simulate-long");
    let file = write(&d, "long.toml", "duration = 1e7\n");
    let err = simulate_fails(&file, &d);
    assert!(
        err.contains(
            "`duration` = 10000000: with dt = 0.001 that is 1.000e10 plant steps; a run is \
             limited to 1e8 steps"
        ),
        "{err}"
    );
    assert_eq!(listing(&d), ["long.toml"]);
}

#[test]
fn simulate_refuses_1e30_seconds_and_a_tiny_step_over_1e9_seconds() {
    let d = dir("simulate-huge");
    let huge = write(&d, "huge.toml", "duration = 1e30\n");
    let err = simulate_fails(&huge, &d);
    assert!(err.contains("1.000e33 plant steps"), "{err}");
    let tiny = write(&d, "tiny.toml", "duration = 1e9\ndt = 1e-12\n");
    let err = simulate_fails(&tiny, &d);
    assert!(err.contains("1.000e21 plant steps"), "{err}");
}

#[test]
fn campaign_refuses_a_billion_runs_at_once() {
    let d = dir("campaign-runs");
    let out = d.join("out");
    let err = fails(&[
        "campaign",
        "--scenario",
        "xu2004",
        "--runs",
        "1000000000",
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(
        err.contains(
            "--runs 1000000000: one campaign process (a whole campaign, a shard or a merge) \
             holds at most 1000000 runs"
        ),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn campaign_caps_10000_threads_with_a_note() {
    let d = dir("campaign-threads");
    let file = write(&d, "short.toml", "duration = 0.05\n");
    let out = dynsurf(&[
        "campaign",
        "--scenario",
        &file,
        "--runs",
        "3",
        "--threads",
        "10000",
        "--out",
        d.join("out").to_str().unwrap_or(""),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("campaign: --threads 10000 capped at "),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert!(
        stdout.contains(&format!("on {} threads", cores.min(3))),
        "{stdout}"
    );
}

#[test]
fn verify_refuses_a_billion_points() {
    let options = VerifyOptions {
        points: 1_000_000_000,
        ..VerifyOptions::default()
    };
    let model = Model::builtin("winged_cone").expect("model");
    let err = Verification::new(model, options)
        .err()
        .expect("too many points");
    assert!(matches!(err, VerifyError::TooManyPoints(1_000_000_000)));
    assert!(err.is_bad_input());
    assert_eq!(
        err.to_string(),
        "--points 1000000000: a verification has at most 100000 random points (the report \
         lists every point, about 800 bytes each)"
    );
    let d = dir("verify-points");
    let out = d.join("out");
    let err = fails(&[
        "verify",
        "--points",
        "1000000000",
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(err.contains("at most 100000 random points"), "{err}");
    assert!(!out.exists());
}

fn check_error(text: &str) -> String {
    match CheckFile::from_toml(text) {
        Err(e @ GainError::Field { .. }) => e.to_string(),
        Err(e) => panic!("not a field error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn gains_check_refuses_a_gamma_of_1e4_and_1e6_entries() {
    for n in [10_000, 1_000_000] {
        let diagonal = vec!["10.0"; n].join(", ");
        let text = format!(
            "k1 = 3\n{}",
            PAPER_GAINS.replace(
                "[network1]\ngamma = 10",
                &format!("[network1]\ngamma = [{diagonal}]")
            )
        );
        assert_eq!(
            check_error(&text),
            format!(
                "network1.gamma: has {n} entries: Gamma is at most 1000x1000 (a network has at \
                 most 1000 nodes, and Gamma is held as a dense matrix)"
            )
        );
    }
    let d = dir("gains-gamma");
    let diagonal = vec!["10.0"; 10_000].join(", ");
    let file = write(
        &d,
        "big.toml",
        &format!(
            "k1 = 3\n{}",
            PAPER_GAINS.replace(
                "[network1]\ngamma = 10",
                &format!("[network1]\ngamma = [{diagonal}]")
            )
        ),
    );
    let err = fails(&["gains", "--check", &file]);
    assert!(err.contains("network1.gamma: has 10000 entries"), "{err}");
}

// --- wrong or unclear answers ----------------------------------------------------------------

#[test]
fn gains_check_with_k_1_7e308_is_an_error_not_alpha0_inf() {
    assert_eq!(
        check_error(&format!("k1 = 1.7e308\n{PAPER_GAINS}")),
        "k1: 1.7e308 is out of range: the numbers of a gain query or check are finite and at \
         most 1e100 in magnitude (so that the conditions cannot overflow)"
    );
    // The same in a query, and the limit itself is accepted.
    match GainQuery::from_toml("[gains]\nk1 = [0, 1.7e308]\n") {
        Err(e) => assert_eq!(
            e.to_string(),
            "gains.k1[1]: 1.7e308 is out of range: the numbers of a gain query or check are \
             finite and at most 1e100 in magnitude (so that the conditions cannot overflow)"
        ),
        Ok(_) => panic!("accepted"),
    }
    assert!(CheckFile::from_toml(&format!("k1 = 1e100\n{PAPER_GAINS}")).is_ok());
    let d = dir("gains-overflow");
    for k in ["1.7e308", "1.7e308\nk2 = 1.7e308"] {
        let text = format!("k1 = {k}\n{PAPER_GAINS}");
        let text = if k.contains("k2") {
            text.replacen("k2 = 3\n", "", 1)
        } else {
            text
        };
        let file = write(&d, "k.toml", &text);
        let out = dynsurf(&["gains", "--check", &file]);
        let all = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{all}");
        assert!(!all.contains("inf"), "{all}");
        assert!(all.contains("1.7e308 is out of range"), "{all}");
    }
}

#[test]
fn gains_flags_past_1e100_are_errors_too() {
    let err = fails(&[
        "gains",
        "--check",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../docs/gains/paper-settings.toml"
        ),
        "--w-star",
        "1e308,1,1",
        "--b",
        "1,1",
    ]);
    assert!(
        err.contains("--w-star: 1e308 is out of range: the numbers of a gain query or check"),
        "{err}"
    );
    let err = fails(&["gains", "--k1", "0:1.7e308"]);
    assert!(err.contains("--k1: 1.7e308 is out of range"), "{err}");
}

#[test]
fn trim_outside_the_envelope_and_the_actuator_limits_is_an_error() {
    let err = fails(&["trim", "--V", "3000", "--h", "110000"]);
    assert!(
        err.contains(
            "the trim lies outside the model's limits: V = 3000 ft/s is outside the envelope \
             [7000, 16000] ft/s; alpha = 0.716137 rad is outside the envelope [-0.05, 0.15] \
             rad; beta = 126.55656 is outside the envelope [0.05, 0.95]; beta_c = 126.55656 is \
             outside the actuator limits [0.05, 0.95]; delta_e = 0.432634 is outside the \
             actuator limits [-0.35, 0.35]"
        ),
        "{err}"
    );
}

#[test]
fn trim_of_v_0_nan_or_inf_names_what_is_violated() {
    let err = fails(&["trim", "--V", "0", "--h", "110000"]);
    assert!(
        // Every held state, in state order.
        err.contains(
            "the model is not defined at V = 0 ft/s, gamma = 0 rad, h = 110000 ft, q = 0 rad/s, \
             beta_dot = 0 1/s: gamma' = NaN there"
        ),
        "{err}"
    );
    for v in ["NaN", "inf"] {
        let err = fails(&["trim", "--V", v, "--h", "110000"]);
        assert!(
            err.contains(&format!("`V` = {v}: a trim needs finite values")),
            "{err}"
        );
    }
}

#[test]
fn trim_takes_a_negative_altitude_as_a_number() {
    let err = fails(&["trim", "--V", "15060", "--h", "-1000"]);
    assert!(
        err.contains("h = -1000 ft is outside the envelope [70000, 135000] ft"),
        "{err}"
    );
    let out = dynsurf(&["trim", "--V", "15060", "--h", "110000", "--gamma", "-0.01"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn negative_numbers_reach_their_checks_in_every_command() {
    let err = fails(&["verify", "--param-spread", "-0.1"]);
    assert!(
        err.contains("the parameter spread must be at least 0 and below 1 (got -0.1)"),
        "{err}"
    );
    let err = fails(&["gains", "--alpha0-min", "-1"]);
    assert!(
        err.contains("alpha0_min: must be a positive number (got -1)"),
        "{err}"
    );
    let err = fails(&["gains", "--k1", "-1:2"]);
    assert!(
        err.contains("gains.k1: bounds must not be negative (got [-1, 2])"),
        "{err}"
    );
    let err = fails(&["campaign", "--scenario", "xu2004", "--runs", "-5"]);
    assert!(
        err.contains("invalid value '-5' for '--runs <RUNS>'"),
        "{err}"
    );
}

#[test]
fn simulate_refuses_a_scenario_whose_trim_lies_outside_the_envelope() {
    let d = dir("simulate-trim");
    let file = write(&d, "slow.toml", "[trim]\nV = 3000.0\n");
    let err = simulate_fails(&file, &d);
    assert!(
        err.contains("trim failed: the trim lies outside the model's limits: V = 3000 ft/s"),
        "{err}"
    );
    assert_eq!(listing(&d), ["slow.toml"]);
}

#[test]
fn simulate_names_the_file_key_and_value_of_a_nan_gain() {
    let d = dir("simulate-nan");
    let file = write(&d, "nan.toml", "[dsc]\nk = [3.0, nan, 3.0]\n");
    let err = simulate_fails(&file, &d);
    assert!(
        err.contains(&format!(
            "invalid scenario file {file}: `dsc.k[1]` = NaN: must be finite"
        )),
        "{err}"
    );
}

#[test]
fn campaign_names_the_key_of_a_nan_in_the_spread_file() {
    let d = dir("campaign-nan");
    let spread = write(
        &d,
        "spread.toml",
        "lift = { distribution = \"uniform\", lo = nan, hi = 1.2 }\n",
    );
    let err = fails(&[
        "campaign",
        "--scenario",
        "xu2004",
        "--runs",
        "2",
        "--spread",
        &spread,
        "--out",
        d.join("out").to_str().unwrap_or(""),
    ]);
    assert!(
        err.contains(&format!(
            "invalid spread file {spread}: `lift.lo`: must be finite, got NaN"
        )),
        "{err}"
    );
}

#[test]
fn a_scenario_named_to_escape_the_report_folder_is_refused() {
    let d = dir("simulate-name");
    let work = d.join("work");
    std::fs::create_dir_all(&work).expect("work dir");
    let file = write(&d, "escape.toml", "name = \"../../x\"\nduration = 0.1\n");
    // Run from `work`, so that report/simulate/../../x would be `work/x`.
    let out = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(["simulate", "--scenario", &file])
        .current_dir(&work)
        .output()
        .expect("run dynsurf");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("`name` = \"../../x\": a scenario name is 1 to 100 characters"),
        "{err}"
    );
    assert!(listing(&work).is_empty(), "{:?}", listing(&work));
    let file = write(&d, "newline.toml", "name = \"a\\nb\"\nduration = 0.1\n");
    let err = fails(&["simulate", "--scenario", &file]);
    assert!(err.contains("`name` = \"a\\nb\": a scenario name"), "{err}");
}

#[test]
fn a_model_dividing_by_zero_or_of_lie_order_100000_is_a_model_error() {
    let d = dir("generate-model");
    let model = |line: &str| {
        format!(
            "model! {{\n    name = m;\n    /// a\n    state a: \"1\" = 0.0;\n    /// w\n    \
             input w: \"1\" = 0.0;\n    der a = {line};\n    /// y\n    output y: \"1\" = a;\n    \
             fn f = vector_field();\n    fn lie = lie_derivative(a, 100000);\n}}\n"
        )
    };
    let out = d.join("out.rs");
    for (name, line, expect) in [
        (
            "div.rs",
            "a / 0.0 + w",
            ":7:15: division by zero: the divisor is the constant 0, so this is never finite",
        ),
        (
            "lie.rs",
            "-a + w",
            ":11:32: the order of a Lie derivative is at most 100 (got 100000)",
        ),
    ] {
        let file = write(&d, name, &model(line));
        let err = fails(&["generate", &file, "-o", out.to_str().unwrap_or("")]);
        assert!(err.contains(&format!("{file}{expect}")), "{err}");
    }
    assert!(!out.exists());
}

// --- messages --------------------------------------------------------------------------------

#[test]
fn a_missing_file_is_named_once() {
    let err = fails(&[
        "campaign",
        "--scenario",
        "xu2004",
        "--runs",
        "2",
        "--spread",
        "/nonexistent/spread.toml",
    ]);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(
        err.contains("cannot read spread file /nonexistent/spread.toml: No such file or directory (os error 2)"),
        "{err}"
    );
    let err = fails(&[
        "generate",
        "/nonexistent/model.rs",
        "-o",
        "/nonexistent/out.rs",
    ]);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

#[test]
fn a_toml_error_on_a_33_mb_line_is_cut() {
    let d = dir("toml-line");
    let file = write(
        &d,
        "long.toml",
        &format!("dt = [{}oops]\n", "1.0, ".repeat(6_600_000)),
    );
    let err = simulate_fails(&file, &d);
    assert!(err.len() < 1000, "{} bytes of error", err.len());
    assert!(err.contains("line 1, column 33000007: "), "{err}");
}
