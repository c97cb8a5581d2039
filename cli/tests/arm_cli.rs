//! The models other than the winged cone through the binary: `--model` on trim, simulate,
//! campaign and stability, its exact-text errors, the two-link arm's runs writing what they
//! say, and the quadruple tank, a model file with no Rust written for it.

mod common;

use common::{dynsurf, text};
use std::path::PathBuf;

/// Runs `dynsurf args`, which must exit with 2 (bad input): standard error.
#[track_caller]
fn refused(args: &[&str]) -> String {
    let out = dynsurf(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    assert!(out.stdout.is_empty(), "{args:?}");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `dynsurf args`, which must succeed: standard output.
#[track_caller]
fn succeeds(args: &[&str]) -> String {
    let out = dynsurf(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn dir(name: &str) -> PathBuf {
    common::scratch(&format!("arm-{name}"))
}

#[test]
fn an_unknown_model_is_refused_by_every_command_with_the_known_ones() {
    let d = dir("unknown");
    let out = d.join("out");
    let expected = "error: unknown model `toy` (models with a controller: winged_cone, quadruple_tank, two_link_arm)\n";
    for args in [
        vec!["trim", "--model", "toy", "--x", "V=15060,h=110000"],
        vec![
            "simulate",
            "--model",
            "toy",
            "--scenario",
            "xu2004",
            "-o",
            text(&out),
        ],
        vec![
            "campaign",
            "--model",
            "toy",
            "--scenario",
            "xu2004",
            "--runs",
            "2",
            "-o",
            text(&out),
        ],
    ] {
        assert_eq!(refused(&args), expected, "{args:?}");
    }
    assert!(!out.exists(), "a refused run wrote {}", out.display());
}

#[test]
fn a_built_in_scenario_of_another_model_and_a_wrong_gain_list_are_named() {
    let d = dir("mismatch");
    let out = d.join("out");
    assert_eq!(
        refused(&[
            "simulate",
            "--model",
            "winged_cone",
            "--scenario",
            "arm-step",
            "-o",
            text(&out)
        ]),
        "error: built-in scenario `arm-step` is for model two_link_arm, not winged_cone (give \
         --model two_link_arm, or a scenario of winged_cone: xu2004, xu2004-dist, xu2004-unc, \
         xu2004-dist-unc, paper, paper-dist, paper-unc, paper-dist-unc)\n"
    );
    assert_eq!(
        refused(&[
            "campaign",
            "--model",
            "two_link_arm",
            "--scenario",
            "xu2004",
            "--runs",
            "2",
            "-o",
            text(&out)
        ]),
        "error: built-in scenario `xu2004` is for model winged_cone, not two_link_arm (give \
         --model winged_cone, or a scenario of two_link_arm: arm-step, arm-step-dist, \
         arm-step-unc, arm-step-dist-unc, step, step-dist)\n"
    );
    // The winged cone's three gains in a file for the arm, whose relative degree is 2.
    let file = d.join("three.toml");
    std::fs::write(&file, "[dsc]\nk = [3.0, 3.0, 3.0]\n").expect("write");
    assert_eq!(
        refused(&[
            "simulate",
            "--model",
            "two_link_arm",
            "--scenario",
            text(&file),
            "-o",
            text(&out)
        ]),
        "error: invalid scenario `three`: `dsc.k` has 3 entries, but model two_link_arm has \
         relative degree 2, so it takes 2 (one gain per step)\n"
    );
    std::fs::write(&file, "[dsc]\ntau = [0.01, 0.01]\n").expect("write");
    assert_eq!(
        refused(&[
            "campaign",
            "--model",
            "two_link_arm",
            "--scenario",
            text(&file),
            "--runs",
            "2",
            "-o",
            text(&out)
        ]),
        "error: invalid scenario `three`: `dsc.tau` has 2 entries, but model two_link_arm has \
         relative degree 2, so it takes 1 (one filter per step after the first)\n"
    );
    // And the arm's two gains for the winged cone.
    std::fs::write(&file, "[dsc]\neps = [0.1, 0.1]\n").expect("write");
    assert_eq!(
        refused(&["simulate", "--scenario", text(&file), "-o", text(&out)]),
        "error: invalid scenario `three`: `dsc.eps` has 2 entries, but model winged_cone has \
         relative degree 3, so it takes 3 (one robust bound per step)\n"
    );
    assert!(!out.exists(), "a refused run wrote {}", out.display());
}

#[test]
fn the_arm_trims_to_its_gravity_torques() {
    let json = succeeds(&[
        "trim",
        "--model",
        "two_link_arm",
        "--x",
        "q1=0.3,q2=0.6",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["model"], "two_link_arm");
    let nominal = dynsurf_generated::two_link_arm::U_NOMINAL;
    for (k, name) in ["tau1", "tau2"].into_iter().enumerate() {
        let tau = v[name].as_f64().expect(name);
        assert!(
            (tau - nominal[k]).abs() < 1e-9,
            "{name} {tau} vs {}",
            nominal[k]
        );
    }
    assert!(v["residual"].as_f64().expect("residual") < 1e-12, "{v}");
    assert_eq!(v["dq1"], 0.0);
    // At q1 = pi/2, q2 = 0 the arm stands upright: gravity needs no torque.
    let up = succeeds(&[
        "trim",
        "--model",
        "two_link_arm",
        "--x",
        "q1=1.5707963267948966,q2=0",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&up).expect("json");
    assert!(v["tau1"].as_f64().expect("tau1").abs() < 1e-9, "{v}");
    // q1 and q2 are the operating point: the trim needs them.
    assert_eq!(
        refused(&["trim", "--model", "two_link_arm", "--x", "q1=0.3"]),
        "error: the trim needs `q2`: give --x q1=...,q2=...\n"
    );
    assert_eq!(
        refused(&["trim", "--model", "two_link_arm", "--V", "15060"]),
        "error: --V is not a state the trim of two_link_arm holds (it holds q1, q2, dq1, dq2); \
         give --x\n"
    );
}

#[test]
fn an_arm_simulation_writes_what_it_says() {
    let d = dir("simulate");
    let out = d.join("out");
    // The model from the built-in scenario's name.
    let stdout = succeeds(&[
        "simulate",
        "--scenario",
        "arm-step-dist",
        "--controller",
        "feedback-linearization",
        "-o",
        text(&out),
    ]);
    assert!(
        stdout.starts_with("dsc on arm-step-dist: complete\n"),
        "{stdout}"
    );
    let files = [
        "timeseries.csv",
        "timeseries-dsc.csv",
        "timeseries-dsc-plain.csv",
        "timeseries-feedback-linearization.csv",
        "summary.json",
        "responses.svg",
        "comparison.svg",
        "internals.svg",
    ];
    let wrote = stdout.lines().last().expect("a last line");
    for f in files {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for f in ["timeseries.csv", "summary.json", "responses.svg"] {
        assert!(wrote.contains(text(&out.join(f))), "{wrote}");
    }
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).expect("csv");
    let header = csv.lines().next().expect("a header");
    assert!(header.starts_with("t,q1,q2,dq1,dq2,"), "{header}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("json"))
            .expect("json");
    assert_eq!(summary["controller"], "feedback-linearization");
    let channels = summary["run"]["channels"].as_array().expect("channels");
    assert_eq!(channels.len(), 2);
    for c in channels {
        // Tracked within 0.015 rad throughout (runtime/tests/arm.rs holds every controller
        // and scenario to this).
        assert!(c["max_error"].as_f64().expect("max") < 0.015, "{c}");
    }
    let svg = std::fs::read_to_string(out.join("responses.svg")).expect("svg");
    assert!(
        svg.contains("shoulder torque disturbance"),
        "the legend names the arm's disturbance"
    );

    // A file of a few keys for the arm takes every other key from `arm-step`.
    let file = d.join("short.toml");
    std::fs::write(&file, "duration = 1.5\n[trim]\nq1 = 0.2\nq2 = 0.5\n").expect("write");
    let short = d.join("short");
    let json = succeeds(&[
        "simulate",
        "--model",
        "two_link_arm",
        "--scenario",
        text(&file),
        "-o",
        text(&short),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["run"]["complete"], true, "{v}");
    assert_eq!(v["settings"]["duration"], 1.5);
    assert_eq!(v["settings"]["dsc"]["k"], serde_json::json!([15.0, 15.0]));
    assert_eq!(v["settings"]["feedback"]["lambda"], 15.0);
}

#[test]
fn an_arm_campaign_writes_its_files_and_its_worst_cases_rerun() {
    let d = dir("campaign");
    let out = d.join("out");
    let stdout = succeeds(&[
        "campaign",
        "--model",
        "two_link_arm",
        "--scenario",
        "arm-step-dist",
        "--runs",
        "6",
        "--seed",
        "5",
        "--worst",
        "2",
        "--threads",
        "1",
        "-o",
        text(&out),
    ]);
    assert!(
        stdout.starts_with("campaign on arm-step-dist (dsc, seed 5): 6 of 6 runs"),
        "{stdout}"
    );
    assert!(stdout.contains("success rate 100.0 % (6 of 6)"), "{stdout}");
    for f in [
        "summary.json",
        "runs.csv",
        "histograms.svg",
        "parameters.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let runs = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    assert_eq!(runs.lines().count(), 7);
    let header = runs.lines().next().expect("a header");
    assert!(
        header.starts_with("run,success,diverged,severity,m1,m2,lc1,lc2,I1,I2,q1_rms_error"),
        "{header}"
    );
    let worst: Vec<PathBuf> = std::fs::read_dir(out.join("worst"))
        .expect("worst")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(worst.len(), 2);
    // Each worst case reruns alone by the command its file and the output name.
    let file = std::fs::read_to_string(&worst[0]).expect("worst file");
    let command = file
        .lines()
        .find_map(|l| l.strip_prefix("# Rerun alone: "))
        .expect("a rerun line");
    assert!(stdout.contains(command), "{command}");
    let args: Vec<&str> = command.split(' ').skip(1).collect();
    assert_eq!(&args[..3], ["simulate", "--model", "two_link_arm"]);
    let rerun = d.join("rerun");
    let mut args = args;
    args.extend(["-o", text(&rerun), "--json"]);
    let json = succeeds(&args);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["run"]["complete"], true, "{v}");
}

/// The quadruple tank (`generated/models/quadruple_tank.rs`, relative degree 1) was added as a
/// model file alone: every control command takes it by name, with its `step` scenarios.
#[test]
fn a_model_file_alone_is_trimmed_simulated_analysed_and_campaigned() {
    let trim: serde_json::Value = serde_json::from_str(&succeeds(&[
        "trim",
        "--model",
        "quadruple_tank",
        "--x",
        "h1=12.4,h2=12.7",
        "--json",
    ]))
    .expect("json");
    // The nominal voltages of the file hold its nominal levels.
    let nominal = dynsurf_generated::quadruple_tank::U_NOMINAL;
    for (name, v) in [("v1", nominal[0]), ("v2", nominal[1])] {
        let got = trim[name].as_f64().expect("a number");
        assert!((got - v).abs() < 1e-9, "{name}: {got} vs {v}");
    }
    let out = dir("tank");
    let sim = succeeds(&[
        "simulate",
        "--model",
        "quadruple_tank",
        "--scenario",
        "step-dist",
        "-o",
        text(&out),
        "--json",
    ]);
    let summary: serde_json::Value = serde_json::from_str(&sim).expect("json");
    assert_eq!(summary["scenario"], "step-dist", "{summary}");
    let run = &summary["run"];
    assert!(
        run["complete"] == true && run["divergence"].is_null(),
        "{run}"
    );
    for c in run["channels"].as_array().expect("channels") {
        let rms = c["rms_error"].as_f64().expect("rms");
        assert!(
            rms < 0.01,
            "the DSC holds the levels within 0.01 cm rms: {c}"
        );
    }
    assert!(out.join("comparison.svg").is_file());
    let stability = succeeds(&[
        "stability",
        "--model",
        "quadruple_tank",
        "--controller",
        "dsc",
    ]);
    assert!(
        stability.starts_with("closed loop of step linearised at its equilibrium")
            && stability.contains("  dsc: stable"),
        "{stability}"
    );
    let campaign = dir("tank-campaign");
    succeeds(&[
        "campaign",
        "--model",
        "quadruple_tank",
        "--scenario",
        "step-dist",
        "--runs",
        "4",
        "--seed",
        "3",
        "-o",
        text(&campaign),
    ]);
    let c: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(campaign.join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(c["successes"], 4, "{c}");
}
