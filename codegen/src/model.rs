//! The model: declarations resolved, expressions lowered into the DAG, and the spec of the
//! functions to generate.

use crate::ast::{Decl, ModelAst, Role, SymbolDecl, literal_value};
use crate::control::{self, ControlFacts, ControlLine};
use crate::error::Diag;
use crate::error::Pos;
use crate::expr::{Cmp, Func, Func2, Graph, Node, NodeId, Var};
use crate::names;
use crate::solve;
use crate::spline;
use crate::table::{self, Table};
use proc_macro2::Span;
use rustc_hash::FxHashMap;
use syn::spanned::Spanned;
use syn::{BinOp, Expr, Ident, UnOp};

/// A state, input or parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbol {
    /// Name as written in the model.
    pub name: String,
    /// Unit, as written (`"1"` for dimensionless).
    pub unit: String,
    /// The doc line.
    pub doc: String,
    /// Nominal value (the trim point for states and inputs).
    pub nominal: f64,
    /// Envelope `lo..hi`, when declared.
    pub range: Option<(f64, f64)>,
}

/// A named output `y_i = h_i(x)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// The doc line.
    pub doc: String,
    /// Its expression.
    pub node: NodeId,
}

/// What a generated function computes.
#[derive(Clone, Debug, PartialEq)]
pub enum FunctionKind {
    /// The vector field `x' = F(x, u)`.
    VectorField,
    /// The values of the model's outputs, `y = h(x, u)`, in declaration order.
    Outputs,
    /// `J[i][j] = d of[i] / d wrt[j]`.
    Jacobian {
        /// The rows, by name.
        of_names: Vec<String>,
        /// The rows.
        of: Vec<NodeId>,
        /// The columns.
        wrt: Vec<Var>,
    },
    /// The gradient of one expression.
    Gradient {
        /// The expression, as written.
        of_text: String,
        /// The expression.
        of: NodeId,
        /// The variables.
        wrt: Vec<Var>,
    },
    /// The symmetric Hessian of one expression.
    Hessian {
        /// The expression, as written.
        of_text: String,
        /// The expression.
        of: NodeId,
        /// The variables.
        wrt: Vec<Var>,
    },
    /// `L_F^order h` along the full vector field.
    LieDerivative {
        /// The expression, as written.
        of_text: String,
        /// The expression.
        of: NodeId,
        /// How many times.
        order: usize,
    },
    /// `y^(r) = f(x) + G(x) u` for the named outputs, with the expected relative degrees.
    IoLinearization {
        /// Output indices.
        outputs: Vec<usize>,
        /// Expected relative degree of each, with the position to blame.
        degrees: Vec<(usize, Pos)>,
        /// Positions of the output names, to blame.
        spans: Vec<Pos>,
    },
    /// The paper's appendix route to `[V''', (V sin gamma)''']` through the gradients and
    /// Hessians of `V'` and `gamma'` over `over`.
    AppendixRoute {
        /// The velocity state.
        velocity: usize,
        /// The flight-path-angle state.
        flight_path: usize,
        /// The variables of the gradients and Hessians (the paper's x5).
        over: Vec<Var>,
        /// Where to blame.
        span: Pos,
    },
}

/// One entry of the spec: a function to generate.
#[derive(Clone, Debug)]
pub struct FunctionSpec {
    /// Its name in the generated code.
    pub name: String,
    /// The doc line from the model.
    pub doc: String,
    /// What it computes.
    pub kind: FunctionKind,
    /// Where it is declared.
    pub span: Pos,
}

/// A parsed and resolved model: symbols, the DAG of its equations, outputs and spec.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// The model's name (a Rust identifier).
    pub name: String,
    /// The model's doc line.
    pub doc: String,
    /// States, in order.
    pub states: Vec<Symbol>,
    /// Inputs, in order.
    pub inputs: Vec<Symbol>,
    /// Parameters, in order.
    pub params: Vec<Symbol>,
    /// Outputs, in order.
    pub outputs: Vec<Output>,
    /// `field[i] = x_i'`.
    pub field: Vec<NodeId>,
    /// The functions to generate.
    pub functions: Vec<FunctionSpec>,
    /// The expression DAG holding every node above.
    pub graph: Graph,
    /// The control facts (the `control` lines, defaults filled in).
    pub control: ControlFacts,
}

impl ModelSpec {
    /// The declarations alone (name, doc, states, inputs, parameters, outputs), without the
    /// equations, the spec or the graph.
    pub fn declarations(&self) -> ModelSpec {
        ModelSpec {
            name: self.name.clone(),
            doc: self.doc.clone(),
            states: self.states.clone(),
            inputs: self.inputs.clone(),
            params: self.params.clone(),
            outputs: self.outputs.clone(),
            field: Vec::new(),
            functions: Vec::new(),
            graph: Graph::default(),
            control: self.control.clone(),
        }
    }

    /// The display name of a variable.
    pub fn var_name(&self, v: Var) -> &str {
        match v {
            Var::State(i) => &self.states[i].name,
            Var::Input(i) => &self.inputs[i].name,
            Var::Param(i) => &self.params[i].name,
        }
    }

    /// The nominal point: states and inputs at their nominal values, nominal parameters.
    pub fn nominal_point(&self) -> crate::eval::Point {
        crate::eval::Point {
            x: self.states.iter().map(|s| s.nominal).collect(),
            u: self.inputs.iter().map(|s| s.nominal).collect(),
            p: self.params.iter().map(|s| s.nominal).collect(),
        }
    }
}

/// The deepest expression nesting the lowering accepts.
pub const MAX_DEPTH: usize = 4096;

/// Names reserved by the model language: `x` and `u` stand for all states and all inputs in
/// variable lists.
const RESERVED: [&str; 2] = ["x", "u"];

#[derive(Clone, Copy)]
enum Binding {
    Var(Var),
    Let(NodeId),
    /// An output, in the expressions of the functions to generate (`gradient(y, [x])`).
    Output(NodeId),
}

enum DerSlot {
    Missing,
    Pending(usize),
    InProgress,
    Done(NodeId),
}

struct Builder<'a> {
    graph: Graph,
    scope: FxHashMap<String, (Binding, Span)>,
    /// Every declared name with where it was declared, to detect duplicates and to explain
    /// uses before a `let`.
    declared: FxHashMap<String, Span>,
    states: Vec<(String, Span)>,
    /// The `let` being lowered, to tell a definition that refers to itself.
    current_let: Option<String>,
    /// Helper functions by name: parameters and body.
    helpers: FxHashMap<String, (&'a [Ident], &'a Expr)>,
    /// The constants and derived parameters, which helper functions may use.
    globals: Vec<String>,
    /// The helpers being expanded, innermost last.
    expanding: Vec<String>,
    /// The tables, by name, once read.
    tables: FxHashMap<String, Table>,
    ders: Vec<DerSlot>,
    der_exprs: Vec<&'a Expr>,
}

fn line_of(span: Span) -> usize {
    span.start().line
}

/// Resolves names and lowers every expression of a parsed model.
pub(crate) fn build(
    ast: &ModelAst,
    node_limit: usize,
    dir: &std::path::Path,
) -> Result<ModelSpec, Diag> {
    let mut b = Builder {
        graph: Graph::with_limit(node_limit),
        scope: FxHashMap::default(),
        declared: FxHashMap::default(),
        states: Vec::new(),
        current_let: None,
        helpers: FxHashMap::default(),
        globals: Vec::new(),
        expanding: Vec::new(),
        tables: FxHashMap::default(),
        ders: Vec::new(),
        der_exprs: Vec::new(),
    };
    let mut name = None;
    let (mut states, mut inputs, mut params) = (Vec::new(), Vec::new(), Vec::new());

    // Pass 1: symbols and the names of lets, outputs and functions.
    for decl in &ast.decls {
        match decl {
            Decl::Name(id) => {
                if name.is_some() {
                    return Err(Diag::at(id.span(), "the model's `name` is given twice"));
                }
                name = Some((id.to_string(), Pos::from(id.span())));
            }
            Decl::Symbol(s) => {
                b.declare(&s.name)?;
                let list = match s.role {
                    Role::State => &mut states,
                    Role::Input => &mut inputs,
                    Role::Param => &mut params,
                };
                let var = match s.role {
                    Role::State => Var::State(list.len()),
                    Role::Input => Var::Input(list.len()),
                    Role::Param => Var::Param(list.len()),
                };
                // The values are constant expressions, read once the constants are known.
                list.push(Symbol {
                    name: s.name.to_string(),
                    unit: s.unit.value(),
                    doc: s.doc.clone(),
                    nominal: 0.0,
                    range: None,
                });
                // Leaves are interned in declaration order, so that the order of commutative
                // operands in the emitted code follows the model file, not first use.
                b.graph.var(var);
                b.scope
                    .insert(s.name.to_string(), (Binding::Var(var), s.name.span()));
                if s.role == Role::State {
                    b.states.push((s.name.to_string(), s.name.span()));
                }
            }
            Decl::Let { name, .. }
            | Decl::Const { name, .. }
            | Decl::Derived { name, .. }
            | Decl::Table { name, .. } => b.declare(name)?,
            Decl::LetMany { names, .. } => {
                for name in names {
                    b.declare(name)?;
                }
            }
            Decl::Helper { name, params, expr } => {
                if function_by_name(&name.to_string()).is_some() || name == "der" {
                    return Err(Diag::at(
                        name.span(),
                        format!("`{name}` is a built-in function; a helper needs another name"),
                    ));
                }
                b.declare(name)?;
                for (k, p) in params.iter().enumerate() {
                    if params[..k].contains(p) {
                        return Err(Diag::at(
                            p.span(),
                            format!("the helper `{name}` has two parameters named `{p}`"),
                        ));
                    }
                }
                b.helpers
                    .insert(name.to_string(), (params.as_slice(), expr));
            }
            Decl::Der { .. }
            | Decl::Output { .. }
            | Decl::Function { .. }
            | Decl::Control { .. } => {}
        }
    }
    let Some((name, name_at)) = name else {
        return Err(Diag::at(
            ast.span,
            "the model has no `name = ...;` declaration",
        ));
    };
    names::check_model_name(&name, name_at)?;
    for decl in &ast.decls {
        if let Decl::Symbol(s) = decl
            && s.role == Role::Param
        {
            names::check_param(&s.name.to_string(), Pos::from(s.name.span()), &name)?;
        }
    }
    if states.is_empty() {
        return Err(Diag::at(ast.span, "the model declares no state"));
    }

    // Pass 2: equations, one per state.
    b.ders = (0..states.len()).map(|_| DerSlot::Missing).collect();
    let mut der_spans: Vec<Option<Span>> = vec![None; states.len()];
    for decl in &ast.decls {
        if let Decl::Der { name, expr } = decl {
            let Some(i) = b.states.iter().position(|(s, _)| name == s) else {
                return Err(Diag::at(
                    name.span(),
                    format!("`der {name}`: `{name}` is not a declared state"),
                ));
            };
            if let Some(first) = der_spans[i] {
                return Err(Diag::at(
                    name.span(),
                    format!(
                        "state `{name}` has a second equation (the first is at line {})",
                        line_of(first)
                    ),
                ));
            }
            der_spans[i] = Some(name.span());
            b.ders[i] = DerSlot::Pending(b.der_exprs.len());
            b.der_exprs.push(expr);
        }
    }
    for (i, (state, span)) in b.states.iter().enumerate() {
        if der_spans[i].is_none() {
            return Err(Diag::at(
                *span,
                format!("state `{state}` has no equation (add `der {state} = ...;`)"),
            ));
        }
    }

    // Constants and derived parameters, in order: before the lets, which may use them.
    for decl in &ast.decls {
        match decl {
            Decl::Const { name, expr } => {
                let node = b.lower(expr, 0)?;
                if b.graph.as_const(node).is_none() {
                    return Err(Diag::at(
                        name.span(),
                        format!(
                            "the value of `const {name}` is not a finite constant: a constant is made of numbers, other constants, `pi` and `e`"
                        ),
                    ));
                }
                b.bind_global(name, node);
            }
            Decl::Table { name, expr } => {
                let table = table::read(&name.to_string(), expr, dir, start, |e| {
                    let node = b.lower(e, 0)?;
                    b.graph.as_const(node).ok_or_else(|| {
                        Diag::at(
                            start(e),
                            format!("the entries of table `{name}` are constant expressions"),
                        )
                    })
                })?;
                b.tables.insert(name.to_string(), table);
            }
            Decl::Derived { name, expr } => {
                let node = b.lower(expr, 0)?;
                let depends = (0..states.len())
                    .map(Var::State)
                    .chain((0..inputs.len()).map(Var::Input))
                    .find(|&v| b.graph.depends_on(node, v));
                if let Some(v) = depends {
                    let on = match v {
                        Var::State(i) => &states[i].name,
                        Var::Input(i) => &inputs[i].name,
                        Var::Param(i) => &params[i].name,
                    };
                    return Err(Diag::at(
                        name.span(),
                        format!(
                            "the derived parameter `{name}` depends on `{on}`: a parameter is defined from parameters and constants"
                        ),
                    ));
                }
                b.bind_global(name, node);
            }
            _ => {}
        }
    }

    // The nominal values and envelopes of the symbols, now that the constants are known.
    let mut counts = [0usize; 3];
    for decl in &ast.decls {
        if let Decl::Symbol(s) = decl {
            let (list, k) = match s.role {
                Role::State => (&mut states, 0),
                Role::Input => (&mut inputs, 1),
                Role::Param => (&mut params, 2),
            };
            b.values(s, &mut list[counts[k]])?;
            counts[k] += 1;
        }
    }

    // Pass 3: lets in order, then equations, outputs and functions.
    let mut determinants: Vec<(NodeId, Span)> = Vec::new();
    let mut outputs = Vec::new();
    let mut output_spans: Vec<Span> = Vec::new();
    for decl in &ast.decls {
        match decl {
            Decl::Let { name, expr } => {
                b.current_let = Some(name.to_string());
                let node = b.lower(expr, 0)?;
                b.current_let = None;
                b.scope
                    .insert(name.to_string(), (Binding::Let(node), name.span()));
            }
            Decl::LetMany { names, expr } => {
                let (det, values, at) = b.solve(names, expr)?;
                for (name, node) in names.iter().zip(values) {
                    b.scope
                        .insert(name.to_string(), (Binding::Let(node), name.span()));
                }
                determinants.push((det, at));
            }
            _ => {}
        }
    }
    let mut field = Vec::with_capacity(states.len());
    for i in 0..states.len() {
        let span = b.states[i].1;
        field.push(b.der(i, span)?);
    }
    for decl in &ast.decls {
        if let Decl::Output {
            name,
            unit,
            expr,
            doc,
        } = decl
        {
            if let Some(j) = outputs.iter().position(|o: &Output| name == &o.name) {
                return Err(Diag::at(
                    name.span(),
                    format!(
                        "output `{name}` is declared twice (first at line {})",
                        line_of(output_spans[j])
                    ),
                ));
            }
            let node = b.lower(expr, 0)?;
            outputs.push(Output {
                name: name.to_string(),
                unit: unit.value(),
                doc: doc.clone(),
                node,
            });
            output_spans.push(name.span());
        }
    }
    // The functions' expressions may name outputs; a state or intermediate of the same name
    // (`output V = V;`) keeps its meaning.
    for (o, span) in outputs.iter().zip(&output_spans) {
        b.scope
            .entry(o.name.clone())
            .or_insert((Binding::Output(o.node), *span));
    }
    let mut functions: Vec<FunctionSpec> = Vec::new();
    for decl in &ast.decls {
        if let Decl::Function { name, call, doc } = decl {
            if let Some(f) = functions.iter().find(|f| name == &f.name) {
                return Err(Diag::at(
                    name.span(),
                    format!(
                        "function `{name}` is declared twice (first at line {})",
                        f.span.line
                    ),
                ));
            }
            let kind = b.function_kind(call, &outputs, &field, &states, &inputs)?;
            functions.push(FunctionSpec {
                name: name.to_string(),
                doc: doc.clone(),
                kind,
                span: Pos::from(name.span()),
            });
        }
    }
    names::check_functions(&name, &functions)?;
    for (det, at) in determinants {
        if let Some(problem) = solve::determinant_problem(&b.graph, det, &states, &inputs, &params)
        {
            return Err(Diag::at(
                at,
                format!(
                    "the determinant of this system must keep its sign in the envelope: {problem}"
                ),
            ));
        }
    }
    let lines: Vec<ControlLine<'_>> = ast
        .decls
        .iter()
        .filter_map(|d| match d {
            Decl::Control { key, value } => Some(ControlLine { key, value }),
            _ => None,
        })
        .collect();
    let input_driven: Vec<bool> = field
        .iter()
        .map(|&n| (0..inputs.len()).any(|k| b.graph.depends_on(n, Var::Input(k))))
        .collect();
    let symbols = control::Symbols {
        states: &states,
        inputs: &inputs,
        params: &params,
        outputs: outputs
            .iter()
            .map(|o| {
                let state = match b.graph.node(o.node) {
                    Node::Var(Var::State(i)) => Some(i),
                    _ => None,
                };
                (o.name.clone(), state)
            })
            .collect(),
    };
    let control = control::read(&lines, &symbols, &input_driven, &mut |e| {
        let node = b.lower(e, 0)?;
        b.graph.as_const(node).ok_or_else(|| {
            Diag::at(
                e.span(),
                "a control fact's number is a constant expression (numbers, constants, `pi`, `e`)",
            )
        })
    })?;
    if b.graph.over_budget() {
        return Err(Diag::node_limit(ast.span, "the model", b.graph.limit()));
    }
    Ok(ModelSpec {
        name,
        doc: ast.doc.clone(),
        states,
        inputs,
        params,
        outputs,
        field,
        functions,
        graph: b.graph,
        control,
    })
}

/// The function a model calls by `name` and its arity: the float functions of
/// [`crate::math`], and `powi`.
fn function_by_name(name: &str) -> Option<(usize, FuncKind)> {
    use crate::math::MathOp;
    if name == "powi" {
        return Some((2, FuncKind::Powi));
    }
    match crate::math::by_name(name)? {
        MathOp::Unary(f) => Some((1, FuncKind::Unary(f))),
        MathOp::Binary(f) => Some((2, FuncKind::Binary(f))),
        MathOp::SinCos => None,
    }
}

#[derive(Clone, Copy)]
enum FuncKind {
    Unary(Func),
    Binary(Func2),
    Powi,
}

/// A constant for a message: `1e300`, not 301 digits.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// The highest order of `lie_derivative(e, k)`: the work grows with the order even where the
/// expressions stay small, and orders past a model's relative degrees are seldom useful.
pub const MAX_LIE_ORDER: i32 = 100;

/// The names of the supported functions, for error messages.
pub const SUPPORTED_FUNCTIONS: &str = "sqrt, cbrt, exp, ln, sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, abs, powi, powf, atan2, hypot, min, max";

impl Builder<'_> {
    fn declare(&mut self, name: &Ident) -> Result<(), Diag> {
        let text = name.to_string();
        names::check_declared(&text, Pos::from(name.span()))?;
        if RESERVED.contains(&text.as_str()) {
            return Err(Diag::at(
                name.span(),
                format!("`{text}` is reserved: it stands for all states or all inputs"),
            ));
        }
        if let Some(first) = self.declared.get(&text) {
            return Err(Diag::at(
                name.span(),
                format!("`{text}` is already declared at line {}", line_of(*first)),
            ));
        }
        self.declared.insert(text, name.span());
        Ok(())
    }

    /// The value of a constant expression: a number as written (without a node, so that
    /// the graph holds what the equations need only), or the folded value of an expression
    /// of numbers, constants, `pi` and `e`.
    fn constant_value(&mut self, e: &Expr, what: &str) -> Result<f64, Diag> {
        let literal = match strip_parens(e) {
            Expr::Lit(l) => Some((1.0, &l.lit)),
            Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => match strip_parens(&u.expr) {
                Expr::Lit(l) => Some((-1.0, &l.lit)),
                _ => None,
            },
            _ => None,
        };
        if let Some((sign, lit)) = literal {
            return Ok(sign * literal_value(lit).map_err(Diag::from_syn)?);
        }
        let node = self.lower(e, 0)?;
        self.graph.as_const(node).ok_or_else(|| {
            Diag::at(
                start(e),
                format!("{what} is not a constant: write numbers, constants, `pi` and `e`"),
            )
        })
    }

    /// The nominal value and envelope of a symbol, checked.
    fn values(&mut self, s: &SymbolDecl, sym: &mut Symbol) -> Result<(), Diag> {
        let name = &sym.name;
        sym.nominal = self.constant_value(&s.nominal, &format!("the nominal value of `{name}`"))?;
        if let Some((lo, hi, span)) = &s.range {
            let what = format!("the envelope of `{name}`");
            let (lo, hi) = (
                self.constant_value(lo, &what)?,
                self.constant_value(hi, &what)?,
            );
            if lo >= hi {
                return Err(Diag::at(
                    *span,
                    format!("the range of `{name}` must have lo < hi, got {lo}..{hi}"),
                ));
            }
            if !(lo <= sym.nominal && sym.nominal <= hi) {
                return Err(Diag::at(
                    *span,
                    format!(
                        "the nominal value {} of `{name}` lies outside its range {lo}..{hi}",
                        sym.nominal
                    ),
                ));
            }
            sym.range = Some((lo, hi));
        }
        Ok(())
    }

    fn bind_global(&mut self, name: &Ident, node: NodeId) {
        self.scope
            .insert(name.to_string(), (Binding::Let(node), name.span()));
        self.globals.push(name.to_string());
    }

    /// A call of a helper function: its body with the arguments for its parameters, in a
    /// scope of the arguments, the parameters and constants of the model, `pi` and `e`.
    fn expand(
        &mut self,
        name: &Ident,
        (params, body): (&[Ident], &Expr),
        args: &[&Expr],
        call: &Expr,
        depth: usize,
    ) -> Result<NodeId, Diag> {
        let text = name.to_string();
        if args.len() != params.len() {
            return Err(Diag::at(
                start(call),
                format!(
                    "the helper `{text}` takes {} argument{} (counting the receiver of a method call), got {}",
                    params.len(),
                    if params.len() == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        if self.expanding.contains(&text) {
            return Err(Diag::at(
                name.span(),
                format!("the helper `{text}` calls itself, which cannot be expanded"),
            ));
        }
        let mut values = Vec::with_capacity(args.len());
        for a in args {
            values.push(self.lower(a, depth)?);
        }
        let mut scope: FxHashMap<String, (Binding, Span)> = self
            .scope
            .iter()
            .filter(|(k, (b, _))| {
                matches!(b, Binding::Var(Var::Param(_))) || self.globals.contains(k)
            })
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        for (p, v) in params.iter().zip(values) {
            scope.insert(p.to_string(), (Binding::Let(v), p.span()));
        }
        let saved = std::mem::replace(&mut self.scope, scope);
        let saved_let = self.current_let.take();
        self.expanding.push(text);
        let node = self.lower(body, depth);
        self.expanding.pop();
        self.scope = saved;
        self.current_let = saved_let;
        node
    }

    /// `let [a, b] = solve([[m11, m12], [m21, m22]], [b1, b2]);`: the determinant, the
    /// solution and where `solve` is.
    fn solve(&mut self, names: &[Ident], expr: &Expr) -> Result<(NodeId, Vec<NodeId>, Span), Diag> {
        const FORM: &str = "a list of intermediates is `let [a, b] = solve([[m11, m12], [m21, m22]], [b1, b2]);` (2 or 3 unknowns)";
        let Expr::Call(call) = strip_parens(expr) else {
            return Err(Diag::at(start(expr), FORM));
        };
        if !is_ident(&call.func, "solve") || call.args.len() != 2 {
            return Err(Diag::at(start(expr), FORM));
        }
        let at = start(&call.func);
        let n = names.len();
        let rows = match strip_parens(&call.args[0]) {
            Expr::Array(a) if a.elems.len() == n && (n == 2 || n == 3) => a,
            other => {
                return Err(Diag::at(
                    start(other),
                    format!(
                        "`solve` for {n} unknowns takes a {n} x {n} matrix (2 or 3 unknowns): {FORM}"
                    ),
                ));
            }
        };
        let mut m = Vec::with_capacity(n);
        for row in &rows.elems {
            let Expr::Array(r) = strip_parens(row) else {
                return Err(Diag::at(
                    start(row),
                    format!("expected a row of {n} entries"),
                ));
            };
            if r.elems.len() != n {
                return Err(Diag::at(
                    start(row),
                    format!("expected a row of {n} entries"),
                ));
            }
            let mut nodes = Vec::with_capacity(n);
            for e in &r.elems {
                nodes.push(self.lower(e, 0)?);
            }
            m.push(nodes);
        }
        let b = match strip_parens(&call.args[1]) {
            Expr::Array(a) if a.elems.len() == n => a,
            other => {
                return Err(Diag::at(
                    start(other),
                    format!("the right-hand side of `solve` is a list of {n} entries"),
                ));
            }
        };
        let mut rhs = Vec::with_capacity(n);
        for e in &b.elems {
            rhs.push(self.lower(e, 0)?);
        }
        let (det, x) = solve::cramer(&mut self.graph, &m, &rhs);
        Ok((det, x, at))
    }

    /// A call of a table: its spline at the arguments.
    fn look_up(
        &mut self,
        name: &str,
        args: &[&Expr],
        call: &Expr,
        depth: usize,
    ) -> Result<NodeId, Diag> {
        let arity = self.tables.get(name).map_or(0, Table::arity);
        if args.len() != arity {
            return Err(Diag::at(
                start(call),
                format!(
                    "the table `{name}` takes {arity} argument{} (counting the receiver of a method call), got {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        let mut at = Vec::with_capacity(arity);
        for a in args {
            at.push(self.lower(a, depth)?);
        }
        let Some(t) = self.tables.get(name) else {
            return Err(Diag::at(start(call), format!("unknown table `{name}`")));
        };
        Ok(match &t.ys {
            None => spline::build(&mut self.graph, at[0], &t.xs, &t.pieces, t.outside),
            Some(ys) => spline::build_2d(
                &mut self.graph,
                (at[0], at[1]),
                (&t.xs, ys),
                &t.columns,
                t.outside,
            ),
        })
    }

    fn der(&mut self, i: usize, span: Span) -> Result<NodeId, Diag> {
        match std::mem::replace(&mut self.ders[i], DerSlot::InProgress) {
            DerSlot::Done(n) => {
                self.ders[i] = DerSlot::Done(n);
                Ok(n)
            }
            DerSlot::Pending(k) => {
                let expr = self.der_exprs[k];
                let n = self.lower(expr, 0)?;
                self.ders[i] = DerSlot::Done(n);
                Ok(n)
            }
            DerSlot::InProgress => Err(Diag::at(
                span,
                format!(
                    "the equation of `{}` depends on itself through der(...)",
                    self.states[i].0
                ),
            )),
            DerSlot::Missing => Err(Diag::at(
                span,
                format!("state `{}` has no equation", self.states[i].0),
            )),
        }
    }

    fn ident(&mut self, id: &Ident) -> Result<NodeId, Diag> {
        let text = id.to_string();
        match self.scope.get(&text) {
            Some((Binding::Var(v), _)) => Ok(self.graph.var(*v)),
            Some((Binding::Let(n) | Binding::Output(n), _)) => Ok(*n),
            None if self.expanding.last().is_some() && self.declared.contains_key(&text) => {
                Err(Diag::at(
                    id.span(),
                    format!(
                        "the helper `{}` uses `{text}`: a helper sees its arguments and the model's parameters and constants only",
                        self.expanding.last().map_or("", |s| s.as_str())
                    ),
                ))
            }
            None if text == "pi" && !self.declared.contains_key(&text) => {
                Ok(self.graph.constant(std::f64::consts::PI))
            }
            None if text == "e" && !self.declared.contains_key(&text) => {
                Ok(self.graph.constant(std::f64::consts::E))
            }
            None => match self.declared.get(&text) {
                Some(_) if self.current_let.as_deref() == Some(text.as_str()) => Err(Diag::at(
                    id.span(),
                    format!(
                        "`{text}` is used in its own definition: a `let` cannot refer to itself"
                    ),
                )),
                Some(at) => Err(Diag::at(
                    id.span(),
                    format!(
                        "`{text}` is used before its `let` at line {} (intermediates are defined in order)",
                        line_of(*at)
                    ),
                )),
                None => Err(Diag::at(id.span(), format!("unknown identifier `{text}`"))),
            },
        }
    }

    fn lower(&mut self, e: &Expr, depth: usize) -> Result<NodeId, Diag> {
        if depth > MAX_DEPTH {
            return Err(Diag::at(
                start(e),
                format!("expression nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        let d = depth + 1;
        let node = match e {
            Expr::Lit(l) => {
                let v = literal_value(&l.lit).map_err(Diag::from_syn)?;
                self.graph.constant(v)
            }
            Expr::Path(p) => match p.path.get_ident() {
                Some(id) if p.qself.is_none() => self.ident(id)?,
                _ => return Err(Diag::at(start(e), "expected a plain name here")),
            },
            Expr::Paren(p) => self.lower(&p.expr, d)?,
            Expr::Group(g) => self.lower(&g.expr, d)?,
            Expr::Unary(u) => match u.op {
                UnOp::Neg(_) => {
                    let a = self.lower(&u.expr, d)?;
                    self.graph.neg(a)
                }
                _ => return Err(Diag::at(start(e), "only unary minus is supported")),
            },
            Expr::Binary(bin) => {
                if let (BinOp::Mul(_), Expr::Unary(u)) = (&bin.op, &*bin.right)
                    && matches!(u.op, UnOp::Deref(_))
                {
                    return Err(Diag::at(
                        bin.op.span(),
                        "`**` is not an operator: write `a.powi(2)` for an integer power, `a.powf(b)` otherwise",
                    ));
                }
                let a = self.lower(&bin.left, d)?;
                let b = self.lower(&bin.right, d)?;
                let node = match bin.op {
                    BinOp::Add(_) => self.graph.add(a, b),
                    BinOp::Sub(_) => self.graph.sub(a, b),
                    BinOp::Mul(_) => self.graph.mul(a, b),
                    BinOp::Div(_) => {
                        // Past the budget, constructors return 0 as a placeholder: the budget
                        // error is reported instead.
                        if self.graph.as_const(b) == Some(0.0) && !self.graph.over_budget() {
                            return Err(Diag::at(
                                bin.op.span(),
                                "division by zero: the divisor is the constant 0, so this is never finite",
                            ));
                        }
                        self.graph.div(a, b)
                    }
                    BinOp::Lt(_) | BinOp::Le(_) | BinOp::Gt(_) | BinOp::Ge(_) => {
                        return Err(Diag::at(
                            bin.op.span(),
                            "a comparison may only be the condition of an `if`",
                        ));
                    }
                    _ => {
                        return Err(Diag::at(
                            bin.op.span(),
                            "unsupported operator: the model language has + - * / and comparisons in `if` conditions",
                        ));
                    }
                };
                self.finite_constant(node, bin.op.span())?
            }
            Expr::MethodCall(m) => {
                let mut args: Vec<&Expr> = vec![&m.receiver];
                args.extend(m.args.iter());
                self.call(&m.method, &args, e, d)?
            }
            Expr::Call(c) => {
                let Expr::Path(p) = &*c.func else {
                    return Err(Diag::at(start(&c.func), "expected a function name"));
                };
                let Some(fname) = p.path.get_ident() else {
                    return Err(Diag::at(start(&c.func), "expected a function name"));
                };
                if fname == "der" {
                    return self.der_call(c);
                }
                let args: Vec<&Expr> = c.args.iter().collect();
                self.call(fname, &args, e, d)?
            }
            Expr::If(i) => self.lower_if(i, d)?,
            Expr::Block(b) if b.label.is_none() => self.block_value(&b.block, d)?,
            other => {
                return Err(Diag::at(
                    start(other),
                    format!(
                        "unsupported construct ({}): the model language has numbers, names, + - * /, unary minus, function calls and if/else",
                        construct_name(other)
                    ),
                ));
            }
        };
        Ok(node)
    }

    fn der_call(&mut self, c: &syn::ExprCall) -> Result<NodeId, Diag> {
        if let Some(helper) = self.expanding.last() {
            return Err(Diag::at(
                start(&c.func),
                format!(
                    "the helper `{helper}` uses `der`: a helper sees its arguments and the model's parameters and constants only"
                ),
            ));
        }
        if c.args.len() != 1 {
            return Err(Diag::at(
                start(&c.func),
                format!("`der` takes 1 argument (a state), got {}", c.args.len()),
            ));
        }
        let arg = &c.args[0];
        let state = match arg {
            Expr::Path(p) => p.path.get_ident().cloned(),
            _ => None,
        };
        let Some(state) = state else {
            return Err(Diag::at(start(arg), "`der` takes the name of a state"));
        };
        let Some(i) = self.states.iter().position(|(s, _)| state == s) else {
            return Err(Diag::at(
                state.span(),
                format!("`der({state})`: `{state}` is not a declared state"),
            ));
        };
        self.der(i, state.span())
    }

    fn call(
        &mut self,
        name: &Ident,
        args: &[&Expr],
        call: &Expr,
        depth: usize,
    ) -> Result<NodeId, Diag> {
        let text = name.to_string();
        if let Some(&helper) = self.helpers.get(&text) {
            return self.expand(name, helper, args, call, depth + 1);
        }
        if self.tables.contains_key(&text) {
            return self.look_up(&text, args, call, depth);
        }
        let Some((arity, kind)) = function_by_name(&text) else {
            return Err(Diag::at(
                name.span(),
                format!("unsupported function `{text}` (supported: {SUPPORTED_FUNCTIONS})"),
            ));
        };
        if args.len() != arity {
            return Err(Diag::at(
                start(call),
                format!(
                    "`{text}` takes {arity} argument{} (counting the receiver of a method call), got {}",
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        let a = self.lower(args[0], depth)?;
        let node = match kind {
            FuncKind::Unary(f) => self.graph.unary(f, a),
            // `powf(a, n)` for an integral literal `n` is `powi(a, n)`: the same value
            // (powf of a negative base is defined for an integral exponent), and shared
            // multiplications instead of a library call.
            FuncKind::Binary(Func2::Powf) if let Some(n) = integral_literal(args[1]) => {
                self.graph.powi(a, n)
            }
            FuncKind::Binary(f) => {
                let b = self.lower(args[1], depth)?;
                self.graph.binary(f, a, b)
            }
            FuncKind::Powi => {
                let n = integer_literal(args[1]).ok_or_else(|| {
                    Diag::at(
                        start(args[1]),
                        "the exponent of `powi` must be an integer literal (use `powf` otherwise)",
                    )
                })?;
                self.graph.powi(a, n)
            }
        };
        self.finite_constant(node, name.span())
    }

    /// `node` unless it is an operation on constants whose value is not finite (the graph
    /// folds only finite constants), which is an error at `at`: code that always returns
    /// inf or NaN.
    fn finite_constant(&self, node: NodeId, at: Span) -> Result<NodeId, Diag> {
        if self.graph.over_budget() {
            // Placeholders, not the model's constants: the budget error is reported instead.
            return Ok(node);
        }
        let n = self.graph.node(node);
        let operands: Option<Vec<f64>> = n.children().map(|c| self.graph.as_const(c)).collect();
        let (what, value) = match (n, operands.as_deref()) {
            (Node::Unary(f, _), Some(&[x])) => (
                format!(
                    "`{}` of the constant {}",
                    crate::math::unary(f).name,
                    short(x)
                ),
                crate::expr::eval_unary(f, x),
            ),
            (Node::Powi(_, k), Some(&[x])) => (format!("{} to the power {k}", short(x)), x.powi(k)),
            (Node::Binary(f, ..), Some(&[x, y])) => (
                format!(
                    "`{}` of the constants {} and {}",
                    crate::math::binary(f).name,
                    short(x),
                    short(y)
                ),
                crate::expr::eval_binary(f, x, y),
            ),
            (Node::Add(..), Some(&[x, y])) => (format!("{} + {}", short(x), short(y)), x + y),
            (Node::Sub(..), Some(&[x, y])) => (format!("{} - {}", short(x), short(y)), x - y),
            (Node::Mul(..), Some(&[x, y])) => (format!("{} * {}", short(x), short(y)), x * y),
            (Node::Div(..), Some(&[x, y])) => (format!("{} / {}", short(x), short(y)), x / y),
            _ => return Ok(node),
        };
        if value.is_finite() {
            return Ok(node);
        }
        Err(Diag::at(
            at,
            format!("{what} is {value}: this expression is never finite"),
        ))
    }

    fn lower_if(&mut self, i: &syn::ExprIf, depth: usize) -> Result<NodeId, Diag> {
        let cond = strip_parens(&i.cond);
        let Expr::Binary(c) = cond else {
            return Err(Diag::at(
                start(&i.cond),
                "the condition of an `if` must be one comparison (<, <=, >, >=)",
            ));
        };
        let cmp = match c.op {
            BinOp::Lt(_) => Cmp::Lt,
            BinOp::Le(_) => Cmp::Le,
            BinOp::Gt(_) => Cmp::Gt,
            BinOp::Ge(_) => Cmp::Ge,
            _ => {
                return Err(Diag::at(
                    c.op.span(),
                    "the condition of an `if` must be one comparison (<, <=, >, >=)",
                ));
            }
        };
        let a = self.lower(&c.left, depth)?;
        let b = self.lower(&c.right, depth)?;
        let then = self.block_value(&i.then_branch, depth)?;
        let Some((_, otherwise)) = &i.else_branch else {
            return Err(Diag::at(
                i.if_token.span,
                "an `if` in the model needs an `else` branch: it is a value",
            ));
        };
        let otherwise = self.lower(otherwise, depth)?;
        Ok(self.graph.select(cmp, a, b, then, otherwise))
    }

    fn block_value(&mut self, block: &syn::Block, depth: usize) -> Result<NodeId, Diag> {
        match block.stmts.as_slice() {
            [syn::Stmt::Expr(e, None)] => self.lower(e, depth),
            _ => Err(Diag::at(
                block.brace_token.span.join(),
                "a branch must hold exactly one expression, without `;`",
            )),
        }
    }

    fn function_kind(
        &mut self,
        call: &Expr,
        outputs: &[Output],
        field: &[NodeId],
        states: &[Symbol],
        inputs: &[Symbol],
    ) -> Result<FunctionKind, Diag> {
        let (fname, args): (Ident, Vec<&Expr>) = match call {
            Expr::Call(c) => match &*c.func {
                Expr::Path(p) if p.path.get_ident().is_some() => (
                    p.path
                        .get_ident()
                        .cloned()
                        .ok_or_else(|| Diag::at(start(&c.func), "?"))?,
                    c.args.iter().collect(),
                ),
                other => return Err(Diag::at(start(other), "expected a derivation name")),
            },
            Expr::Path(p) if p.path.get_ident().is_some() => (
                p.path
                    .get_ident()
                    .cloned()
                    .ok_or_else(|| Diag::at(p.span(), "?"))?,
                Vec::new(),
            ),
            other => {
                return Err(Diag::at(
                    start(other),
                    "expected a derivation such as `gradient(der(V), [V, h])`",
                ));
            }
        };
        let text = fname.to_string();
        let want = |n: usize| -> Result<(), Diag> {
            if args.len() == n {
                Ok(())
            } else {
                Err(Diag::at(
                    start(call),
                    format!(
                        "`{text}` takes {n} argument{}, got {}",
                        if n == 1 { "" } else { "s" },
                        args.len()
                    ),
                ))
            }
        };
        let expr_text = |e: &Expr| quote::ToTokens::to_token_stream(e).to_string();
        Ok(match text.as_str() {
            "vector_field" => {
                want(0)?;
                FunctionKind::VectorField
            }
            "outputs" => {
                want(0)?;
                FunctionKind::Outputs
            }
            "jacobian" => {
                want(2)?;
                let (of_names, of) = if is_ident(args[0], "vector_field") {
                    (
                        states.iter().map(|s| format!("{}'", s.name)).collect(),
                        field.to_vec(),
                    )
                } else {
                    let Expr::Array(arr) = args[0] else {
                        return Err(Diag::at(
                            start(args[0]),
                            "the first argument of `jacobian` is `vector_field` or a list of expressions",
                        ));
                    };
                    let mut names = Vec::new();
                    let mut nodes = Vec::new();
                    for e in &arr.elems {
                        names.push(expr_text(e));
                        nodes.push(self.lower(e, 0)?);
                    }
                    (names, nodes)
                };
                FunctionKind::Jacobian {
                    of_names,
                    of,
                    wrt: self.var_list(args[1], states.len(), inputs.len())?,
                }
            }
            "gradient" | "hessian" | "lie_derivative"
                if args.first().is_some_and(|a| is_ident(a, "vector_field")) =>
            {
                return Err(Diag::at(
                    start(args[0]),
                    format!(
                        "`{text}` takes one expression, like `der(V)`, not `vector_field` (whose derivatives are `jacobian(vector_field, [x, u])`)"
                    ),
                ));
            }
            "gradient" | "hessian" => {
                want(2)?;
                let of = self.lower(args[0], 0)?;
                let wrt = self.var_list(args[1], states.len(), inputs.len())?;
                let of_text = expr_text(args[0]);
                if text == "gradient" {
                    FunctionKind::Gradient { of_text, of, wrt }
                } else {
                    FunctionKind::Hessian { of_text, of, wrt }
                }
            }
            "lie_derivative" => {
                want(2)?;
                let of = self.lower(args[0], 0)?;
                let order = integer_literal(args[1])
                    .filter(|&k| k >= 1)
                    .ok_or_else(|| {
                        Diag::at(
                            start(args[1]),
                            "the order of a Lie derivative is an integer >= 1",
                        )
                    })?;
                if order > MAX_LIE_ORDER {
                    return Err(Diag::at(
                        start(args[1]),
                        format!(
                            "the order of a Lie derivative is at most {MAX_LIE_ORDER} (got {order}): \
                             each order differentiates the whole previous one"
                        ),
                    ));
                }
                FunctionKind::LieDerivative {
                    of_text: expr_text(args[0]),
                    of,
                    order: order as usize,
                }
            }
            "io_linearization" => {
                want(2)?;
                let Expr::Array(names) = strip_parens(args[0]) else {
                    return Err(Diag::at(
                        start(args[0]),
                        "the first argument of `io_linearization` is a list of outputs, like [V, h_dot]",
                    ));
                };
                let Expr::Array(degrees) = strip_parens(args[1]) else {
                    return Err(Diag::at(
                        start(args[1]),
                        "the second argument of `io_linearization` is a list of relative degrees, like [3, 3]",
                    ));
                };
                if names.elems.len() != degrees.elems.len() {
                    return Err(Diag::at(
                        start(args[1]),
                        format!(
                            "{} outputs but {} relative degrees",
                            names.elems.len(),
                            degrees.elems.len()
                        ),
                    ));
                }
                if names.elems.is_empty() {
                    return Err(Diag::at(start(args[0]), "no output to linearize"));
                }
                let mut idx = Vec::new();
                let mut spans = Vec::new();
                for e in &names.elems {
                    let Some(j) =
                        as_ident(e).and_then(|id| outputs.iter().position(|o| id == &o.name))
                    else {
                        return Err(Diag::at(
                            start(e),
                            match as_ident(e) {
                                Some(id) => format!("`{id}` is not a declared output"),
                                None => "expected the name of a declared output".to_string(),
                            },
                        ));
                    };
                    idx.push(j);
                    spans.push(Pos::from(start(e)));
                }
                let mut degs = Vec::new();
                for e in &degrees.elems {
                    let k = integer_literal(e).filter(|&k| k >= 0).ok_or_else(|| {
                        Diag::at(start(e), "a relative degree is an integer >= 0")
                    })?;
                    degs.push((k as usize, Pos::from(start(e))));
                }
                FunctionKind::IoLinearization {
                    outputs: idx,
                    degrees: degs,
                    spans,
                }
            }
            "appendix_route" => {
                want(3)?;
                let state = |e: &Expr| -> Result<usize, Diag> {
                    as_ident(e)
                        .and_then(|id| states.iter().position(|s| id == &s.name))
                        .ok_or_else(|| Diag::at(start(e), "expected the name of a state"))
                };
                FunctionKind::AppendixRoute {
                    velocity: state(args[0])?,
                    flight_path: state(args[1])?,
                    over: self.var_list(args[2], states.len(), inputs.len())?,
                    span: Pos::from(start(call)),
                }
            }
            _ => {
                return Err(Diag::at(
                    fname.span(),
                    format!(
                        "unknown derivation `{text}` (known: vector_field, jacobian, gradient, hessian, lie_derivative, io_linearization, appendix_route)"
                    ),
                ));
            }
        })
    }

    /// `[x, u]`, `[V, gamma, h]`: states, inputs or parameters; `x` and `u` expand to all
    /// states and all inputs.
    fn var_list(&self, e: &Expr, nx: usize, nu: usize) -> Result<Vec<Var>, Diag> {
        let Expr::Array(arr) = strip_parens(e) else {
            return Err(Diag::at(
                start(e),
                "expected a list of variables, like [V, gamma]",
            ));
        };
        let mut vars = Vec::new();
        for item in &arr.elems {
            let Some(id) = as_ident(item) else {
                return Err(Diag::at(start(item), "expected a variable name"));
            };
            if id == "x" {
                vars.extend((0..nx).map(Var::State));
                continue;
            }
            if id == "u" {
                vars.extend((0..nu).map(Var::Input));
                continue;
            }
            match self.scope.get(&id.to_string()) {
                Some((Binding::Var(v), _)) => vars.push(*v),
                Some((Binding::Output(_), _)) => {
                    return Err(Diag::at(
                        id.span(),
                        format!(
                            "`{id}` is an output; differentiate with respect to states, inputs or parameters"
                        ),
                    ));
                }
                Some((Binding::Let(_), _)) => {
                    return Err(Diag::at(
                        id.span(),
                        format!(
                            "`{id}` is an intermediate; differentiate with respect to states, inputs or parameters"
                        ),
                    ));
                }
                None => return Err(Diag::at(id.span(), format!("unknown identifier `{id}`"))),
            }
        }
        for (k, v) in vars.iter().enumerate() {
            if vars[..k].contains(v) {
                return Err(Diag::at(start(e), "a variable appears twice in this list"));
            }
        }
        if vars.is_empty() {
            return Err(Diag::at(start(e), "the list of variables is empty"));
        }
        Ok(vars)
    }
}

/// The span of the first token of `e`. `Spanned::span` prints the whole expression,
/// recursively and with a scan per level: too slow and too deep for a hostile chain such as a
/// sum of a million terms, which syn parses in a loop.
fn start(mut e: &Expr) -> Span {
    loop {
        e = match e {
            Expr::Binary(b) => &b.left,
            Expr::MethodCall(m) => &m.receiver,
            Expr::Call(c) => &c.func,
            Expr::Cast(c) => &c.expr,
            Expr::Field(f) => &f.base,
            Expr::Index(i) => &i.expr,
            Expr::Try(t) => &t.expr,
            Expr::Await(a) => &a.base,
            Expr::Assign(a) => &a.left,
            Expr::Range(r) => match &r.start {
                Some(s) => s,
                None => return r.limits.span(),
            },
            Expr::Array(a) => return a.bracket_token.span.open(),
            Expr::Repeat(r) => return r.bracket_token.span.open(),
            Expr::Paren(p) => return p.paren_token.span.open(),
            Expr::Tuple(t) => return t.paren_token.span.open(),
            Expr::Group(g) => return g.group_token.span,
            Expr::Block(b) => {
                return match &b.label {
                    Some(l) => l.name.apostrophe,
                    None => b.block.brace_token.span.open(),
                };
            }
            Expr::Unary(u) => return u.op.span(),
            Expr::Reference(r) => return r.and_token.span,
            Expr::RawAddr(r) => return r.and_token.span,
            Expr::If(i) => return i.if_token.span,
            Expr::Let(l) => return l.let_token.span,
            Expr::Match(m) => return m.match_token.span,
            Expr::Closure(c) => {
                return c
                    .constness
                    .map(|t| t.span)
                    .or(c.asyncness.map(|t| t.span))
                    .or(c.capture.map(|t| t.span))
                    .unwrap_or(c.inputs_begin.span);
            }
            Expr::Return(r) => return r.return_token.span,
            Expr::Break(b) => return b.break_token.span,
            Expr::Yield(y) => return y.yield_token.span,
            Expr::Async(a) => return a.async_token.span,
            Expr::Unsafe(u) => return u.unsafe_token.span,
            Expr::Const(c) => return c.const_token.span,
            Expr::TryBlock(t) => return t.try_token.span,
            Expr::Struct(s) => match s.path.segments.first() {
                Some(seg) if s.qself.is_none() && s.path.leading_colon.is_none() => {
                    return seg.ident.span();
                }
                _ => return s.brace_token.span.open(),
            },
            other => return other.span(),
        };
    }
}

fn strip_parens(e: &Expr) -> &Expr {
    match e {
        Expr::Paren(p) => strip_parens(&p.expr),
        Expr::Group(g) => strip_parens(&g.expr),
        other => other,
    }
}

fn as_ident(e: &Expr) -> Option<&Ident> {
    match strip_parens(e) {
        Expr::Path(p) if p.qself.is_none() => p.path.get_ident(),
        _ => None,
    }
}

fn is_ident(e: &Expr, name: &str) -> bool {
    as_ident(e).is_some_and(|id| id == name)
}

fn integer_literal(e: &Expr) -> Option<i32> {
    match strip_parens(e) {
        Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) => i.base10_parse::<i32>().ok(),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => integer_literal(&u.expr)?.checked_neg(),
        _ => None,
    }
}

/// An integer literal, or a float literal with an integral value, that fits an `i32`
/// (`2`, `-3`, `2.0`).
fn integral_literal(e: &Expr) -> Option<i32> {
    if let Some(n) = integer_literal(e) {
        return Some(n);
    }
    let (negative, lit) = match strip_parens(e) {
        Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Float(f),
            ..
        }) => (false, f),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => match strip_parens(&u.expr) {
            Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Float(f),
                ..
            }) => (true, f),
            _ => return None,
        },
        _ => return None,
    };
    let v = lit.base10_parse::<f64>().ok()?;
    let v = if negative { -v } else { v };
    (v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX)).then_some(v as i32)
}

fn construct_name(e: &Expr) -> &'static str {
    match e {
        Expr::Array(_) => "array",
        Expr::Assign(_) => "assignment",
        Expr::Block(_) => "labelled block",
        Expr::Cast(_) => "cast",
        Expr::Closure(_) => "closure",
        Expr::Field(_) => "field access",
        Expr::ForLoop(_) | Expr::Loop(_) | Expr::While(_) => "loop",
        Expr::Index(_) => "indexing",
        Expr::Macro(_) => "macro",
        Expr::Match(_) => "match",
        Expr::Reference(_) => "reference",
        Expr::Return(_) => "return",
        Expr::Struct(_) => "struct literal",
        Expr::Tuple(_) => "tuple",
        Expr::Range(_) => "range",
        _ => "this expression",
    }
}
