//! A verification run: points, checks in parallel, and the report.
//!
//! The points are drawn first, in order, from a ChaCha8 stream seeded by the user; the
//! checks run in parallel over points and the results are collected in point order, so the
//! report is the same for a given seed whatever the number of threads.

use crate::error::VerifyError;
use crate::model::Model;
use crate::plan::{self, CheckKind, Plan};
use crate::report::{CheckResult, EntryResult, PointRecord, Report, UndefinedAt, Worst};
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

impl Verification {
    /// Checks the options against the model.
    pub fn new(model: Model, options: VerifyOptions) -> Result<Verification, VerifyError> {
        if options.points == 0 {
            return Err(VerifyError::NoPoints(0));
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
        let per_point: Vec<Vec<Vec<Sample>>> = points
            .par_iter()
            .map(|(_, p)| {
                plan.checks
                    .iter()
                    .map(|c| run::run_check(model, &plan, c, p))
                    .collect()
            })
            .collect();
        let mut checks = Vec::new();
        for (ci, c) in plan.checks.iter().enumerate() {
            let f = &model.functions[c.function];
            let labels: Vec<String> = c.entries.iter().map(|&e| f.entry_label(e)).collect();
            let samples = per_point
                .iter()
                .enumerate()
                .map(|(p, s)| (At::Point(p), &s[ci]));
            checks.push(aggregate(&f.name, c.kind, &c.reference, &labels, samples));
        }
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
                let samples = run
                    .times
                    .iter()
                    .zip(&run.samples)
                    .map(|(t, s)| (At::Time(*t), s));
                checks.push(aggregate(
                    &f.name,
                    CheckKind::Trajectory,
                    &format!(
                        "time derivatives of the output simulated by RK4 (dt = {} s, {} s, u = u_trim + {} scale sin(w t))",
                        trajectory::DT,
                        trajectory::DURATION,
                        trajectory::AMPLITUDE
                    ),
                    &labels,
                    samples,
                ));
            }
        }
        let passed = checks.iter().all(|c| c.passed);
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
        "Undefined: where a difference stencil crosses the boundary of a piecewise definition, or a point lies on one \
         (dual numbers), the derivative is reported undefined there and not compared."
            .into(),
    ]
}

fn aggregate<'a>(
    function: &str,
    kind: CheckKind,
    reference: &str,
    labels: &[String],
    samples: impl Iterator<Item = (At, &'a Vec<Sample>)>,
) -> CheckResult {
    let mut entries: Vec<EntryResult> = labels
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
        .collect();
    let mut worst_ratio = vec![-1.0f64; labels.len()];
    let mut undefined: Vec<UndefinedAt> = Vec::new();
    for (at, row) in samples {
        let (point, time) = match at {
            At::Point(p) => (Some(p), None),
            At::Time(t) => (None, Some(t)),
        };
        let mut missing: Vec<(String, &'static str)> = Vec::new();
        for (k, s) in row.iter().enumerate() {
            let e = &mut entries[k];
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
                    if ratio > worst_ratio[k] {
                        worst_ratio[k] = ratio;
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
            undefined.push(UndefinedAt {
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
    let passed = entries.iter().all(|e| e.passed);
    CheckResult {
        function: function.to_string(),
        check: kind,
        reference: reference.to_string(),
        entries,
        undefined,
        passed,
    }
}
