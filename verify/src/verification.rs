//! A verification run: points, checks in parallel, and the report.
//!
//! The points are drawn first, in order, from a ChaCha8 stream seeded by the user; the
//! checks run in parallel over points and the results are collected in point order, so the
//! report is the same for a given seed whatever the number of threads.

use crate::error::VerifyError;
use crate::model::Model;
use crate::plan::{self, CheckKind, Plan};
use crate::report::{
    CheckResult, EntryResult, MissingEntry, PatternResult, PointRecord, Report, UndefinedAt,
    ValueMismatch, Worst,
};
use crate::run::{self, Sample};
use crate::trajectory;
use dynsurf_codegen::Var;
use dynsurf_codegen::eval::Point;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// What to verify.
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// Number of random points of the envelope (at least 1).
    pub points: usize,
    /// Seed of the random points.
    pub seed: u64,
    /// Functions to check, by name (all when empty).
    pub functions: Vec<String>,
    /// Also simulate a trajectory and check the transform along it.
    pub trajectory: bool,
    /// At the random points each parameter is drawn within `nominal (1 ± param_spread)`,
    /// so a derivative that lost a parameter equal to 1 at nominal (a scale factor) is
    /// caught; 0 keeps the nominal parameters. At least 0, below 1.
    pub param_spread: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            points: 100,
            seed: 1,
            functions: Vec::new(),
            trajectory: true,
            param_spread: 0.1,
        }
    }
}

/// A model and the options to verify it with, checked.
pub struct Verification {
    model: Model,
    options: VerifyOptions,
    only: Vec<usize>,
}

/// Where a sample was taken: a point of the run or a time on the trajectory.
#[derive(Clone, Copy)]
enum At {
    Point(usize),
    Time(f64),
}

/// The most random points of one verification: the report lists every point (about 800
/// bytes each in the JSON), so this keeps it under about 80 MB; the checks run on
/// [`POINTS_PER_CHUNK`] points at a time, so their memory does not grow with the count.
pub const MAX_POINTS: usize = 100_000;

/// Points whose samples are held at once.
const POINTS_PER_CHUNK: usize = 1024;

impl Verification {
    /// Checks the options against the model.
    pub fn new(model: Model, options: VerifyOptions) -> Result<Verification, VerifyError> {
        if options.points == 0 {
            return Err(VerifyError::NoPoints(0));
        }
        if options.points > MAX_POINTS {
            return Err(VerifyError::TooManyPoints(options.points));
        }
        if !(0.0..1.0).contains(&options.param_spread) {
            return Err(VerifyError::ParamSpread(options.param_spread));
        }
        let only = options
            .functions
            .iter()
            .map(|name| model.function_index(name))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Verification {
            model,
            options,
            only,
        })
    }

    /// The points: the trim point, the trim point moved onto each boundary of a piecewise
    /// definition (`beta = 1` for the winged cone's thrust), then the random points.
    pub fn points(&self, plan_kinks: &crate::tape::Tape) -> Vec<(String, Point)> {
        let model = &self.model;
        let trim = model.trim_point();
        let mut points = vec![("trim".to_string(), trim.clone())];
        for (v, c) in plan_kinks.boundaries() {
            let mut p = trim.clone();
            let name = match v {
                Var::State(i) => {
                    p.x[i] = c;
                    &model.spec.states[i].name
                }
                Var::Input(i) => {
                    p.u[i] = c;
                    &model.spec.inputs[i].name
                }
                Var::Param(i) => {
                    p.p[i] = c;
                    &model.spec.params[i].name
                }
            };
            let label = format!("boundary {name} = {c}");
            if !points.iter().any(|(l, _)| *l == label) {
                points.push((label, p));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.seed);
        let mut draw = |nominal: f64, range: Option<(f64, f64)>| match range {
            Some((lo, hi)) => lo + (hi - lo) * rng.random::<f64>(),
            None => nominal,
        };
        for k in 0..self.options.points {
            let mut p = trim.clone();
            for (x, s) in p.x.iter_mut().zip(&model.spec.states) {
                *x = draw(s.nominal, s.range);
            }
            for (u, s) in p.u.iter_mut().zip(&model.spec.inputs) {
                *u = draw(s.nominal, s.range);
            }
            let spread = self.options.param_spread;
            if spread > 0.0 {
                for (v, s) in p.p.iter_mut().zip(&model.spec.params) {
                    let (a, b) = (s.nominal * (1.0 - spread), s.nominal * (1.0 + spread));
                    *v = draw(s.nominal, Some((a.min(b), a.max(b))));
                }
            }
            points.push((format!("random {}", k + 1), p));
        }
        points
    }

    /// Runs every check and builds the report.
    pub fn run(&self) -> Report {
        let model = &self.model;
        let plan: Plan = plan::plan(model, &self.only);
        let points = self.points(&plan.kinks);
        let labels: Vec<Vec<String>> = plan
            .checks
            .iter()
            .map(|c| {
                let f = &model.functions[c.function];
                c.entries.iter().map(|&e| f.entry_label(e)).collect()
            })
            .collect();
        let mut aggregates: Vec<Aggregate> = labels.iter().map(|l| Aggregate::new(l)).collect();
        let mut patterns: Vec<PatternAggregate> = model
            .functions
            .iter()
            .enumerate()
            .filter(|(k, f)| f.sparse.is_some() && (self.only.is_empty() || self.only.contains(k)))
            .map(|(k, _)| PatternAggregate::new(model, &plan, k))
            .collect();
        // The samples of a chunk of points at a time, in parallel, folded in point order: the
        // memory does not grow with the number of points.
        for (chunk_index, chunk) in points.chunks(POINTS_PER_CHUNK).enumerate() {
            let per_point: Vec<PointResults> = chunk
                .par_iter()
                .map(|(_, p)| {
                    let samples = plan
                        .checks
                        .iter()
                        .map(|c| run::run_check(model, &plan, c, p))
                        .collect();
                    let values = patterns.iter().map(|a| a.values(model, p)).collect();
                    (samples, values)
                })
                .collect();
            for (k, (samples, values)) in per_point.iter().enumerate() {
                let point = chunk_index * POINTS_PER_CHUNK + k;
                let at = At::Point(point);
                for (ci, row) in samples.iter().enumerate() {
                    aggregates[ci].add(at, row, &labels[ci]);
                }
                for (a, (dense, sparse)) in patterns.iter_mut().zip(values) {
                    let reference = a.reference.map(|ci| (&plan.checks[ci], &samples[ci][..]));
                    a.add(point, dense, sparse, reference);
                }
            }
        }
        let mut checks: Vec<CheckResult> = plan
            .checks
            .iter()
            .zip(aggregates)
            .map(|(c, a)| a.finish(&model.functions[c.function].name, c.kind, &c.reference))
            .collect();
        if self.options.trajectory {
            let runs: Vec<_> = plan
                .trajectories
                .par_iter()
                .map(|(k, outputs, degree)| {
                    (
                        k,
                        outputs,
                        degree,
                        trajectory::run(model, &plan, *k, outputs, *degree),
                    )
                })
                .collect();
            for (k, outputs, degree, run) in runs {
                let f = &model.functions[*k];
                let n = outputs.len() * (*degree).min(3);
                let labels: Vec<String> = (0..n).map(|e| f.entry_label(e)).collect();
                let mut a = Aggregate::new(&labels);
                for (t, s) in run.times.iter().zip(&run.samples) {
                    a.add(At::Time(*t), s, &labels);
                }
                checks.push(a.finish(
                    &f.name,
                    CheckKind::Trajectory,
                    &format!(
                        "time derivatives of the output simulated by RK4 (dt = {} s, {} s, u = u_trim + {} scale sin(w t))",
                        trajectory::DT,
                        trajectory::DURATION,
                        trajectory::AMPLITUDE
                    ),
                ));
            }
        }
        let patterns: Vec<PatternResult> = patterns.into_iter().map(|a| a.finish(model)).collect();
        let passed = checks.iter().all(|c| c.passed) && patterns.iter().all(|p| p.passed);
        Report {
            model: model.name.clone(),
            seed: self.options.seed,
            random_points: self.options.points,
            state_names: model.spec.states.iter().map(|s| s.name.clone()).collect(),
            input_names: model.spec.inputs.iter().map(|s| s.name.clone()).collect(),
            param_names: model.spec.params.iter().map(|s| s.name.clone()).collect(),
            param_nominal: model.spec.params.iter().map(|s| s.nominal).collect(),
            param_spread: self.options.param_spread,
            points: points
                .into_iter()
                .map(|(label, p)| PointRecord {
                    label,
                    x: p.x,
                    u: p.u,
                    p: p.p,
                })
                .collect(),
            checks,
            skipped: plan.skipped,
            patterns,
            method: method_notes(),
            passed,
        }
    }
}

fn method_notes() -> Vec<String> {
    vec![
        format!(
            "Finite differences: central, steps h, h/2, h/4 with h = {} x the variable's scale (its envelope width), \
             Richardson R = (4 D(h/2) - D(h)) / 3 twice; truncation estimate |R2 - R1|; rounding bound \
             (4 r(h/4) + r(h/2)) / 3 with r(s) = (e(+s) + e(-s)) / 2s from the running rounding bound e of the differenced function.",
            crate::finite_diff::STEP
        ),
        "Lie steps: the previous row differenced in time along F(x, u), with a time step that moves the fastest state \
         by the same fraction of its scale; G by central differences in u of y^(r) (affine in u, so exact but for the \
         errors of the two y^(r))."
            .into(),
        "Dual numbers: Dual64 (first derivatives), HyperDual64 (second), Dual3 over Dual64 in time along the flow of F \
         (Lie derivatives, f and G), all over the verifier's tape of the model-written vector field and outputs only."
            .into(),
        "Rounding: first-order running error analysis of each evaluation (u = 2^-53 per operation, 2u per library call); \
         the tolerance of an exact comparison is the candidate's bound plus the reference's (a dual evaluation's bound \
         is taken equal to the candidate's)."
            .into(),
        "Tolerance = truncation estimate + rounding bound, per point; an entry passes when every compared point is within it."
            .into(),
        "Sparsity patterns: at every point, each entry a pattern leaves out (the mirror of a listed entry of a \
         Hessian's upper triangle counts as listed) must have a reference value within the tolerance of the \
         function's finite-difference check (its dual-number check where there is none); each value of \
         `<name>_sparse` must be the dense function's at its entry, bit for bit; a listed entry that is exactly 0 \
         at every point is reported as a warning, not a failure (a pattern may hold more than the nonzeros: a \
         solver given it is still right)."
            .into(),
        "Undefined: where a difference stencil crosses the boundary of a piecewise definition, or a point lies on one \
         (dual numbers), the derivative is reported undefined there and not compared."
            .into(),
    ]
}

/// The results of one check so far, sample row by sample row.
struct Aggregate {
    entries: Vec<EntryResult>,
    worst_ratio: Vec<f64>,
    undefined: Vec<UndefinedAt>,
}

impl Aggregate {
    fn new(labels: &[String]) -> Self {
        Aggregate {
            entries: labels
                .iter()
                .map(|l| EntryResult {
                    entry: l.clone(),
                    compared: 0,
                    undefined: 0,
                    max_abs_error: 0.0,
                    max_rel_error: None,
                    worst: None,
                    passed: true,
                })
                .collect(),
            worst_ratio: vec![-1.0f64; labels.len()],
            undefined: Vec::new(),
        }
    }

    /// Folds in the samples of one place (a point or a time), one per entry.
    fn add(&mut self, at: At, row: &[Sample], labels: &[String]) {
        let (point, time) = match at {
            At::Point(p) => (Some(p), None),
            At::Time(t) => (None, Some(t)),
        };
        let mut missing: Vec<(String, &'static str)> = Vec::new();
        for (k, s) in row.iter().enumerate() {
            let e = &mut self.entries[k];
            match *s {
                Sample::Undefined(why) => {
                    e.undefined += 1;
                    missing.push((labels[k].clone(), why));
                }
                Sample::Compared {
                    candidate,
                    reference,
                    trunc,
                    round,
                } => {
                    e.compared += 1;
                    let abs = (candidate - reference).abs();
                    let tol = trunc + round;
                    let ok = abs <= tol && candidate.is_finite() && reference.is_finite();
                    e.passed &= ok;
                    if abs.is_nan() || abs > e.max_abs_error {
                        e.max_abs_error = abs;
                    }
                    if reference != 0.0 {
                        let rel = abs / reference.abs();
                        e.max_rel_error = Some(e.max_rel_error.map_or(rel, |m: f64| m.max(rel)));
                    }
                    let ratio = if !ok && !abs.is_finite() {
                        f64::INFINITY
                    } else if abs == 0.0 {
                        0.0
                    } else {
                        abs / tol
                    };
                    if ratio > self.worst_ratio[k] {
                        self.worst_ratio[k] = ratio;
                        e.worst = Some(Worst {
                            point,
                            time,
                            candidate,
                            reference,
                            abs_error: abs,
                            tolerance: tol,
                            trunc,
                            round,
                        });
                    }
                }
            }
        }
        // One line per reason at this place.
        let mut reasons: Vec<&'static str> = missing.iter().map(|m| m.1).collect();
        reasons.dedup();
        for why in reasons {
            self.undefined.push(UndefinedAt {
                point,
                time,
                entries: missing
                    .iter()
                    .filter(|m| m.1 == why)
                    .map(|m| m.0.clone())
                    .collect(),
                reason: why.to_string(),
            });
        }
    }

    fn finish(self, function: &str, kind: CheckKind, reference: &str) -> CheckResult {
        let passed = self.entries.iter().all(|e| e.passed);
        CheckResult {
            function: function.to_string(),
            check: kind,
            reference: reference.to_string(),
            entries: self.entries,
            undefined: self.undefined,
            passed,
        }
    }
}

/// The check of one sparse form so far, point by point.
struct PatternAggregate {
    function: usize,
    /// The derivative check whose references the left-out entries are held to.
    reference: Option<usize>,
    /// That check in words.
    reference_text: String,
    /// Whether each dense entry (row-major) is listed, mirrors included.
    listed: Vec<bool>,
    /// The dense entry (row-major) of each nonzero.
    dense_index: Vec<usize>,
    malformed: Option<String>,
    points: usize,
    /// Per dense entry left out: points beyond tolerance, and the worst of them.
    missing: Vec<(usize, Option<Excess>)>,
    /// Per nonzero: seen nonzero at some point.
    nonzero: Vec<bool>,
    /// Per nonzero: the first point where sparse and dense differ.
    mismatch: Vec<Option<(usize, f64, f64)>>,
}

/// What one point gives: the samples of each check, and the (dense, sparse) values of each
/// function whose pattern is checked.
type PointResults = (Vec<Vec<Sample>>, Vec<(Vec<f64>, Vec<f64>)>);

/// A left-out entry's reference value beyond its tolerance at a point.
#[derive(Debug, Clone, Copy)]
struct Excess {
    point: usize,
    /// `|reference| / tolerance`.
    ratio: f64,
    reference: f64,
    tolerance: f64,
}

impl PatternAggregate {
    fn new(model: &Model, plan: &Plan, k: usize) -> Self {
        let f = &model.functions[k];
        let len = f.len();
        let (malformed, listed, dense_index) = match &f.sparse {
            Some(s) => {
                let malformed = s.malformed().or_else(|| {
                    (s.rows * s.cols != len).then(|| {
                        format!(
                            "the pattern is of a {} x {} matrix, the function returns {len} values",
                            s.rows, s.cols
                        )
                    })
                });
                let mut listed = vec![false; len];
                let mut dense_index = Vec::new();
                if malformed.is_none() {
                    for (&i, &j) in s.row.iter().zip(&s.col) {
                        listed[i * s.cols + j] = true;
                        dense_index.push(i * s.cols + j);
                        if s.upper_triangle {
                            listed[j * s.cols + i] = true;
                        }
                    }
                }
                (malformed, listed, dense_index)
            }
            None => (Some("no sparse form".into()), vec![false; len], Vec::new()),
        };
        let nnz = dense_index.len();
        let reference = [CheckKind::FiniteDifference, CheckKind::Dual]
            .iter()
            .find_map(|&kind| {
                plan.checks
                    .iter()
                    .position(|c| c.function == k && c.kind == kind)
            });
        let reference_text = match reference {
            Some(ci) => format!(
                "{} of {}",
                plan.checks[ci].kind.name(),
                plan.checks[ci].reference
            ),
            None => "none: the function has no derivative check".to_string(),
        };
        PatternAggregate {
            function: k,
            reference,
            reference_text,
            listed,
            dense_index,
            malformed,
            points: 0,
            missing: vec![(0, None); len],
            nonzero: vec![false; nnz],
            mismatch: vec![None; nnz],
        }
    }

    /// The dense and the sparse values at a point.
    fn values(&self, model: &Model, at: &Point) -> (Vec<f64>, Vec<f64>) {
        let f = &model.functions[self.function];
        let sparse = f.sparse.as_ref().map_or_else(Vec::new, |s| s.call(at));
        (f.call(at), sparse)
    }

    fn add(
        &mut self,
        point: usize,
        dense: &[f64],
        sparse: &[f64],
        reference: Option<(&crate::plan::Check, &[Sample])>,
    ) {
        if self.malformed.is_some() {
            return;
        }
        self.points += 1;
        if let Some((check, samples)) = reference {
            for (&e, sample) in check.entries.iter().zip(samples) {
                let Sample::Compared {
                    reference,
                    trunc,
                    round,
                    ..
                } = *sample
                else {
                    continue;
                };
                if self.listed.get(e).copied().unwrap_or(true) {
                    continue;
                }
                let tol = trunc + round;
                let abs = reference.abs();
                if abs > tol || !reference.is_finite() {
                    let ratio = if tol > 0.0 { abs / tol } else { f64::INFINITY };
                    let m = &mut self.missing[e];
                    m.0 += 1;
                    if m.1.is_none_or(|w| ratio > w.ratio) {
                        m.1 = Some(Excess {
                            point,
                            ratio,
                            reference,
                            tolerance: tol,
                        });
                    }
                }
            }
        }
        for (k, &v) in sparse.iter().enumerate() {
            if v != 0.0 {
                self.nonzero[k] = true;
            }
            if self.mismatch[k].is_none() {
                let d = self.dense_at(k, dense);
                if d.to_bits() != v.to_bits() {
                    self.mismatch[k] = Some((point, v, d));
                }
            }
        }
    }

    /// The dense function's value of nonzero `k` (NaN if the sparse function returned more
    /// values than the pattern lists).
    fn dense_at(&self, k: usize, dense: &[f64]) -> f64 {
        self.dense_index
            .get(k)
            .and_then(|&e| dense.get(e))
            .copied()
            .unwrap_or(f64::NAN)
    }

    fn finish(self, model: &Model) -> PatternResult {
        let f = &model.functions[self.function];
        let s = f.sparse.as_ref();
        let label = |e: usize| f.entry_label(e);
        let missing: Vec<MissingEntry> = self
            .missing
            .iter()
            .enumerate()
            .filter_map(|(e, (n, w))| {
                w.map(|w| MissingEntry {
                    entry: label(e),
                    points: *n,
                    worst_point: w.point,
                    reference: w.reference,
                    tolerance: w.tolerance,
                })
            })
            .collect();
        let value_mismatches: Vec<ValueMismatch> = self
            .mismatch
            .iter()
            .enumerate()
            .filter_map(|(k, m)| {
                m.map(|(point, sparse, dense)| ValueMismatch {
                    entry: label(self.dense_index[k]),
                    point,
                    sparse,
                    dense,
                })
            })
            .collect();
        let never_nonzero: Vec<String> = if self.points == 0 {
            Vec::new()
        } else {
            self.nonzero
                .iter()
                .enumerate()
                .filter(|(_, seen)| !**seen)
                .map(|(k, _)| label(self.dense_index[k]))
                .collect()
        };
        let reference = self.reference_text;
        let passed = self.malformed.is_none() && missing.is_empty() && value_mismatches.is_empty();
        PatternResult {
            function: f.name.clone(),
            sparse_function: s.map_or_else(String::new, |s| s.name.clone()),
            rows: s.map_or(0, |s| s.rows),
            cols: s.map_or(0, |s| s.cols),
            nnz: s.map_or(0, |s| s.nnz()),
            upper_triangle: s.is_some_and(|s| s.upper_triangle),
            reference,
            points: self.points,
            malformed: self.malformed,
            missing,
            never_nonzero,
            value_mismatches,
            passed,
        }
    }
}
