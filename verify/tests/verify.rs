//! The verifier on the winged cone: it passes the generated code, flags exactly the entry
//! of a planted error, reports the thrust's kink as undefined, is deterministic, and refuses
//! bad arguments without leaving a partial report.

use dynsurf_verify::{CheckKind, Model, Report, Verification, VerifyError, VerifyOptions};

fn options(points: usize) -> VerifyOptions {
    VerifyOptions {
        points,
        seed: 11,
        functions: Vec::new(),
        trajectory: true,
        ..VerifyOptions::default()
    }
}

fn verify(model: Model, points: usize) -> Report {
    match Verification::new(model, options(points)) {
        Ok(v) => v.run(),
        Err(e) => panic!("{e}"),
    }
}

fn winged_cone() -> Model {
    match Model::builtin("winged_cone") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_generated_winged_cone_passes_every_check() {
    let report = verify(winged_cone(), 24);
    assert!(report.passed, "{:?}", report.failures());
    let kinds: Vec<CheckKind> = report.checks.iter().map(|c| c.check).collect();
    for kind in [
        CheckKind::Value,
        CheckKind::FiniteDifference,
        CheckKind::Dual,
        CheckKind::Routes,
        CheckKind::Trajectory,
    ] {
        assert!(kinds.contains(&kind), "no {kind:?} check");
    }
    // Every entry of every function is compared somewhere.
    for c in &report.checks {
        for e in &c.entries {
            assert!(e.compared > 0, "{} {} never compared", c.function, e.entry);
        }
    }
    assert!(report.skipped.is_empty(), "{:?}", report.skipped);
}

#[test]
fn a_flipped_sign_in_one_entry_of_omega2_is_flagged_alone() {
    let mut model = winged_cone();
    // Omega2[V][alpha] = d2 V' / dV dalpha, row-major in a 5 x 5 block; its mirror [2][0]
    // stays right.
    let result = model.map_outputs("omega2", |_, out| out[2] = -out[2]);
    assert!(result.is_ok());
    let failures = verify(model, 12).failures();
    assert!(!failures.is_empty());
    for (function, _, entry) in &failures {
        assert_eq!(
            (function.as_str(), entry.as_str()),
            ("omega2", "H[0][2]"),
            "{failures:?}"
        );
    }
    let kinds: Vec<CheckKind> = failures.iter().map(|f| f.1).collect();
    assert!(kinds.contains(&CheckKind::FiniteDifference) && kinds.contains(&CheckKind::Dual));
}

#[test]
fn a_wrong_coefficient_in_one_entry_of_g_is_flagged_alone() {
    let mut model = winged_cone();
    // G[h_dot][beta_c] off by 0.1 %: flat layout f[0], f[1], G[0][0], G[0][1], G[1][0], G[1][1].
    let result = model.map_outputs("f_g", |_, out| out[4] *= 1.001);
    assert!(result.is_ok());
    let mut failures = verify(model, 12).failures();
    failures.sort_by(|a, b| format!("{a:?}").cmp(&format!("{b:?}")));
    let expected = vec![
        // The appendix route is right; its comparison with the direct route sees f_g's error.
        (
            "appendix_f_g".to_string(),
            CheckKind::Routes,
            "G[1][0]".to_string(),
        ),
        ("f_g".to_string(), CheckKind::Dual, "G[1][0]".to_string()),
        (
            "f_g".to_string(),
            CheckKind::FiniteDifference,
            "G[1][0]".to_string(),
        ),
    ];
    assert_eq!(failures, expected);
}

#[test]
fn a_lost_scale_factor_is_caught_only_off_nominal_parameters() {
    // G[V][delta_e] computed as if the pitching-moment factor k_M were missing: right at
    // the nominal k_M = 1, wrong anywhere else.
    let planted = || {
        let mut model = winged_cone();
        let k_m = model.spec.params.iter().position(|s| s.name == "k_M");
        assert!(k_m.is_some());
        let k_m = k_m.unwrap_or(0);
        assert!(
            model
                .map_outputs("f_g", move |p, out| out[3] /= p[k_m])
                .is_ok()
        );
        model
    };
    let nominal_only = VerifyOptions {
        param_spread: 0.0,
        ..options(12)
    };
    let blind = Verification::new(planted(), nominal_only).map(|v| v.run());
    assert!(blind.is_ok_and(|r| r.failures().is_empty()));
    let failures = verify(planted(), 12).failures();
    assert!(!failures.is_empty());
    for (function, _, entry) in &failures {
        let (function, entry) = (function.as_str(), entry.as_str());
        assert!(
            (function, entry) == ("f_g", "G[0][1]")
                || (function, entry) == ("appendix_f_g", "G[0][1]"),
            "{failures:?}"
        );
    }
}

#[test]
fn a_parameter_spread_outside_0_to_1_is_refused() {
    for spread in [-0.1, 1.0, f64::NAN] {
        let options = VerifyOptions {
            param_spread: spread,
            ..options(3)
        };
        let refused = Verification::new(winged_cone(), options).err();
        assert!(
            matches!(refused, Some(VerifyError::ParamSpread(_))),
            "{spread}"
        );
    }
}

#[test]
fn the_thrust_kink_is_reported_undefined_not_averaged() {
    let report = verify(winged_cone(), 4);
    let boundary = report
        .points
        .iter()
        .position(|p| p.label == "boundary beta = 1")
        .unwrap_or_else(|| panic!("no boundary point: {:?}", report.points));
    let w1_fd = report
        .checks
        .iter()
        .find(|c| c.function == "w1" && c.check == CheckKind::FiniteDifference)
        .unwrap_or_else(|| panic!("no finite-difference check of w1"));
    // d V' / d beta: the stencil in beta crosses beta = 1; the other columns are defined.
    let undefined: Vec<(&str, usize)> = w1_fd
        .entries
        .iter()
        .map(|e| (e.entry.as_str(), e.undefined))
        .collect();
    assert_eq!(
        undefined,
        vec![
            ("grad[0]", 0),
            ("grad[1]", 0),
            ("grad[2]", 0),
            ("grad[3]", 1),
            ("grad[4]", 0)
        ]
    );
    assert_eq!(w1_fd.undefined.len(), 1);
    assert_eq!(w1_fd.undefined[0].point, Some(boundary));
    assert!(w1_fd.undefined[0].reason.contains("undefined"));
    assert!(report.passed, "{:?}", report.failures());
}

#[test]
fn the_report_does_not_depend_on_the_thread_count() {
    let run = |threads: usize| -> String {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        let report = pool.install(|| verify(winged_cone(), 8));
        report.to_json().unwrap_or_else(|e| panic!("{e}"))
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn bad_arguments_get_clear_errors() {
    assert!(matches!(
        Verification::new(winged_cone(), options(0)),
        Err(VerifyError::NoPoints(0))
    ));
    let err = Model::builtin("space_shuttle").err().map(|e| e.to_string());
    assert_eq!(
        err.as_deref(),
        Some("unknown model `space_shuttle` (known: quadruple_tank, two_link_arm, winged_cone)")
    );
    let mut opts = options(3);
    opts.functions = vec!["omega3".into()];
    let err = Verification::new(winged_cone(), opts)
        .err()
        .map(|e| e.to_string());
    let message = err.unwrap_or_default();
    assert!(
        message.starts_with("model `winged_cone` has no function `omega3`"),
        "{message}"
    );
    assert!(message.contains("omega2"), "{message}");
}

/// Every model of `generated/models/` is verified by name, with nothing else to edit: the
/// registry carries it (here the winged cone and the two-link arm).
#[test]
fn every_registered_model_verifies() {
    let names = dynsurf_verify::builtin_names();
    assert!(names.contains(&"two_link_arm"), "{names:?}");
    for name in names {
        let model = Model::builtin(name).expect("registered");
        let options = VerifyOptions {
            points: 50,
            seed: 3,
            ..VerifyOptions::default()
        };
        let report = Verification::new(model, options).expect("plan").run();
        assert!(report.passed, "{name}: {:?}", report.failures());
    }
}
