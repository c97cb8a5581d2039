//! A small conic program with named constraints, solved by clarabel.
//!
//! Every constraint is written over affine expressions `e(x) = c + sum_j a_j x_j`:
//! `e >= 0` (nonnegative cone), `(e_0, e_1, ..) in SOC` (`e_0 >= |(e_1, ..)|`), or a symmetric
//! matrix of affine entries that must be positive semidefinite (only with the `lmi` feature).
//! Clarabel's form is `A x + s = b, s in K`, so each expression gives `b = c` and `A = -a`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::GainError;

/// A decision variable of the gain program. Indices count from 0 (`K(0)` is `k1`,
/// `Bandwidth(0)` is `1/tau2`, `Eta(0)` is `eta_1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Var {
    /// A scalar feedback gain `k_i` (1/s).
    K(usize),
    /// A diagonal entry `K_i[c][c]` of a 2x2 matrix gain (1/s).
    KDiag(usize, usize),
    /// The off-diagonal entry `K_i[0][1] = K_i[1][0]` of a 2x2 matrix gain (1/s).
    KOff(usize),
    /// A filter bandwidth `1/tau_{i+2}` (1/s).
    Bandwidth(usize),
    /// A leakage `eta_i`.
    Eta(usize),
    /// `p_i = eta_i gamma_i`, the smallest eigenvalue of `P_i = eta_i Gamma_i` (1/s).
    Leak(usize),
    /// The decay rate `alpha0` (1/s).
    Alpha0,
    /// The Charnes-Cooper scale `t = 1/alpha0` (s).
    Scale,
}

/// An affine expression `constant + sum coef * var`.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Affine {
    pub constant: f64,
    pub terms: Vec<(Var, f64)>,
}

impl Affine {
    pub fn constant(c: f64) -> Self {
        Affine {
            constant: c,
            terms: Vec::new(),
        }
    }
    pub fn var(v: Var) -> Self {
        Affine {
            constant: 0.0,
            terms: vec![(v, 1.0)],
        }
    }
    /// `self + coef * v`.
    pub fn plus(mut self, coef: f64, v: Var) -> Self {
        self.terms.push((v, coef));
        self
    }
    /// `self + c`.
    pub fn add(mut self, c: f64) -> Self {
        self.constant += c;
        self
    }
    /// `self + other`.
    pub fn sum(mut self, other: &Affine) -> Self {
        self.constant += other.constant;
        self.terms.extend_from_slice(&other.terms);
        self
    }
    pub fn eval(&self, value: impl Fn(Var) -> f64) -> f64 {
        self.constant + self.terms.iter().map(|(v, a)| a * value(*v)).sum::<f64>()
    }
    /// The Charnes-Cooper image: with `t = 1/alpha0` and `y = t x`, `t e(x)` is affine in
    /// `(y, t)`: the constant multiplies `t`, and the `alpha0` coefficient becomes the constant.
    pub fn homogenised(&self) -> Affine {
        let mut out = Affine::constant(0.0);
        if self.constant != 0.0 {
            out.terms.push((Var::Scale, self.constant));
        }
        for (v, a) in &self.terms {
            match v {
                Var::Alpha0 => out.constant += a,
                other => out.terms.push((*other, *a)),
            }
        }
        out
    }
}

/// Why a constraint is in the program; the infeasibility explanation groups by this.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// A bound the user wrote (or a default bound).
    Bound,
    /// The controller's sample-time floor on `tau_i`.
    Floor,
    /// The required `alpha0 >= alpha0_min`.
    Requirement,
    /// A condition of the stability proof.
    Condition,
    /// A modelling identity (for example `p_i` within `eta_i` times the `Gamma` bounds).
    Identity,
    /// The fixed optimum of an earlier stage (lexicographic second stage).
    Stage,
}

/// A constraint's name in plain words and its role.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Label {
    pub text: String,
    pub role: Role,
    /// The two rows of one range share a key: their duals net out (a fixed value has both
    /// rows tight, and only the difference of their weights means anything).
    pub pair: Option<String>,
}

impl Label {
    pub fn new(role: Role, text: impl Into<String>) -> Self {
        Label {
            text: text.into(),
            role,
            pair: None,
        }
    }

    /// This row and another with the same `key` are the two sides of one range.
    pub fn paired(mut self, key: &str) -> Self {
        self.pair = Some(key.to_string());
        self
    }
}

/// A constraint over affine expressions.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Constraint {
    /// `e >= 0`.
    NonNeg(Affine),
    /// `e[0] >= |e[1..]|`.
    Soc(Vec<Affine>),
    /// The symmetric matrix (full, row-major, `n x n`) is positive semidefinite.
    Psd(usize, Vec<Affine>),
}

/// A conic program: minimise `objective` subject to named constraints.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Program {
    pub constraints: Vec<(Constraint, Label)>,
    pub objective: Affine,
}

/// A solved program.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Outcome {
    /// An optimal point: variable values, the objective, and each constraint's dual weight
    /// (the objective's sensitivity to loosening it; zero for constraints that do not limit it).
    Optimal {
        x: Vec<(Var, f64)>,
        objective: f64,
        duals: Vec<f64>,
    },
    /// Primal infeasible: each constraint's weight in the certificate (max normalised to 1)
    /// and the certificate's gap (the weighted sum of the constraints reads `0 <= -gap`).
    Infeasible { weights: Vec<f64>, gap: f64 },
}

impl Program {
    pub fn push(&mut self, c: Constraint, label: Label) {
        self.constraints.push((c, label));
    }
    /// `e >= 0`.
    pub fn nonneg(&mut self, e: Affine, label: Label) {
        self.push(Constraint::NonNeg(e), label);
    }

    fn variables(&self) -> Vec<Var> {
        let mut vars: Vec<Var> = Vec::new();
        let mut see = |e: &Affine| {
            for (v, _) in &e.terms {
                if !vars.contains(v) {
                    vars.push(*v);
                }
            }
        };
        see(&self.objective);
        for (c, _) in &self.constraints {
            match c {
                Constraint::NonNeg(e) => see(e),
                Constraint::Soc(es) | Constraint::Psd(_, es) => es.iter().for_each(&mut see),
            }
        }
        vars
    }

    /// The Charnes-Cooper image of the program, for minimising `objective / alpha0`.
    pub fn homogenised(&self) -> Program {
        let map = |es: &Vec<Affine>| es.iter().map(Affine::homogenised).collect();
        let mut out = Program {
            constraints: self
                .constraints
                .iter()
                .map(|(c, l)| {
                    let c = match c {
                        Constraint::NonNeg(e) => Constraint::NonNeg(e.homogenised()),
                        Constraint::Soc(es) => Constraint::Soc(map(es)),
                        Constraint::Psd(n, es) => Constraint::Psd(*n, map(es)),
                    };
                    (c, l.clone())
                })
                .collect(),
            objective: self.objective.homogenised(),
        };
        out.nonneg(
            Affine::var(Var::Scale),
            Label::new(Role::Identity, "t = 1/alpha0 >= 0"),
        );
        out
    }

    /// Solves with clarabel.
    pub fn solve(&self) -> Result<Outcome, GainError> {
        let vars = self.variables();
        let n = vars.len();
        let col = |v: &Var| vars.iter().position(|w| w == v).unwrap_or(0);
        let (mut rows, mut cols, mut vals, mut b) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut row_of = |e: &Affine, b: &mut Vec<f64>, scale: f64| {
            let r = b.len();
            b.push(scale * e.constant);
            for (v, a) in &e.terms {
                rows.push(r);
                cols.push(col(v));
                vals.push(-scale * a);
            }
        };
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        // Row ranges of each constraint, to read its dual block back.
        let mut spans = Vec::with_capacity(self.constraints.len());
        let mut nonneg = 0;
        for (c, _) in &self.constraints {
            if let Constraint::NonNeg(e) = c {
                spans.push((b.len(), 1));
                row_of(e, &mut b, 1.0);
                nonneg += 1;
            } else {
                spans.push((0, 0));
            }
        }
        if nonneg > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(nonneg));
        }
        for (i, (c, _)) in self.constraints.iter().enumerate() {
            match c {
                Constraint::NonNeg(_) => {}
                Constraint::Soc(es) => {
                    spans[i] = (b.len(), es.len());
                    es.iter().for_each(|e| row_of(e, &mut b, 1.0));
                    cones.push(SupportedConeT::SecondOrderConeT(es.len()));
                }
                Constraint::Psd(dim, es) => {
                    // Upper triangle by columns, off-diagonals times sqrt(2).
                    let start = b.len();
                    for j in 0..*dim {
                        for r in 0..=j {
                            let s = if r == j {
                                1.0
                            } else {
                                std::f64::consts::SQRT_2
                            };
                            row_of(&es[r * dim + j], &mut b, s);
                        }
                    }
                    spans[i] = (start, b.len() - start);
                    #[cfg(feature = "lmi")]
                    cones.push(SupportedConeT::PSDTriangleConeT(*dim));
                    #[cfg(not(feature = "lmi"))]
                    return Err(GainError::FeatureMissing);
                }
            }
        }
        let m = b.len();
        let mut q = vec![0.0; n];
        for (v, coef) in &self.objective.terms {
            q[col(v)] += coef;
        }
        let a = CscMatrix::new_from_triplets(m, n, rows.clone(), cols.clone(), vals.clone());
        let (status, x, z, obj) = run(n, &q, &a, &b, &cones)?;
        let block_norms = |z: &[f64]| -> Vec<f64> {
            spans
                .iter()
                .map(|&(s, len)| z[s..s + len].iter().map(|v| v * v).sum::<f64>().sqrt())
                .collect()
        };
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Outcome::Optimal {
                x: vars.iter().copied().zip(x).collect(),
                objective: obj + self.objective.constant,
                duals: block_norms(&z),
            }),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                // Clarabel's certificate is valid but spread over many rows. The sparsest
                // certificate solves its own conic program in z (m unknowns):
                //   minimise the total weight  subject to  A^T z = 0,  b^T z = -1,  z in K*
                // (the cones are self-dual). Its support is the conflict.
                let mut frows = cols;
                let mut fcols = rows;
                let mut fvals = vals;
                let mut fb = vec![0.0; n];
                for (j, bj) in b.iter().enumerate() {
                    frows.push(n);
                    fcols.push(j);
                    fvals.push(*bj);
                }
                fb.push(-1.0);
                for j in 0..m {
                    frows.push(n + 1 + j);
                    fcols.push(j);
                    fvals.push(-1.0);
                    fb.push(0.0);
                }
                let fa = CscMatrix::new_from_triplets(n + 1 + m, m, frows, fcols, fvals);
                let mut fcones = vec![SupportedConeT::ZeroConeT(n + 1)];
                fcones.extend(cones.iter().cloned());
                // The weight of a constraint: z_i (nonnegative row), z_0 (second-order cone,
                // which bounds |z|), or the trace (PSD block).
                let mut fq = vec![0.0; m];
                for ((c, _), &(start, len)) in self.constraints.iter().zip(&spans) {
                    match c {
                        Constraint::NonNeg(_) | Constraint::Soc(_) => fq[start] = 1.0,
                        Constraint::Psd(dim, _) => {
                            let mut k = start;
                            for j in 0..*dim {
                                k += j;
                                fq[k] = 1.0;
                                k += 1;
                            }
                            debug_assert_eq!(k, start + len);
                        }
                    }
                }
                let (fstatus, z, _, _) = run(m, &fq, &fa, &fb, &fcones)?;
                if !matches!(fstatus, SolverStatus::Solved | SolverStatus::AlmostSolved) {
                    return Err(GainError::Solver(format!(
                        "infeasible, but the certificate program stopped with status {fstatus:?}"
                    )));
                }
                let raw: Vec<f64> = self
                    .constraints
                    .iter()
                    .zip(&spans)
                    .map(|(_, &(start, len))| (start..start + len).map(|k| fq[k] * z[k]).sum())
                    .collect();
                let max = raw.iter().copied().fold(0.0, f64::max);
                if max <= 0.0 {
                    return Err(GainError::Solver("empty infeasibility certificate".into()));
                }
                // b^T z = -1, so with the weights divided by max the sum reads 0 <= -1/max.
                Ok(Outcome::Infeasible {
                    weights: raw.iter().map(|w| w / max).collect(),
                    gap: 1.0 / max,
                })
            }
            other => Err(GainError::Solver(format!(
                "clarabel stopped with status {other:?}"
            ))),
        }
    }
}

/// One clarabel solve of `min q.x  s.t.  A x + s = b, s in cones`: status, x, z, objective.
fn run(
    n: usize,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<(SolverStatus, Vec<f64>, Vec<f64>, f64), GainError> {
    let p = CscMatrix::zeros((n, n));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| GainError::Solver(format!("settings: {e:?}")))?;
    let mut solver = DefaultSolver::new(&p, q, a, b, cones, settings)
        .map_err(|e| GainError::Solver(format!("setup: {e}")))?;
    solver.solve();
    let sol = &solver.solution;
    Ok((sol.status, sol.x.clone(), sol.z.clone(), sol.obj_val))
}
