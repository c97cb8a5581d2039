//! The check of the sparse forms on the winged cone: every pattern passes, a pattern that
//! leaves out a structural nonzero is caught at that entry, a sparse value that is not the
//! dense one is caught, a malformed pattern is caught, and a listed entry that is always 0
//! is a warning, not a failure.

use dynsurf_verify::{Model, Report, Verification, VerifyOptions};
use std::sync::Arc;

fn verify(model: Model, points: usize) -> Report {
    let options = VerifyOptions {
        points,
        seed: 5,
        trajectory: false,
        ..VerifyOptions::default()
    };
    match Verification::new(model, options) {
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
fn every_pattern_of_the_winged_cone_passes() {
    let report = verify(winged_cone(), 16);
    assert!(report.passed, "{:?}", report.pattern_failures());
    let names: Vec<&str> = report
        .patterns
        .iter()
        .map(|p| p.function.as_str())
        .collect();
    assert_eq!(names, ["dynamics_jacobian", "omega2", "pi2"]);
    for p in &report.patterns {
        assert!(p.passed && p.points > 0, "{p:?}");
        assert!(p.nnz > 0 && p.nnz < p.rows * p.cols, "{p:?}");
        assert_eq!(p.upper_triangle, p.function != "dynamics_jacobian");
        assert!(p.never_nonzero.is_empty(), "{p:?}");
    }
    // Both forms of the report carry them.
    assert!(report.to_markdown().contains("## Sparsity patterns"));
    let json = report.to_json().map_err(|e| e.to_string());
    assert!(json.is_ok_and(|j| j.contains("\"sparse_function\": \"omega2_sparse\"")));
}

/// The index of entry `(i, j)` in a pattern's coordinates.
fn position(model: &Model, name: &str, i: usize, j: usize) -> usize {
    let k = model.function_index(name).unwrap_or(usize::MAX);
    let s = model.functions[k]
        .sparse
        .as_ref()
        .map(|s| (s.row.clone(), s.col.clone()));
    let (rows, cols) = s.unwrap_or_default();
    match (0..rows.len()).find(|&k| rows[k] == i && cols[k] == j) {
        Some(k) => k,
        None => panic!("({i}, {j}) is not in the pattern of {name}"),
    }
}

/// The pattern of `name` without nonzero `k` (compressed column and coordinates kept
/// consistent, so only the left-out entry is wrong), the sparse values shifted to match.
fn leave_out(model: &mut Model, name: &str, k: usize) {
    let edited = model.map_sparse(name, |s| {
        s.rowind.remove(k);
        s.row.remove(k);
        let j = s.col.remove(k);
        for c in &mut s.colptr[j + 1..] {
            *c -= 1;
        }
        let inner = s.eval.clone();
        let n = s.row.len();
        s.eval = Arc::new(move |x, u, p, out| {
            let mut all = vec![0.0; n + 1];
            inner(x, u, p, &mut all);
            all.remove(k);
            out[..n].copy_from_slice(&all);
        });
    });
    assert!(edited.is_ok());
}

#[test]
fn a_pattern_that_leaves_out_a_nonzero_is_caught_at_that_entry() {
    let mut model = winged_cone();
    // d V' / d V: the drag's dependence on speed, nonzero everywhere in the envelope.
    let k = position(&model, "dynamics_jacobian", 0, 0);
    leave_out(&mut model, "dynamics_jacobian", k);
    let report = verify(model, 8);
    assert!(!report.passed);
    assert_eq!(
        report.pattern_failures(),
        [(
            "dynamics_jacobian".to_string(),
            "missing J[0][0]".to_string()
        )]
    );
    let p = &report.patterns[0];
    assert!(p.missing[0].points > 0);
    assert!(report.to_markdown().contains("- J[0][0] at "));
    // The derivative checks of the dense function still pass: only the pattern is wrong.
    assert!(report.failures().is_empty(), "{:?}", report.failures());
}

#[test]
fn a_left_out_entry_of_a_hessian_is_caught_and_its_mirror_counts_as_listed() {
    let mut model = winged_cone();
    // Omega2[V][alpha], above the diagonal; [alpha][V] is its mirror.
    let k = position(&model, "omega2", 0, 2);
    leave_out(&mut model, "omega2", k);
    let failures = verify(model, 8).pattern_failures();
    assert_eq!(failures.len(), 2, "{failures:?}");
    let entries: Vec<&str> = failures.iter().map(|f| f.1.as_str()).collect();
    assert_eq!(entries, ["missing H[0][2]", "missing H[2][0]"]);
}

#[test]
fn a_sparse_value_that_is_not_the_dense_one_is_caught() {
    let mut model = winged_cone();
    let k = position(&model, "pi2", 1, 1);
    let edited = model.map_sparse("pi2", |s| {
        let inner = s.eval.clone();
        s.eval = Arc::new(move |x, u, p, out| {
            inner(x, u, p, out);
            // One ulp off: still within any tolerance, but not the dense value.
            out[k] = f64::from_bits(out[k].to_bits() + 1);
        });
    });
    assert!(edited.is_ok());
    let report = verify(model, 4);
    assert_eq!(
        report.pattern_failures(),
        [("pi2".to_string(), "sparse != dense H[1][1]".to_string())]
    );
}

#[test]
fn a_malformed_pattern_is_caught() {
    let mut model = winged_cone();
    let edited = model.map_sparse("dynamics_jacobian", |s| s.col[0] += 1);
    assert!(edited.is_ok());
    let failures = verify(model, 2).pattern_failures();
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(
        failures[0].1.starts_with("malformed: nonzero 0 is"),
        "{failures:?}"
    );
}

#[test]
fn a_listed_entry_that_is_always_zero_is_a_warning() {
    let mut model = winged_cone();
    // Add d V' / d beta_dot (column 6), which the model's V' does not depend on: listed, 0.
    let edited = model.map_sparse("dynamics_jacobian", |s| {
        let at = s.colptr[6];
        s.rowind.insert(at, 0);
        s.row.insert(at, 0);
        s.col.insert(at, 6);
        for c in &mut s.colptr[7..] {
            *c += 1;
        }
        let inner = s.eval.clone();
        let n = s.row.len();
        s.eval = Arc::new(move |x, u, p, out| {
            let mut all = vec![0.0; n - 1];
            inner(x, u, p, &mut all);
            all.insert(at, 0.0);
            out[..n].copy_from_slice(&all);
        });
    });
    assert!(edited.is_ok());
    let report = verify(model, 4);
    assert!(report.passed, "{:?}", report.pattern_failures());
    assert_eq!(report.patterns[0].never_nonzero, ["J[0][6]"]);
    assert!(report.to_markdown().contains("pass (warning)"));
}
