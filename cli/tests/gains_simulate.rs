//! `dynsurf gains --simulate`: the closed-loop confirmation of a gain set on a short scenario
//! (5 s of `xu2004` with -20 % lift, +20 % drag and the pitch torque).

use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{ControllerKind, WingedCone, run_scenario};
use std::path::PathBuf;

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gains-simulate");
    std::fs::create_dir_all(&d).expect("dir");
    d
}

/// The scenario file, one per call: the tests run in parallel, and a file rewritten while
/// another test's `dynsurf` reads it was once read empty (so as the default scenario).
fn short_scenario() -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let f = dir().join(format!("short-{}-{n}.toml", std::process::id()));
    std::fs::write(
        &f,
        "duration = 5.0\n[disturbance]\nenabled = true\n[uncertainty]\nk_L = 0.8\nk_D = 1.2\n",
    )
    .expect("write");
    f
}

/// A check file: the paper's k = 3, Gamma = 10, 10, 8 with tau = 0.04, eta = 0.02 (so
/// alpha0 = min(3 - 2, 3 - 2.25, 3 - 0.25, 25 - 1.25, eta gamma / 2) = 0.08, set by network 3),
/// eps_iH = `eps` and the estimates `w_star`, `b`.
fn check_file(name: &str, eps: f64, w_star: f64, b: f64, k1: &str) -> PathBuf {
    let f = dir().join(name);
    let mut text =
        format!("certificate = \"paper\"\nk1 = {k1}\nk2 = 3\nk3 = 3\ntau2 = 0.04\ntau3 = 0.04\n");
    for (i, g) in [10, 10, 8].iter().enumerate() {
        text += &format!("[network{}]\neta = 0.02\neps = {eps}\ngamma = {g}\n", i + 1);
    }
    text += &format!("[estimates]\nw_star = [{w_star}, {w_star}, {w_star}]\nb = [{b}, {b}]\n");
    std::fs::write(&f, text).expect("write");
    f
}

fn dynsurf(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .arg("gains")
        .args(args)
        .output()
        .expect("run dynsurf");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The largest |w1| of the same run, computed here from the runtime directly.
fn max_w1(scenario: &std::path::Path) -> f64 {
    let mut s =
        dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(scenario.to_str().expect("utf-8"))
            .expect("scenario");
    s.dsc.tau = vec![0.04, 0.04];
    for (n, g) in s.dsc.networks.iter_mut().zip([10.0, 10.0, 8.0]) {
        n.gamma = g;
    }
    let run = run_scenario::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc).expect("run");
    let a = run.column("w1_V").expect("w1_V");
    let b = run.column("w1_h_dot").expect("w1_h_dot");
    a.iter()
        .zip(&b)
        .map(|(a, b)| (a * a + b * b).sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn generous_estimates_are_confirmed_and_tight_ones_refuted() {
    let scenario = short_scenario();
    let scenario = scenario.to_str().expect("utf-8");
    // rho = 3 eps + 3 eta w*^2 / 2 + 2 b^2 / 4 = 0.3 + 0.03 + 0.5 = 0.83; bound sqrt(0.83 / 0.08).
    let generous = check_file("generous.toml", 0.1, 1.0, 1.0, "3");
    let (code, out, err) = dynsurf(&[
        "--check",
        generous.to_str().expect("utf-8"),
        "--simulate",
        scenario,
        "--json",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let c = &v["closed_loop"];
    assert_eq!(c["run"]["complete"], true);
    assert_eq!(c["dsc"]["tau"][0], 0.04);
    assert_eq!(c["dsc"]["networks"][2]["gamma"], 8.0);
    let conf = &c["confirmations"][0]["tracking_error"];
    let bound = conf["bound"].as_f64().expect("bound");
    assert!((bound - (0.83f64 / 0.08).sqrt()).abs() < 1e-12, "{bound}");
    assert_eq!(conf["alpha0"].as_f64(), Some(0.08));
    // The error reported is the run's |w1|; it stays well inside this bound.
    let max = c["max_tracking_error"].as_f64().expect("max");
    assert_eq!(max, max_w1(std::path::Path::new(scenario)));
    assert!(max > 0.1 && max < bound, "{max}");
    assert_eq!(conf["entered_at"].as_f64(), Some(0.0));
    assert_eq!(c["confirmed"], true);

    // With eps_iH = 1e-4 and zero estimates the bound is sqrt(3e-4 / 0.08) = 0.061 ft/s,
    // below the error at the end of 5 s (about 0.15 ft/s): not confirmed, exit code 1.
    let tight = check_file("tight.toml", 1e-4, 0.0, 0.0, "3");
    let (code, out, err) = dynsurf(&[
        "--check",
        tight.to_str().expect("utf-8"),
        "--simulate",
        scenario,
        "--json",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let conf = &v["closed_loop"]["confirmations"][0]["tracking_error"];
    assert!((conf["bound"].as_f64().expect("bound") - (3e-4f64 / 0.08).sqrt()).abs() < 1e-12);
    assert!(conf["entered_at"].is_null(), "{conf}");
    assert!(conf["decay_rate"].as_f64().is_some(), "{conf}");
    assert_eq!(v["closed_loop"]["confirmed"], false);
}

#[test]
fn simulate_needs_scalar_gains_and_estimates() {
    let scenario = short_scenario();
    let scenario = scenario.to_str().expect("utf-8");
    let matrix = check_file("matrix.toml", 0.1, 1.0, 1.0, "[[3, 0.5], [0.5, 3]]");
    let (code, out, err) = dynsurf(&[
        "--check",
        matrix.to_str().expect("utf-8"),
        "--simulate",
        scenario,
    ]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("k1: the runtime's DSC takes a scalar gain"),
        "{err}"
    );

    let (code, out, err) = dynsurf(&["--alpha0-min", "0.5", "--simulate", scenario]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("estimates"), "{err}");
}

#[test]
fn a_query_answer_runs_with_its_own_gains() {
    let scenario = short_scenario();
    let (code, out, err) = dynsurf(&[
        "--objective",
        "min-effort",
        "--alpha0-min",
        "0.1",
        "--tau2",
        "0.05",
        "--tau3",
        "0.05",
        "--w-star",
        "1,1,1",
        "--b",
        "1,1",
        "--simulate",
        scenario.to_str().expect("utf-8"),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let answer = &v["outcome"];
    assert_eq!(answer["status"], "feasible", "{out}{err}");
    let dsc = &v["closed_loop"]["dsc"];
    for i in 0..3 {
        assert_eq!(dsc["k"][i], answer["k"][i][0][0]);
        assert_eq!(dsc["eps"][i], answer["eps"][i]);
        assert_eq!(dsc["networks"][i]["eta"], answer["eta"][i]);
        assert_eq!(dsc["networks"][i]["gamma"], answer["gamma"][i]);
    }
    let conf = &v["closed_loop"]["confirmations"][0]["tracking_error"];
    assert_eq!(conf["bound"], answer["check"]["ultimate_bound"]);
    let confirmed = v["closed_loop"]["confirmed"] == true;
    assert_eq!(code, if confirmed { 0 } else { 1 }, "{out}{err}");
}
