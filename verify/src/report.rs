//! The verification report: a summary, then per function and entry the worst errors, as a
//! Markdown page and a JSON file, written atomically (a temporary file in the target folder,
//! then a rename), so a failed run leaves no partial report.

use crate::error::VerifyError;
use crate::plan::{CheckKind, Skipped};
use serde::Serialize;
use std::fmt::Write as _;

/// A point of the run: the trim point, boundary points, then the random points.
#[derive(Clone, Debug, Serialize)]
pub struct PointRecord {
    /// `trim`, `boundary beta = 1`, `random 17`.
    pub label: String,
    /// States, in model order.
    pub x: Vec<f64>,
    /// Inputs, in model order.
    pub u: Vec<f64>,
    /// Parameters, in model order.
    pub p: Vec<f64>,
}

/// Where the worst sample of an entry was found, with its figures.
#[derive(Clone, Debug, Serialize)]
pub struct Worst {
    /// Index into [`Report::points`] (absent for trajectory samples).
    pub point: Option<usize>,
    /// Time on the trajectory, s (trajectory samples only).
    pub time: Option<f64>,
    /// The generated value.
    pub candidate: f64,
    /// The reference value.
    pub reference: f64,
    /// `|candidate - reference|`.
    pub abs_error: f64,
    /// The tolerance there: `trunc + round`.
    pub tolerance: f64,
    /// Truncation error estimate of the reference there.
    pub trunc: f64,
    /// Rounding error bound of both sides there.
    pub round: f64,
}

/// One entry of one function under one check, over all points.
#[derive(Clone, Debug, Serialize)]
pub struct EntryResult {
    /// `G[1][0]`, `H[2][3]`, `dx[0]`.
    pub entry: String,
    /// Number of points where it was compared.
    pub compared: usize,
    /// Number of points where the derivative is undefined (reported, not compared).
    pub undefined: usize,
    /// Largest `|candidate - reference|`.
    pub max_abs_error: f64,
    /// Largest `|candidate - reference| / |reference|` over points with a non-zero reference.
    pub max_rel_error: Option<f64>,
    /// The sample with the largest error relative to its tolerance.
    pub worst: Option<Worst>,
    /// Every compared sample is within its tolerance (and finite).
    pub passed: bool,
}

/// A point where a check is undefined, with the reason.
#[derive(Clone, Debug, Serialize)]
pub struct UndefinedAt {
    /// Index into [`Report::points`] (absent on the trajectory).
    pub point: Option<usize>,
    /// Time on the trajectory, s.
    pub time: Option<f64>,
    /// The entries concerned.
    pub entries: Vec<String>,
    /// Why.
    pub reason: String,
}

/// One check of one function.
#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    /// The function under test.
    pub function: String,
    /// The check.
    pub check: CheckKind,
    /// What it is compared with.
    pub reference: String,
    /// Per entry.
    pub entries: Vec<EntryResult>,
    /// Where it is undefined.
    pub undefined: Vec<UndefinedAt>,
    /// Every entry passed.
    pub passed: bool,
}

impl CheckResult {
    /// The entries that failed.
    pub fn failed_entries(&self) -> impl Iterator<Item = &EntryResult> {
        self.entries.iter().filter(|e| !e.passed)
    }

    fn worst_rel(&self) -> Option<f64> {
        self.entries
            .iter()
            .filter_map(|e| e.max_rel_error)
            .reduce(f64::max)
    }

    fn worst_ratio(&self) -> f64 {
        self.entries
            .iter()
            .filter_map(|e| e.worst.as_ref())
            .map(ratio)
            .fold(0.0, f64::max)
    }
}

fn ratio(w: &Worst) -> f64 {
    if w.abs_error == 0.0 {
        0.0
    } else {
        w.abs_error / w.tolerance
    }
}

/// A structural nonzero the pattern leaves out: an entry whose reference is nonzero beyond
/// its tolerance at some point.
#[derive(Clone, Debug, Serialize)]
pub struct MissingEntry {
    /// `J[4][0]`.
    pub entry: String,
    /// Number of points where the reference is nonzero beyond its tolerance.
    pub points: usize,
    /// Index into [`Report::points`] of the point where it is largest against its tolerance.
    pub worst_point: usize,
    /// The reference value there.
    pub reference: f64,
    /// Its tolerance there (`trunc + round` of the reference check).
    pub tolerance: f64,
}

/// A value of the sparse function that is not the dense function's, bit for bit.
#[derive(Clone, Debug, Serialize)]
pub struct ValueMismatch {
    /// `J[4][0]`: the entry the nonzero stands for.
    pub entry: String,
    /// Index into [`Report::points`] of the first point where they differ.
    pub point: usize,
    /// The sparse function's value.
    pub sparse: f64,
    /// The dense function's value of the same entry.
    pub dense: f64,
}

/// The check of the sparse form of one Jacobian or Hessian: its pattern against the
/// reference of the dense function's derivative check, and its values against the dense
/// function's.
#[derive(Clone, Debug, Serialize)]
pub struct PatternResult {
    /// The dense function.
    pub function: String,
    /// Its sparse form (`<name>_sparse`).
    pub sparse_function: String,
    /// Rows of the matrix.
    pub rows: usize,
    /// Columns of the matrix.
    pub cols: usize,
    /// Structural nonzeros the pattern lists.
    pub nnz: usize,
    /// The pattern lists the upper triangle (a Hessian; its mirror is listed with it).
    pub upper_triangle: bool,
    /// Where the reference values of the entries come from.
    pub reference: String,
    /// Points compared.
    pub points: usize,
    /// What is wrong with the pattern itself (compressed column against coordinates), if
    /// anything.
    pub malformed: Option<String>,
    /// Entries left out of the pattern whose reference is nonzero beyond its tolerance
    /// somewhere (a failure).
    pub missing: Vec<MissingEntry>,
    /// Listed entries whose value is exactly 0 at every point compared (a warning: the
    /// pattern still holds every nonzero; the entry costs a stored zero).
    pub never_nonzero: Vec<String>,
    /// Sparse values that are not the dense function's, bit for bit (a failure).
    pub value_mismatches: Vec<ValueMismatch>,
    /// Well formed, nothing missing, every value equal.
    pub passed: bool,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The model.
    pub model: String,
    /// The seed of the random points.
    pub seed: u64,
    /// Number of random points.
    pub random_points: usize,
    /// Names of the states and inputs, for reading the points.
    pub state_names: Vec<String>,
    /// Input names.
    pub input_names: Vec<String>,
    /// Parameter names.
    pub param_names: Vec<String>,
    /// Nominal parameter values.
    pub param_nominal: Vec<f64>,
    /// The relative half-width of the parameter draw at the random points (0: nominal).
    pub param_spread: f64,
    /// Every point, in order.
    pub points: Vec<PointRecord>,
    /// Every check.
    pub checks: Vec<CheckResult>,
    /// Checks that could not be made, and why.
    pub skipped: Vec<Skipped>,
    /// The sparse form of every Jacobian and Hessian checked.
    pub patterns: Vec<PatternResult>,
    /// How tolerances are made.
    pub method: Vec<String>,
    /// Every check passed.
    pub passed: bool,
}

impl Report {
    /// The `(function, check, entry)` of every failed entry.
    pub fn failures(&self) -> Vec<(String, CheckKind, String)> {
        self.checks
            .iter()
            .flat_map(|c| {
                c.failed_entries()
                    .map(move |e| (c.function.clone(), c.check, e.entry.clone()))
            })
            .collect()
    }

    /// The `(function, what)` of every failed pattern check: `malformed: ...`, `missing
    /// J[4][0]`, `sparse != dense J[4][0]`.
    pub fn pattern_failures(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for p in &self.patterns {
            if let Some(m) = &p.malformed {
                out.push((p.function.clone(), format!("malformed: {m}")));
            }
            for m in &p.missing {
                out.push((p.function.clone(), format!("missing {}", m.entry)));
            }
            for m in &p.value_mismatches {
                out.push((p.function.clone(), format!("sparse != dense {}", m.entry)));
            }
        }
        out
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> Result<String, VerifyError> {
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// The report as a Markdown page.
    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        let verdict = if self.passed { "PASS" } else { "FAIL" };
        let _ = writeln!(md, "# Verification of `{}`: {verdict}\n", self.model);
        let _ = writeln!(
            md,
            "Trim point, {} boundary point(s) and {} random points of the envelope (seed {}), \
             {}; a simulated open-loop trajectory (nominal parameters).\n",
            self.points
                .iter()
                .filter(|p| p.label.starts_with("boundary"))
                .count(),
            self.random_points,
            self.seed,
            if self.param_spread > 0.0 {
                format!(
                    "each parameter drawn within ±{} % of nominal at the random points",
                    self.param_spread * 100.0
                )
            } else {
                "at the nominal parameters".to_string()
            }
        );
        let _ = writeln!(md, "## Summary\n");
        let _ = writeln!(
            md,
            "| function | check | against | entries | failed | undefined samples | worst rel. error | worst error / tolerance | result |"
        );
        let _ = writeln!(
            md,
            "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | --- |"
        );
        for c in &self.checks {
            let failed = c.failed_entries().count();
            let undefined: usize = c.entries.iter().map(|e| e.undefined).sum();
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {} | {} | {} | {} | {:.3} | {} |",
                c.function,
                c.check.name(),
                c.reference,
                c.entries.len(),
                failed,
                undefined,
                c.worst_rel().map_or("-".into(), |r| format!("{r:.2e}")),
                c.worst_ratio(),
                if c.passed { "pass" } else { "**FAIL**" }
            );
        }
        if !self.patterns.is_empty() {
            self.patterns_markdown(&mut md);
        }
        if !self.skipped.is_empty() {
            let _ = writeln!(md, "\nNot checked:\n");
            for s in &self.skipped {
                let _ = writeln!(md, "- `{}`, {}: {}", s.function, s.check.name(), s.reason);
            }
        }
        let _ = writeln!(md, "\n## Method\n");
        for m in &self.method {
            let _ = writeln!(md, "- {m}");
        }
        let _ = writeln!(md, "\n## Points\n");
        let _ = writeln!(
            md,
            "| # | point | {} | {} |",
            self.state_names.join(" | "),
            self.input_names.join(" | ")
        );
        let _ = writeln!(
            md,
            "| ---: | --- |{}",
            " ---: |".repeat(self.state_names.len() + self.input_names.len())
        );
        let mut shown: Vec<usize> = self
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.label.starts_with("random"))
            .map(|(i, _)| i)
            .collect();
        for c in &self.checks {
            shown.extend(
                c.entries
                    .iter()
                    .filter_map(|e| e.worst.as_ref().and_then(|w| w.point)),
            );
        }
        shown.sort_unstable();
        shown.dedup();
        for &i in &shown {
            let p = &self.points[i];
            let values: Vec<String> = p.x.iter().chain(&p.u).map(|v| format!("{v:.6}")).collect();
            let _ = writeln!(md, "| {i} | {} | {} |", p.label, values.join(" | "));
        }
        if self.param_spread > 0.0 {
            let _ = writeln!(
                md,
                "\nParameters at these points, as multiples of nominal:\n"
            );
            let _ = writeln!(md, "| # | {} |", self.param_names.join(" | "));
            let _ = writeln!(md, "| ---: |{}", " ---: |".repeat(self.param_names.len()));
            for &i in &shown {
                let p = &self.points[i];
                let ratios: Vec<String> =
                    p.p.iter()
                        .zip(&self.param_nominal)
                        .map(|(v, n)| {
                            if *n == 0.0 {
                                format!("{v:.6}")
                            } else {
                                format!("{:.4}", v / n)
                            }
                        })
                        .collect();
                let _ = writeln!(md, "| {i} | {} |", ratios.join(" | "));
            }
        }
        let _ = writeln!(
            md,
            "\n(Worst points only; the JSON file lists every point.)"
        );
        for c in &self.checks {
            let _ = writeln!(md, "\n## `{}`: {}\n", c.function, c.check.name());
            let _ = writeln!(md, "Reference: {}.\n", c.reference);
            let _ = writeln!(
                md,
                "| entry | compared | undefined | max abs. error | max rel. error | worst at | candidate | reference | tolerance | = trunc. | + round. | result |"
            );
            let _ = writeln!(
                md,
                "| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | --- |"
            );
            for e in &c.entries {
                let (at, cand, reference, tol, trunc, round) = match &e.worst {
                    Some(w) => (
                        match (w.point, w.time) {
                            (Some(p), _) => format!("point {p}"),
                            (None, Some(t)) => format!("t = {t:.3} s"),
                            _ => "-".into(),
                        },
                        format!("{:.12e}", w.candidate),
                        format!("{:.12e}", w.reference),
                        format!("{:.2e}", w.tolerance),
                        format!("{:.2e}", w.trunc),
                        format!("{:.2e}", w.round),
                    ),
                    None => (
                        "-".into(),
                        "-".into(),
                        "-".into(),
                        "-".into(),
                        "-".into(),
                        "-".into(),
                    ),
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.2e} | {} | {at} | {cand} | {reference} | {tol} | {trunc} | {round} | {} |",
                    e.entry,
                    e.compared,
                    e.undefined,
                    e.max_abs_error,
                    e.max_rel_error.map_or("-".into(), |r| format!("{r:.2e}")),
                    if e.passed { "pass" } else { "**FAIL**" }
                );
            }
            if !c.undefined.is_empty() {
                let _ = writeln!(md, "\nUndefined:\n");
                for u in &c.undefined {
                    let at = match (u.point, u.time) {
                        (Some(p), _) => format!("point {p} ({})", self.points[p].label),
                        (None, Some(t)) => format!("t = {t:.3} s"),
                        _ => "-".into(),
                    };
                    let _ = writeln!(md, "- {at}, {}: {}", u.entries.join(", "), u.reason);
                }
            }
        }
        md
    }

    /// The sparsity patterns section of the Markdown page.
    fn patterns_markdown(&self, md: &mut String) {
        let _ = writeln!(md, "\n## Sparsity patterns\n");
        let _ = writeln!(
            md,
            "Each Jacobian and Hessian also comes as its structural nonzeros (`<name>_sparse`) \
             with the pattern as constants. A pattern fails when it is malformed, when an entry \
             it leaves out has a reference value beyond its tolerance, or when a sparse value is \
             not the dense one bit for bit; a listed entry that is exactly 0 at every point is a \
             warning (the pattern still holds every nonzero).\n"
        );
        let _ = writeln!(
            md,
            "| function | sparse form | size | nonzeros | against | points | missing | never nonzero (warning) | sparse != dense | result |"
        );
        let _ = writeln!(
            md,
            "| --- | --- | --- | ---: | --- | ---: | ---: | ---: | ---: | --- |"
        );
        for p in &self.patterns {
            let result = if !p.passed {
                "**FAIL**"
            } else if p.never_nonzero.is_empty() {
                "pass"
            } else {
                "pass (warning)"
            };
            let _ = writeln!(
                md,
                "| `{}` | `{}` | {} x {}{} | {} | {} | {} | {} | {} | {} | {result} |",
                p.function,
                p.sparse_function,
                p.rows,
                p.cols,
                if p.upper_triangle {
                    ", upper triangle"
                } else {
                    ""
                },
                p.nnz,
                p.reference,
                p.points,
                p.missing.len(),
                p.never_nonzero.len(),
                p.value_mismatches.len(),
            );
        }
        for p in &self.patterns {
            if let Some(m) = &p.malformed {
                let _ = writeln!(md, "\n`{}`: the pattern is malformed: {m}.", p.function);
            }
            if !p.missing.is_empty() {
                let _ = writeln!(
                    md,
                    "\n`{}`: entries left out of the pattern that are not zero:\n",
                    p.function
                );
                for m in &p.missing {
                    let _ = writeln!(
                        md,
                        "- {} at {} point(s); worst at point {}: reference {:.6e}, tolerance {:.2e}",
                        m.entry, m.points, m.worst_point, m.reference, m.tolerance
                    );
                }
            }
            if !p.value_mismatches.is_empty() {
                let _ = writeln!(
                    md,
                    "\n`{}`: sparse values that are not the dense ones:\n",
                    p.function
                );
                for m in &p.value_mismatches {
                    let _ = writeln!(
                        md,
                        "- {} at point {}: sparse {:e}, dense {:e}",
                        m.entry, m.point, m.sparse, m.dense
                    );
                }
            }
            if !p.never_nonzero.is_empty() {
                let _ = writeln!(
                    md,
                    "\n`{}` (warning): listed entries exactly 0 at every point: {}.",
                    p.function,
                    p.never_nonzero.join(", ")
                );
            }
        }
    }

    /// The stem of the report's files: `verify_<model>` (`.md` and `.json`).
    pub fn file_stem(&self) -> String {
        format!("verify_{}", self.model)
    }
}
