//! `dynsurf gains`: exit codes 0 feasible, 1 infeasible, 2 bad input.

fn dynsurf(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .arg("gains")
        .args(args)
        .output()
        .expect("run dynsurf");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap_or(-1), text)
}

#[test]
fn exit_codes_tell_feasible_infeasible_and_bad_input_apart() {
    let (code, text) = dynsurf(&["--alpha0-min", "0.5"]);
    assert_eq!(code, 0, "{text}");
    let (code, text) = dynsurf(&["--alpha0-min", "0.5", "--k2", "0:2.5"]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("k2 <= 2.5 and alpha0 >= 0.5 cannot both hold"),
        "{text}"
    );
    let (code, text) = dynsurf(&["--k2", "3:2"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("gains.k2"), "{text}");
    let (code, text) = dynsurf(&["--query", "/nonexistent/query.toml"]);
    assert_eq!(code, 2, "{text}");
    let paper = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/gains/paper-settings.toml"
    );
    let (code, text) = dynsurf(&["--check", paper]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("eta3 >= 0.187500"), "{text}");
    let (code, text) = dynsurf(&[
        "--json",
        "--objective",
        "min-effort",
        "--tau2",
        "0.05",
        "--tau3",
        "0.05",
    ]);
    assert_eq!(code, 0, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(v["status"], "feasible");
}

#[test]
fn every_text_answer_names_what_the_certificates_do_not_cover() {
    let paper = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/gains/paper-settings.toml"
    );
    for args in [vec!["--alpha0-min", "0.5"], vec!["--check", paper]] {
        let (_, text) = dynsurf(&args);
        assert!(
            text.contains("not covered by the certificates: they take the compound disturbance as bounded and independent of the control"),
            "{args:?}: {text}"
        );
        assert!(
            text.contains("`dynsurf stability` linearises the actual loop"),
            "{text}"
        );
    }
}
