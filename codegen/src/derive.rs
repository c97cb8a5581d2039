//! Derivations: from the spec of a model to the nodes of each function to generate.
//!
//! Input-output linearization follows the usual definitions with `F0 = F(x, 0)` and `g_j =
//! dF/du_j`: for each output `h` the relative degree `r` is the least `k` with `L_g
//! L_F0^(k-1) h` not identically zero (structurally, after simplification). Then `h^(r) =
//! L_F0^r h + sum_j L_gj L_F0^(r-1) h u_j`, that is `f` and the row of `G`. This needs `F`
//! affine in `u` only in the equations the derivatives reach: those of the states that some
//! `L_F0^k h`, `k < r`, depends on. An output that depends on the inputs directly has
//! relative degree 0: `f = h(x, 0)` and `G = dh/du`, when `h` is affine in `u`.

use crate::diff::{derivative, gradient, hessian, jacobian, lie_derivative};
use crate::error::{Diag, Pos};
use crate::expr::{Graph, NodeId, Var};
use crate::model::{FunctionKind, FunctionSpec, ModelSpec};
use crate::sparse::{Sparsity, Triangle};
use rustc_hash::FxHashMap;

/// A block of outputs of a generated function: a scalar, a vector or a matrix (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Name, as in the model's words (`f`, `G`, `J`).
    pub name: String,
    /// `[]` scalar, `[n]` vector, `[rows, cols]` matrix.
    pub shape: Vec<usize>,
    /// The entries, row-major.
    pub nodes: Vec<NodeId>,
    /// What the entries are, for the doc comment.
    pub layout: String,
    /// The name of each index along each dimension (`axes[0]` the rows, `axes[1]` the
    /// columns), for tools that label values (`dynsurf eval`); empty for a scalar.
    pub axes: Vec<Vec<String>>,
}

/// One function to emit.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneratedFunction {
    /// Its name.
    pub name: String,
    /// Doc lines: the model's, then what each block holds.
    pub doc: Vec<String>,
    /// Whether it reads the inputs `u` (then it takes `u` after `x`).
    pub uses_input: bool,
    /// The returned blocks (a tuple when more than one).
    pub blocks: Vec<Block>,
    /// For a Jacobian or a Hessian, the structural nonzeros of its one block: the emitters
    /// print `<name>_sparse` and the pattern beside the dense function (see [`crate::sparse`]).
    pub sparsity: Option<Sparsity>,
}

/// The derivative chain of one output in an input-output linearization.
#[derive(Clone, Debug, PartialEq)]
pub struct LieDerivative {
    /// `chain[k] = L_F0^k h` for `k = 0..r`, then `chain[r] = f`.
    pub chain: Vec<NodeId>,
    /// The row of G: `L_gj L_F0^(r-1) h`.
    pub g_row: Vec<NodeId>,
    /// The relative degree.
    pub degree: usize,
}

struct Ctx<'a> {
    spec: &'a ModelSpec,
    g: &'a mut Graph,
    /// `F(x, 0)`, computed once.
    drift: Option<Vec<NodeId>>,
    /// `dF/du_j`, computed once.
    input_fields: Option<Vec<Vec<NodeId>>>,
}

/// The default most entries of one generated function ([`crate::Options::max_entries`]): a
/// 4096 x 4096 Jacobian. The emitted code holds every entry, and generating it takes about
/// 500 bytes of memory an entry.
pub const DEFAULT_MAX_ENTRIES: usize = 1 << 24;

/// The entries of a function of the spec: rows times columns of a Jacobian or Hessian, the
/// length of a vector (1 for a scalar), before deriving it.
pub fn entries(spec: &ModelSpec, f: &FunctionSpec) -> usize {
    let (nx, nu, ny) = (spec.states.len(), spec.inputs.len(), spec.outputs.len());
    match &f.kind {
        FunctionKind::Jacobian { of, wrt, .. } => of.len().saturating_mul(wrt.len()),
        FunctionKind::Hessian { wrt, .. } => wrt.len().saturating_mul(wrt.len()),
        FunctionKind::Gradient { wrt, .. } => wrt.len(),
        FunctionKind::VectorField => nx,
        FunctionKind::Outputs => ny,
        FunctionKind::LieDerivative { .. } => 1,
        // f, G and the coordinates of the transform.
        FunctionKind::IoLinearization { outputs, .. } => outputs
            .len()
            .saturating_mul(nu.saturating_add(1).saturating_add(nx)),
        FunctionKind::AppendixRoute { .. } => 2usize.saturating_mul(nu.saturating_add(1)),
    }
}

/// Derives every function of the spec, adding their nodes to its graph, each function within
/// [`DEFAULT_MAX_ENTRIES`] entries.
///
/// On every path out the spec holds its graph: on an error, or a panic (which goes on
/// unwinding), the graph is as it was before the call.
pub fn derive_all(spec: &mut ModelSpec) -> Result<Vec<GeneratedFunction>, Diag> {
    derive_all_with(spec, DEFAULT_MAX_ENTRIES)
}

/// [`derive_all`], each function within `max_entries` entries.
pub fn derive_all_with(
    spec: &mut ModelSpec,
    max_entries: usize,
) -> Result<Vec<GeneratedFunction>, Diag> {
    let mut g = std::mem::take(&mut spec.graph);
    let mark = g.mark();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        derive_into(spec, &mut g, max_entries)
    }));
    if !matches!(outcome, Ok(Ok(_))) {
        g.truncate(mark);
    }
    spec.graph = g;
    match outcome {
        Ok(result) => result,
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// [`derive_all`] with the graph apart from the spec.
fn derive_into(
    spec: &ModelSpec,
    g: &mut Graph,
    max_entries: usize,
) -> Result<Vec<GeneratedFunction>, Diag> {
    {
        let mut ctx = Ctx {
            spec,
            g,
            drift: None,
            input_fields: None,
        };
        let mut out = Vec::new();
        let functions = ctx.spec.functions.clone();
        for f in &functions {
            let entries = match &f.kind {
                FunctionKind::Jacobian { .. } | FunctionKind::Hessian { .. } => {
                    entries(ctx.spec, f)
                }
                _ => 0,
            };
            if entries > max_entries {
                return Err(Diag::entry_limit(f.span, &f.name, entries, max_entries));
            }
            ctx.function(f, &mut out)?;
            if ctx.g.over_budget() {
                return Err(Diag::node_limit(
                    f.span,
                    format!("deriving `{}`", f.name),
                    ctx.g.limit(),
                ));
            }
        }
        Ok(out)
    }
}

fn is_zero(g: &Graph, id: NodeId) -> bool {
    g.as_const(id) == Some(0.0)
}

impl Ctx<'_> {
    fn nx(&self) -> usize {
        self.spec.states.len()
    }

    fn nu(&self) -> usize {
        self.spec.inputs.len()
    }

    fn name_list(&self, vars: &[Var]) -> Vec<String> {
        vars.iter()
            .map(|&v| self.spec.var_name(v).to_string())
            .collect()
    }

    fn names(&self, vars: &[Var]) -> String {
        vars.iter()
            .map(|&v| self.spec.var_name(v))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn uses_input(&self, nodes: &[NodeId]) -> bool {
        nodes.iter().any(|&n| self.g.depends_on_inputs(n))
    }

    fn drift(&mut self) -> Vec<NodeId> {
        if let Some(d) = &self.drift {
            return d.clone();
        }
        let zero = self.g.constant(0.0);
        let with: FxHashMap<Var, NodeId> = (0..self.nu()).map(|j| (Var::Input(j), zero)).collect();
        let d: Vec<NodeId> = self
            .spec
            .field
            .iter()
            .map(|&fi| self.g.substitute(fi, &with))
            .collect();
        self.drift = Some(d.clone());
        d
    }

    /// `g_j = dF/du_j` for every input `j`, computed once. They depend on the inputs where
    /// an equation is not affine in them; [`Ctx::check_affine_where_reached`] refuses a
    /// derivative that reaches such an equation.
    fn input_fields(&mut self) -> Vec<Vec<NodeId>> {
        if let Some(gs) = &self.input_fields {
            return gs.clone();
        }
        let field = self.spec.field.clone();
        let gs: Vec<Vec<NodeId>> = (0..self.nu())
            .map(|j| {
                field
                    .iter()
                    .map(|&fi| derivative(self.g, fi, Var::Input(j)))
                    .collect()
            })
            .collect();
        self.input_fields = Some(gs.clone());
        gs
    }

    /// The states whose equation is not affine in the inputs.
    fn non_affine_states(&mut self) -> Vec<usize> {
        let gs = self.input_fields();
        (0..self.nx())
            .filter(|&i| gs.iter().any(|gj| self.g.depends_on_inputs(gj[i])))
            .collect()
    }

    /// The next derivative of `prev` along `F(x, u)` is `L_F0 prev + sum_j L_gj prev u_j`
    /// when every equation whose state `prev` depends on is affine in u: only those matter.
    fn check_affine_where_reached(
        &mut self,
        prev: NodeId,
        name: &str,
        span: Pos,
    ) -> Result<(), Diag> {
        for i in self.non_affine_states() {
            if self.g.depends_on(prev, Var::State(i)) {
                return Err(Diag::at(
                    span,
                    format!(
                        "the equation of `{}` is not affine in the inputs and the derivatives of `{name}` reach it, so y^(r) = f + G u does not hold",
                        self.spec.states[i].name
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The Lie chain of output `h` up to its relative degree. An output that depends on the
    /// inputs itself has relative degree 0: `y = h(x, 0) + (dh/du) u`, when affine in u.
    fn lie_chain(&mut self, h: NodeId, name: &str, span: Pos) -> Result<LieDerivative, Diag> {
        if self.g.depends_on_inputs(h) {
            let zero = self.g.constant(0.0);
            let with: FxHashMap<Var, NodeId> =
                (0..self.nu()).map(|j| (Var::Input(j), zero)).collect();
            let f = self.g.substitute(h, &with);
            let row: Vec<NodeId> = (0..self.nu())
                .map(|j| derivative(self.g, h, Var::Input(j)))
                .collect();
            if row.iter().any(|&n| self.g.depends_on_inputs(n)) {
                return Err(Diag::at(
                    span,
                    format!(
                        "output `{name}` is not affine in the inputs, so y = f + G u does not hold"
                    ),
                ));
            }
            return Ok(LieDerivative {
                chain: vec![f],
                g_row: row,
                degree: 0,
            });
        }
        let drift = self.drift();
        let gs = self.input_fields();
        let mut chain = vec![h];
        for k in 1..=self.nx() {
            let prev = chain[k - 1];
            self.check_affine_where_reached(prev, name, span)?;
            let row: Vec<NodeId> = gs
                .iter()
                .map(|gj| lie_derivative(self.g, prev, gj))
                .collect();
            let next = lie_derivative(self.g, prev, &drift);
            chain.push(next);
            if self.g.over_budget() {
                return Err(Diag::node_limit(
                    span,
                    format!("computing the Lie derivatives of `{name}`"),
                    self.g.limit(),
                ));
            }
            if row.iter().any(|&n| !is_zero(self.g, n)) {
                return Ok(LieDerivative {
                    chain,
                    g_row: row,
                    degree: k,
                });
            }
        }
        Err(Diag::at(
            span,
            format!(
                "output `{name}` has no relative degree: L_g L_f^k {name} vanishes identically for every k < {} (G is identically zero)",
                self.nx()
            ),
        ))
    }

    fn function(&mut self, f: &FunctionSpec, out: &mut Vec<GeneratedFunction>) -> Result<(), Diag> {
        let nx = self.nx();
        let nu = self.nu();
        let mut doc = Vec::new();
        if !f.doc.is_empty() {
            doc.push(f.doc.clone());
        }
        match &f.kind {
            FunctionKind::VectorField => {
                let nodes = self.spec.field.clone();
                let names: Vec<_> = self
                    .spec
                    .states
                    .iter()
                    .map(|s| format!("{}'", s.name))
                    .collect();
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&nodes),
                    sparsity: None,
                    blocks: vec![Block {
                        name: "dx".into(),
                        shape: vec![nx],
                        nodes,
                        layout: format!("`[{}]`", names.join(", ")),
                        axes: vec![names.clone()],
                    }],
                });
            }
            FunctionKind::Outputs => {
                if self.spec.outputs.is_empty() {
                    return Err(Diag::at(
                        f.span,
                        format!(
                            "`{}` returns the outputs, but the model declares none",
                            f.name
                        ),
                    ));
                }
                let nodes: Vec<NodeId> = self.spec.outputs.iter().map(|o| o.node).collect();
                let names: Vec<String> = self.spec.outputs.iter().map(|o| o.name.clone()).collect();
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&nodes),
                    sparsity: None,
                    blocks: vec![Block {
                        name: "y".into(),
                        shape: vec![names.len()],
                        nodes,
                        layout: format!("`[{}]`", names.join(", ")),
                        axes: vec![names],
                    }],
                });
            }
            FunctionKind::Jacobian { of_names, of, wrt } => {
                let j = jacobian(self.g, of, wrt);
                let nodes: Vec<NodeId> = j.into_iter().flatten().collect();
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&nodes),
                    sparsity: Some(Sparsity::of(of.len(), wrt.len(), Triangle::Full, |i, j| {
                        !is_zero(self.g, nodes[i * wrt.len() + j])
                    })),
                    blocks: vec![Block {
                        name: "J".into(),
                        shape: vec![of.len(), wrt.len()],
                        nodes,
                        axes: vec![of_names.clone(), self.name_list(wrt)],
                        layout: format!(
                            "`J[i][j] = d row_i / d col_j`, rows `[{}]`, columns `[{}]`",
                            of_names.join(", "),
                            self.names(wrt)
                        ),
                    }],
                });
            }
            FunctionKind::Gradient { of_text, of, wrt } => {
                let nodes = gradient(self.g, *of, wrt);
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&nodes),
                    sparsity: None,
                    blocks: vec![Block {
                        name: "grad".into(),
                        shape: vec![wrt.len()],
                        nodes,
                        axes: vec![self.name_list(wrt)],
                        layout: format!("`d({of_text}) / d[{}]`", self.names(wrt)),
                    }],
                });
            }
            FunctionKind::Hessian { of_text, of, wrt } => {
                let h = hessian(self.g, *of, wrt);
                let nodes: Vec<NodeId> = h.into_iter().flatten().collect();
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&nodes),
                    sparsity: Some(Sparsity::of(
                        wrt.len(),
                        wrt.len(),
                        Triangle::Upper,
                        |i, j| !is_zero(self.g, nodes[i * wrt.len() + j]),
                    )),
                    blocks: vec![Block {
                        name: "H".into(),
                        shape: vec![wrt.len(), wrt.len()],
                        nodes,
                        axes: vec![self.name_list(wrt), self.name_list(wrt)],
                        layout: format!(
                            "`H[i][j] = d2({of_text}) / d v_i d v_j` (symmetric), v = `[{}]`",
                            self.names(wrt)
                        ),
                    }],
                });
            }
            FunctionKind::LieDerivative { of_text, of, order } => {
                let field = self.spec.field.clone();
                let mut node = *of;
                for _ in 0..*order {
                    node = lie_derivative(self.g, node, &field);
                }
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: self.uses_input(&[node]),
                    sparsity: None,
                    blocks: vec![Block {
                        name: "lie".into(),
                        shape: vec![],
                        nodes: vec![node],
                        axes: Vec::new(),
                        layout: format!("`L_F^{order} ({of_text})` along `F(x, u)`"),
                    }],
                });
            }
            FunctionKind::IoLinearization {
                outputs,
                degrees,
                spans,
            } => {
                let mut chains = Vec::new();
                for (k, &j) in outputs.iter().enumerate() {
                    let o = self.spec.outputs[j].clone();
                    let chain = self.lie_chain(o.node, &o.name, spans[k])?;
                    let (want, at) = degrees[k];
                    if chain.degree != want {
                        return Err(Diag::at(
                            at,
                            format!(
                                "output `{}` has relative degree {}, not {want} as the spec asks",
                                o.name, chain.degree
                            ),
                        ));
                    }
                    chains.push(chain);
                }
                let ny = outputs.len();
                let onames: Vec<String> = outputs
                    .iter()
                    .map(|&j| self.spec.outputs[j].name.clone())
                    .collect();
                let inames: Vec<String> = self.spec.inputs.iter().map(|s| s.name.clone()).collect();
                let fs: Vec<NodeId> = chains.iter().map(|c| c.chain[c.degree]).collect();
                let gm: Vec<NodeId> = chains.iter().flat_map(|c| c.g_row.clone()).collect();
                let degs: Vec<String> = chains.iter().map(|c| c.degree.to_string()).collect();
                let mut doc_fg = doc.clone();
                doc_fg.push(format!(
                    "Outputs y = `[{}]` with relative degrees `[{}]`: `y^(r) = f(x) + G(x) u`.",
                    onames.join(", "),
                    degs.join(", ")
                ));
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc: doc_fg,
                    uses_input: false,
                    sparsity: None,
                    blocks: vec![
                        Block {
                            name: "f".into(),
                            shape: vec![ny],
                            nodes: fs,
                            axes: vec![onames.clone()],
                            layout: format!(
                                "`f[i] = y_i^(r_i)` at `u = 0`, rows `[{}]`",
                                onames.join(", ")
                            ),
                        },
                        Block {
                            name: "G".into(),
                            shape: vec![ny, nu],
                            nodes: gm,
                            axes: vec![onames.clone(), inames.clone()],
                            layout: format!(
                                "`G[i][j] = d y_i^(r_i) / d u_j`, rows `[{}]`, columns `[{}]`",
                                onames.join(", "),
                                inames.join(", ")
                            ),
                        },
                    ],
                });
                // With all degrees equal to r >= 1, the coordinates y, ..., y^(r-1) (none for
                // r = 0: the outputs are the linearization itself).
                let r = chains[0].degree;
                if r >= 1 && chains.iter().all(|c| c.degree == r) {
                    let nodes: Vec<NodeId> = (0..r)
                        .flat_map(|k| chains.iter().map(move |c| c.chain[k]))
                        .collect();
                    out.push(GeneratedFunction {
                        name: format!("{}_transform", f.name),
                        doc: vec![format!(
                            "The coordinates of the input-output linearization `{}`: `y`, `y'`, ... up to `y^(r-1)`.",
                            f.name
                        )],
                        uses_input: false,
                        sparsity: None,
                        blocks: vec![Block {
                            name: "xi".into(),
                            shape: vec![r, ny],
                            nodes,
                            axes: vec![
                                (0..r).map(|k| format!("y{}", "'".repeat(k))).collect(),
                                onames.clone(),
                            ],
                            layout: format!(
                                "`xi[k][i] = y_i^(k)` (k-th time derivative), outputs `[{}]`",
                                onames.join(", ")
                            ),
                        }],
                    });
                }
            }
            FunctionKind::AppendixRoute {
                velocity,
                flight_path,
                over,
                span,
            } => {
                let (f_nodes, g_nodes) = self.appendix(*velocity, *flight_path, over, *span)?;
                let inames: Vec<String> = self.spec.inputs.iter().map(|s| s.name.clone()).collect();
                let (vn, gn) = (
                    self.spec.states[*velocity].name.clone(),
                    self.spec.states[*flight_path].name.clone(),
                );
                let appendix_rows = vec![format!("{vn}'''"), format!("({vn} sin {gn})'''")];
                doc.push(format!(
                    "Rows: `{vn}'''` and `({vn} sin {gn})'''`, from `{vn}''' = W1 . x5'' + x5'^T Omega2 x5'` and the product rule for `{vn} sin {gn}`, x5 = `[{}]`.",
                    self.names(over)
                ));
                out.push(GeneratedFunction {
                    name: f.name.clone(),
                    doc,
                    uses_input: false,
                    sparsity: None,
                    blocks: vec![
                        Block {
                            name: "f".into(),
                            shape: vec![2],
                            nodes: f_nodes,
                            axes: vec![appendix_rows.clone()],
                            layout: "`f` at `u = 0`".into(),
                        },
                        Block {
                            name: "G".into(),
                            shape: vec![2, nu],
                            nodes: g_nodes,
                            axes: vec![appendix_rows, inames.clone()],
                            layout: format!(
                                "`G[i][j] = d row_i / d u_j`, columns `[{}]`",
                                inames.join(", ")
                            ),
                        },
                    ],
                });
            }
        }
        Ok(())
    }

    /// The paper's appendix route (DESIGN.md section 2), with the typo in (10) fixed.
    fn appendix(
        &mut self,
        vi: usize,
        gi: usize,
        over: &[Var],
        span: Pos,
    ) -> Result<(Vec<NodeId>, Vec<NodeId>), Diag> {
        let field = self.spec.field.clone();
        let z: Vec<usize> = over
            .iter()
            .map(|v| match v {
                Var::State(i) => Ok(*i),
                _ => Err(Diag::at(span, "the appendix route runs over states only")),
            })
            .collect::<Result<_, _>>()?;
        for (s, what) in [(vi, "velocity"), (gi, "flight-path angle")] {
            for i in 0..self.nx() {
                if !z.contains(&i) && self.g.depends_on(field[s], Var::State(i)) {
                    return Err(Diag::at(
                        span,
                        format!(
                            "the {what}'s equation depends on `{}`, which is not in the route's variables",
                            self.spec.states[i].name
                        ),
                    ));
                }
            }
        }
        // z' = F_z(x), z'' = L_F F_z along the full field (affine in u).
        let zd: Vec<NodeId> = z.iter().map(|&i| field[i]).collect();
        let zdd: Vec<NodeId> = zd
            .iter()
            .map(|&n| lie_derivative(self.g, n, &field))
            .collect();
        let second = |ctx: &mut Self, s: usize| -> (NodeId, NodeId, NodeId) {
            let grad = gradient(ctx.g, field[s], over);
            let hess = hessian(ctx.g, field[s], over);
            let d1 = field[s];
            let d2 = dot(ctx.g, &grad, &zd);
            let lin = dot(ctx.g, &grad, &zdd);
            let mut quad = ctx.g.constant(0.0);
            for (i, row) in hess.iter().enumerate() {
                let hrow = dot(ctx.g, row, &zd);
                if is_zero(ctx.g, hrow) {
                    continue;
                }
                let t = ctx.g.mul(zd[i], hrow);
                quad = ctx.g.add(quad, t);
            }
            let d3 = ctx.g.add(lin, quad);
            (d1, d2, d3)
        };
        let (v1, v2, v3) = second(self, vi);
        let (g1, g2, g3) = second(self, gi);
        let g = &mut *self.g;
        let v = g.var(Var::State(vi));
        let gam = g.var(Var::State(gi));
        let s = g.unary(crate::expr::Func::Sin, gam);
        let c = g.unary(crate::expr::Func::Cos, gam);
        // H'''' = V''' s + 3 V'' g' c - 3 V' g'^2 s + 3 V' g'' c - 3 V g' g'' s - V g'^3 c + V g''' c
        let three = g.constant(3.0);
        let terms = [
            prod(g, &[v3, s]),
            prod(g, &[three, v2, g1, c]),
            {
                let g1sq = g.powi(g1, 2);
                let t = prod(g, &[three, v1, g1sq, s]);
                g.neg(t)
            },
            prod(g, &[three, v1, g2, c]),
            {
                let t = prod(g, &[three, v, g1, g2, s]);
                g.neg(t)
            },
            {
                let g1c = g.powi(g1, 3);
                let t = prod(g, &[v, g1c, c]);
                g.neg(t)
            },
            prod(g, &[v, g3, c]),
        ];
        let mut h4 = g.constant(0.0);
        for t in terms {
            h4 = g.add(h4, t);
        }
        let zero = g.constant(0.0);
        let with: FxHashMap<Var, NodeId> = (0..self.spec.inputs.len())
            .map(|j| (Var::Input(j), zero))
            .collect();
        let rows = [v3, h4];
        let mut f_nodes = Vec::new();
        let mut g_nodes = Vec::new();
        for &row in &rows {
            f_nodes.push(g.substitute(row, &with));
        }
        for &row in &rows {
            for j in 0..self.spec.inputs.len() {
                let d = derivative(g, row, Var::Input(j));
                if g.depends_on_inputs(d) {
                    return Err(Diag::at(
                        span,
                        "the appendix route is not affine in the inputs",
                    ));
                }
                g_nodes.push(d);
            }
        }
        Ok((f_nodes, g_nodes))
    }
}

/// `sum a_i b_i` of derivatives: a term with a factor that is the constant 0 (an entry of a
/// gradient or Hessian that vanishes identically) is dropped, as the differentiator drops a
/// zero tangent (see `diff`), even where the other factor is undefined.
fn dot(g: &mut Graph, a: &[NodeId], b: &[NodeId]) -> NodeId {
    let mut acc = g.constant(0.0);
    for (&x, &y) in a.iter().zip(b) {
        if is_zero(g, x) || is_zero(g, y) {
            continue;
        }
        let t = g.mul(x, y);
        acc = g.add(acc, t);
    }
    acc
}

fn prod(g: &mut Graph, factors: &[NodeId]) -> NodeId {
    let mut acc = g.constant(1.0);
    for &f in factors {
        acc = g.mul(acc, f);
    }
    acc
}
