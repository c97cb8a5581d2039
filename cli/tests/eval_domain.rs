//! `dynsurf eval` outside the model's domain: the values that are not finite are printed as
//! `undefined` (never as NaN or inf), named by function and entry, and the command fails.

use std::process::{Command, Output};

fn eval(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .arg("eval")
        .args(args)
        .output()
        .expect("dynsurf runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("UTF-8 output")
}

/// No number on standard output is NaN or infinite.
fn assert_no_silent_nan(stdout: &str) {
    for word in stdout.split_whitespace() {
        let w = word.trim_matches(|c| matches!(c, '[' | ']' | ','));
        let lower = w.to_ascii_lowercase();
        assert!(
            !(lower.contains("nan") || lower == "inf" || lower == "-inf" || lower == "infinity"),
            "a non-finite value printed as a number: `{word}` in\n{stdout}"
        );
    }
}

#[test]
fn the_trim_point_is_inside_the_domain() {
    let out = eval(&[]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(!stdout.contains("undefined"), "{stdout}");
    assert_no_silent_nan(&stdout);
}

#[test]
fn zero_airspeed_is_reported_with_the_function_and_the_point() {
    let out = eval(&["--x", "V=0"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    // The point, as evaluated.
    assert!(stdout.contains("model winged_cone at"), "{stdout}");
    assert!(
        stdout
            .lines()
            .any(|l| l.trim_start().starts_with("V ") && l.contains("= 0e0")),
        "{stdout}"
    );
    assert!(stdout.contains("undefined"), "{stdout}");
    assert_no_silent_nan(&stdout);
    // gamma' = (L + T sin alpha) / (m V) - ...: the second entry of the vector field.
    assert!(
        stderr.contains("outside the model's domain"),
        "stderr: {stderr}"
    );
    assert!(stderr.contains("dynamics.dx[1]"), "stderr: {stderr}");
}

#[test]
fn far_below_the_surface_is_reported() {
    // h = -R_E puts the vehicle at the Earth's centre: r = 0 in mu / r^2.
    let out = eval(&["--x", "h=-20903500"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(
        stdout
            .lines()
            .any(|l| l.trim_start().starts_with("h ") && l.contains("= -2.09035e7")),
        "{stdout}"
    );
    assert_no_silent_nan(&stdout);
    assert!(stderr.contains("outside the model's domain"), "{stderr}");
    assert!(stderr.contains("dynamics.dx[0]"), "{stderr}");
}

#[test]
fn json_gives_null_and_the_list_of_undefined_entries() {
    let out = eval(&["--x", "V=0", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out.stdout);
    assert_no_silent_nan(&stdout);
    let doc: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(doc["x"]["V"], serde_json::json!(0.0));
    let undefined = doc["undefined"].as_array().expect("a list");
    assert!(
        undefined.iter().any(|e| e == "dynamics.dx[1]"),
        "{undefined:?}"
    );
    let dynamics = doc["functions"]
        .as_array()
        .expect("functions")
        .iter()
        .find(|f| f["name"] == "dynamics")
        .expect("the vector field");
    assert!(dynamics["blocks"][0]["values"][1].is_null(), "{dynamics}");
}
