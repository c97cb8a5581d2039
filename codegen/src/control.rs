//! A model's control facts: what a controller needs besides the equations, from the model
//! file's `control KEY = VALUE;` lines, each with a default when it is left out.
//!
//! ```text
//! control trim_unknowns = [tau1, tau2];     // what a trim solves for (states or inputs);
//!                                           //   default: the inputs
//! control trim_balance = [dq1, dq2];        // the state derivatives a trim drives to 0;
//!                                           //   default: those that depend on an input
//! control limits = [dq1 = -10.0..10.0];     // where a simulation stops; default: the envelope
//! control spread = [m1 = 0.1, I1 = 0.1];    // a campaign's default draw: a scale factor
//!                                           //   uniform on [1 - w, 1 + w]; default: none
//! control disturbance = tau1;               // the input a scenario's disturbance adds to;
//!                                           //   default: the first input
//! control step = [q1 = 0.5, q2 = -0.4];     // the model's `step` scenario; default: a tenth
//!                                           //   of the output's envelope (0 without one)
//! control bandwidth = 2.0;                  // its prefilter bandwidth, rad/s; default: 1
//! control network = [dq1, dq2];             // the two states the networks see besides the
//!                                           //   outputs and commands; default: the outputs'
//!                                           //   first derivatives
//! ```
//!
//! [`controller_plan`] tells whether the runtime's controllers can run a model at all (two
//! inputs, a square input-output linearization of two outputs of one relative degree, the
//! vector field and its Jacobian among the generated functions) and through which functions.

use crate::error::{Diag, Pos};
use crate::expr::Var;
use crate::model::{FunctionKind, ModelSpec, Symbol};
use proc_macro2::Span;
use syn::spanned::Spanned;
use syn::{Expr, Ident};

/// The keys a `control` line may have, in the order messages list them.
pub const CONTROL_KEYS: [&str; 8] = [
    "trim_unknowns",
    "trim_balance",
    "limits",
    "spread",
    "disturbance",
    "step",
    "bandwidth",
    "network",
];

/// The largest relative degree the runtime's controllers take (its `MAX_RELATIVE_DEGREE`).
pub const MAX_CONTROL_DEGREE: usize = 3;

/// A model's control facts, defaults filled in.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ControlFacts {
    /// What a trim solves for: indices into `[x, u]` (`NX + k` is input `k`).
    pub trim_unknowns: Vec<usize>,
    /// The states whose derivative a trim drives to 0, as many as unknowns.
    pub trim_balance: Vec<usize>,
    /// `[lo, hi]` per state: leaving it stops a simulation (the envelope by default, and
    /// unbounded for a state without one).
    pub limits: Vec<(f64, f64)>,
    /// A campaign's default spread: `(parameter index, w)`, a scale factor uniform on
    /// `[1 - w, 1 + w]`, in the order written.
    pub spread: Vec<(usize, f64)>,
    /// The input a scenario's disturbance adds to.
    pub disturbance: usize,
    /// The step of each output in the model's `step` scenario, in the output's unit.
    pub step: Vec<f64>,
    /// The `step` scenario's prefilter bandwidth (rad/s), which sets its gains and duration.
    pub bandwidth: f64,
    /// The two states the networks see besides the outputs and the commands (`None`: the
    /// outputs' first derivatives).
    pub network: Option<[usize; 2]>,
}

/// How the runtime's generic controller reaches a model's generated functions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ControllerPlan {
    /// The function computing `x' = F(x, u)`.
    pub vector_field: String,
    /// The function computing `dF/d[x, u]` (rows the state derivatives, columns the states
    /// then the inputs).
    pub jacobian: String,
    /// The input-output linearization `y^(r) = f + G u`, with its `<name>_transform`.
    pub io_linearization: String,
    /// The relative degree `r` of both outputs.
    pub relative_degree: usize,
    /// The controlled outputs: indices of the model's outputs, in the linearization's order.
    pub outputs: Vec<usize>,
}

/// The runtime's controllers need two inputs and two outputs.
const CONTROLLED: usize = 2;

/// Whether the runtime's controllers can run `spec`, and through which functions; the
/// reason, as a sentence fragment after "model X has no controller: ", when they cannot.
pub fn controller_plan(spec: &ModelSpec) -> Result<ControllerPlan, String> {
    let (nx, nu) = (spec.states.len(), spec.inputs.len());
    if nu != CONTROLLED {
        return Err(format!(
            "it has {nu} input(s); the controllers take {CONTROLLED}"
        ));
    }
    let mut io = None;
    let mut vector_field = None;
    let mut jacobian = None;
    for f in &spec.functions {
        match &f.kind {
            FunctionKind::VectorField if vector_field.is_none() => vector_field = Some(&f.name),
            FunctionKind::Jacobian { of, wrt, .. }
                if jacobian.is_none()
                    && *of == spec.field
                    && wrt.len() == nx + nu
                    && wrt.iter().enumerate().all(|(k, v)| {
                        *v == if k < nx {
                            Var::State(k)
                        } else {
                            Var::Input(k - nx)
                        }
                    }) =>
            {
                jacobian = Some(&f.name);
            }
            FunctionKind::IoLinearization {
                outputs, degrees, ..
            } if io.is_none() => io = Some((&f.name, outputs, degrees)),
            _ => {}
        }
    }
    let Some((io_name, io_outputs, degrees)) = io else {
        return Err("it declares no `io_linearization` function".into());
    };
    let ny = io_outputs.len();
    if ny != CONTROLLED {
        return Err(format!(
            "its io_linearization `{io_name}` has {ny} output(s); the controllers take {CONTROLLED}"
        ));
    }
    let r = degrees[0].0;
    if degrees.iter().any(|d| d.0 != r) || !(1..=MAX_CONTROL_DEGREE).contains(&r) {
        let list: Vec<String> = degrees.iter().map(|d| d.0.to_string()).collect();
        return Err(format!(
            "its io_linearization `{io_name}` has relative degrees [{}]; the controllers take one degree from 1 to {MAX_CONTROL_DEGREE} for both outputs",
            list.join(", ")
        ));
    }
    let Some(vector_field) = vector_field else {
        return Err("it declares no `vector_field()` function".into());
    };
    let Some(jacobian) = jacobian else {
        return Err(
            "it declares no Jacobian of the vector field over `[x, u]` (`fn j = jacobian(vector_field, [x, u]);`)".into(),
        );
    };
    let facts = &spec.control;
    if facts.trim_unknowns.len() != facts.trim_balance.len() {
        let name = |&j: &usize| {
            if j < nx {
                spec.states[j].name.clone()
            } else {
                spec.inputs[j - nx].name.clone()
            }
        };
        let unknowns: Vec<String> = facts.trim_unknowns.iter().map(name).collect();
        let balance: Vec<String> = facts
            .trim_balance
            .iter()
            .map(|&i| spec.states[i].name.clone())
            .collect();
        return Err(format!(
            "its trim is not square: {} unknown(s) [{}] and {} balanced derivative(s) [{}]; declare `control trim_unknowns` and `control trim_balance`",
            unknowns.len(),
            unknowns.join(", "),
            balance.len(),
            balance.join(", ")
        ));
    }
    Ok(ControllerPlan {
        vector_field: vector_field.clone(),
        jacobian: jacobian.clone(),
        io_linearization: io_name.clone(),
        relative_degree: r,
        outputs: io_outputs.clone(),
    })
}

/// One `control` line as parsed.
pub(crate) struct ControlLine<'a> {
    pub key: &'a Ident,
    pub value: &'a Expr,
}

/// The symbols a control line may name.
pub(crate) struct Symbols<'a> {
    pub states: &'a [Symbol],
    pub inputs: &'a [Symbol],
    pub params: &'a [Symbol],
    /// The outputs' names, and the state each output is, if it is one.
    pub outputs: Vec<(String, Option<usize>)>,
}

/// The control facts of a model from its `control` lines, defaults filled in;
/// `input_driven[i]` tells whether state `i`'s derivative depends on an input, and `constant`
/// evaluates a constant expression (a limit's ends, a spread's width).
pub(crate) fn read(
    lines: &[ControlLine<'_>],
    symbols: &Symbols<'_>,
    input_driven: &[bool],
    constant: &mut dyn FnMut(&Expr) -> Result<f64, Diag>,
) -> Result<ControlFacts, Diag> {
    let (nx, nu) = (symbols.states.len(), symbols.inputs.len());
    let mut seen: Vec<(&Ident, Span)> = Vec::new();
    for line in lines {
        let key = line.key.to_string();
        if !CONTROL_KEYS.contains(&key.as_str()) {
            return Err(Diag::at(
                line.key.span(),
                format!(
                    "`control {key}` is not a control fact (the facts: {})",
                    CONTROL_KEYS.join(", ")
                ),
            ));
        }
        if let Some((_, first)) = seen.iter().find(|(k, _)| **k == *line.key) {
            return Err(Diag::at(
                line.key.span(),
                format!(
                    "`control {key}` is given twice (first at line {})",
                    Pos::from(*first).line
                ),
            ));
        }
        seen.push((line.key, line.key.span()));
    }
    let line = |key: &str| lines.iter().find(|l| l.key == key).map(|l| l.value);

    let trim_unknowns = match line("trim_unknowns") {
        Some(v) => names(v, "trim_unknowns")?
            .into_iter()
            .map(|id| {
                let name = id.to_string();
                if let Some(i) = symbols.states.iter().position(|s| s.name == name) {
                    Ok(i)
                } else if let Some(k) = symbols.inputs.iter().position(|s| s.name == name) {
                    Ok(nx + k)
                } else {
                    Err(Diag::at(
                        id.span(),
                        format!("`control trim_unknowns`: `{name}` is not a state or an input"),
                    ))
                }
            })
            .collect::<Result<Vec<_>, _>>()?,
        None => (nx..nx + nu).collect(),
    };
    let trim_balance = match line("trim_balance") {
        Some(v) => names(v, "trim_balance")?
            .into_iter()
            .map(|id| state(symbols, id, "trim_balance"))
            .collect::<Result<Vec<_>, _>>()?,
        None => (0..nx).filter(|&i| input_driven[i]).collect(),
    };
    if let (Some(v), Some(_)) = (line("trim_balance"), line("trim_unknowns"))
        && trim_balance.len() != trim_unknowns.len()
    {
        return Err(Diag::at(
            start(v),
            format!(
                "`control trim_balance` names {} derivative(s) but `control trim_unknowns` {} unknown(s): a trim solves as many equations as unknowns",
                trim_balance.len(),
                trim_unknowns.len()
            ),
        ));
    }

    let mut limits: Vec<(f64, f64)> = symbols
        .states
        .iter()
        .map(|s| s.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
        .collect();
    if let Some(v) = line("limits") {
        for (id, value) in pairs(v, "limits", "dq1 = -10.0..10.0")? {
            let i = state(symbols, id, "limits")?;
            let Expr::Range(syn::ExprRange {
                start: Some(lo),
                end: Some(hi),
                ..
            }) = value
            else {
                return Err(Diag::at(
                    start(value),
                    format!("`control limits`: the limits of `{id}` are a range `lo..hi`"),
                ));
            };
            let (lo, hi) = (constant(lo)?, constant(hi)?);
            if lo >= hi {
                return Err(Diag::at(
                    start(value),
                    format!("`control limits`: the limits of `{id}` are empty ({lo} >= {hi})"),
                ));
            }
            limits[i] = (lo, hi);
        }
    }

    let mut spread = Vec::new();
    if let Some(v) = line("spread") {
        for (id, value) in pairs(v, "spread", "m1 = 0.1")? {
            let name = id.to_string();
            let Some(i) = symbols.params.iter().position(|s| s.name == name) else {
                return Err(Diag::at(
                    id.span(),
                    format!("`control spread`: `{name}` is not a parameter"),
                ));
            };
            if spread.iter().any(|&(j, _)| j == i) {
                return Err(Diag::at(
                    id.span(),
                    format!("`control spread`: `{name}` is given twice"),
                ));
            }
            let w = constant(value)?;
            if !(w > 0.0 && w < 1.0) {
                return Err(Diag::at(
                    start(value),
                    format!(
                        "`control spread`: the width of `{name}` is {w}; a scale factor uniform on [1 - w, 1 + w] needs 0 < w < 1"
                    ),
                ));
            }
            spread.push((i, w));
        }
    }

    let disturbance = match line("disturbance") {
        Some(v) => {
            let [id] = names(v, "disturbance")?[..] else {
                return Err(Diag::at(start(v), "`control disturbance` names one input"));
            };
            let name = id.to_string();
            symbols
                .inputs
                .iter()
                .position(|s| s.name == name)
                .ok_or_else(|| {
                    Diag::at(
                        id.span(),
                        format!("`control disturbance`: `{name}` is not an input"),
                    )
                })?
        }
        None => 0,
    };

    let mut step: Vec<f64> = symbols
        .outputs
        .iter()
        .map(|(_, state)| {
            state
                .and_then(|i| symbols.states[i].range)
                .map_or(0.0, |(lo, hi)| 0.1 * (hi - lo))
        })
        .collect();
    if let Some(v) = line("step") {
        for (id, value) in pairs(v, "step", "y1 = 0.5")? {
            let name = id.to_string();
            let Some(k) = symbols.outputs.iter().position(|(o, _)| *o == name) else {
                return Err(Diag::at(
                    id.span(),
                    format!("`control step`: `{name}` is not an output"),
                ));
            };
            step[k] = constant(value)?;
        }
    }
    let bandwidth = match line("bandwidth") {
        Some(v) => {
            let b = constant(v)?;
            if !(b > 0.0 && b.is_finite()) {
                return Err(Diag::at(
                    start(v),
                    format!(
                        "`control bandwidth` is {b}; a bandwidth is a positive number of rad/s"
                    ),
                ));
            }
            b
        }
        None => 1.0,
    };
    let network = match line("network") {
        Some(v) => {
            let [a, b] = names(v, "network")?[..] else {
                return Err(Diag::at(
                    start(v),
                    "`control network` names two states: `[a, b]`",
                ));
            };
            Some([state(symbols, a, "network")?, state(symbols, b, "network")?])
        }
        None => None,
    };
    Ok(ControlFacts {
        trim_unknowns,
        trim_balance,
        limits,
        spread,
        disturbance,
        step,
        bandwidth,
        network,
    })
}

fn start(e: &Expr) -> Span {
    e.span()
}

/// The name an expression is, if it is one.
fn ident(e: &Expr) -> Option<&Ident> {
    match e {
        Expr::Path(p) => p.path.get_ident(),
        _ => None,
    }
}

/// The names of `[a, b]` (or of a lone `a`), each once.
fn names<'e>(v: &'e Expr, key: &str) -> Result<Vec<&'e Ident>, Diag> {
    let items: Vec<&Expr> = match v {
        Expr::Array(a) => a.elems.iter().collect(),
        e => vec![e],
    };
    let mut list: Vec<&Ident> = Vec::with_capacity(items.len());
    for e in items {
        let id = ident(e)
            .ok_or_else(|| Diag::at(start(e), format!("`control {key}` takes names: `[a, b]`")))?;
        if list.contains(&id) {
            return Err(Diag::at(
                id.span(),
                format!("`control {key}` names `{id}` twice"),
            ));
        }
        list.push(id);
    }
    Ok(list)
}

/// The entries `name = value` of `[a = .., b = ..]`.
fn pairs<'e>(v: &'e Expr, key: &str, example: &str) -> Result<Vec<(&'e Ident, &'e Expr)>, Diag> {
    let Expr::Array(a) = v else {
        return Err(Diag::at(
            start(v),
            format!("`control {key}` takes a list `[{example}]`"),
        ));
    };
    a.elems
        .iter()
        .map(|e| match e {
            Expr::Assign(syn::ExprAssign { left, right, .. }) => match ident(left) {
                Some(id) => Ok((id, &**right)),
                None => Err(Diag::at(
                    start(left),
                    format!("`control {key}`: expected a name before `=`"),
                )),
            },
            e => Err(Diag::at(
                start(e),
                format!("`control {key}` takes entries `{example}`"),
            )),
        })
        .collect()
}

fn state(symbols: &Symbols<'_>, id: &Ident, key: &str) -> Result<usize, Diag> {
    let name = id.to_string();
    symbols
        .states
        .iter()
        .position(|s| s.name == name)
        .ok_or_else(|| {
            Diag::at(
                id.span(),
                format!("`control {key}`: `{name}` is not a state"),
            )
        })
}
