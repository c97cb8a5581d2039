//! dynsurf-codegen turns a model written once as equations into exact symbolic derivatives,
//! emitted as flat Rust.
//!
//! A model file is a `model! { ... }` invocation in Rust syntax: states, inputs and
//! parameters with nominal values, units and doc lines; `let` intermediates; one equation per
//! state; named outputs; and the functions to generate (vector field, Jacobians, gradients,
//! Hessians, Lie derivatives, input-output linearization). The generator parses it with syn,
//! lowers every expression into one hash-consed DAG ([`expr`]), differentiates there
//! ([`diff`]), derives the spec ([`mod@derive`]), compiles each function to a straight-line
//! program with shared subexpressions ([`compile`]: lowering, then the passes, over the IR
//! of [`program`]) and prints that program as Rust ([`rust`]) or C ([`c`], through
//! [`generate_c_str`]). The language is described in
//! `docs/model-language.md` at the root of the workspace.
//!
//! ```
//! let src = r#"
//! model! {
//!     //! A pendulum.
//!     name = pendulum;
//!     /// Angle
//!     state theta: "rad" = 0.0;
//!     /// Rate
//!     state omega: "rad/s" = 0.0;
//!     /// Torque
//!     input tau: "N m" = 0.0;
//!     /// Gravity over length
//!     param k: "1/s^2" = 9.81;
//!     der theta = omega;
//!     der omega = -k * theta.sin() + tau;
//!     /// Angle
//!     output y: "rad" = theta;
//!     /// y'' = f + G u
//!     fn f_g = io_linearization([y], [2]);
//! }
//! "#;
//! let generated = dynsurf_codegen::generate_str(src, "pendulum.rs").unwrap();
//! assert!(generated.code.contains("pub fn f_g(x: &[f64; NX], p: &Params) -> ([f64; 1], [[f64; 1]; 1])"));
//! // The same model gives the same bytes, every time.
//! assert_eq!(generated.code, dynsurf_codegen::generate_str(src, "pendulum.rs").unwrap().code);
//!
//! // Any node can be evaluated without compiling the emitted code:
//! let model = generated.model;
//! let f = &generated.functions[0];
//! let mut at = model.nominal_point();
//! at.x[0] = 0.5;
//! let values = dynsurf_codegen::eval::evaluate(&model.graph, &f.blocks[0].nodes, &at);
//! assert!((values[0] + 9.81 * 0.5f64.sin()).abs() < 1e-12);
//! ```
//!
//! Errors name the file, line and column:
//!
//! ```
//! let err = dynsurf_codegen::generate_str("model! { name = m; state a: \"1\" = 0.0; der a = b; }", "m.rs")
//!     .unwrap_err();
//! assert_eq!(err.to_string(), "m.rs:1:48: unknown identifier `b`");
//! ```

mod ast;
mod balance;
pub mod c;
pub mod compile;
pub mod control;
pub mod derive;
pub mod diff;
mod domain;
pub mod error;
pub mod eval;
pub mod expr;
mod infix;
mod lower;
mod math;
pub mod model;
pub mod names;
mod nary;
mod pairs;
pub mod program;
pub mod rust;
mod signs;
mod solve;
pub mod sparse;
pub mod spline;
mod table;
mod threads;

pub use c::{CFloat, COptions, GeneratedC};
pub use control::{ControlFacts, ControllerPlan, controller_plan};
pub use derive::{Block, GeneratedFunction, LieDerivative};
pub use error::{Diag, Error, Pos};
pub use expr::{DEFAULT_NODE_LIMIT, NODES_PER_ENTRY};
pub use expr::{Graph, Node, NodeId, Var};
pub use model::{FunctionKind, FunctionSpec, MAX_LIE_ORDER, ModelSpec, Output, Symbol};
pub use program::{OpCount, Program};

use std::path::Path;
use threads::on_big_stack;

/// The result of generating one model.
#[derive(Debug)]
pub struct Generated {
    /// The emitted Rust file, formatted.
    pub code: String,
    /// The resolved model; its graph holds every derived node.
    pub model: ModelSpec,
    /// The derived functions, in emission order.
    pub functions: Vec<GeneratedFunction>,
    /// Operation count of each function, in the same order.
    pub operations: Vec<OpCount>,
}

/// Limits of one generation: they turn a model too big for the machine into an error naming
/// the function and the limit, before the memory runs out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// The most expression nodes a model and its derivations may create; past it the
    /// generation stops with an error naming what blew up ([`Error::NodeLimit`]). `None`
    /// (the default) scales the budget with the model: [`DEFAULT_NODE_LIMIT`] nodes, and
    /// [`NODES_PER_ENTRY`] more for each entry of the functions it asks for (a node takes
    /// about 150 bytes of the generator's memory).
    pub node_limit: Option<usize>,
    /// The most entries of one generated function (a Jacobian's rows times its columns);
    /// past it the generation stops before deriving the function, with an error naming it
    /// ([`Error::EntryLimit`]).
    pub max_entries: usize,
    /// The most entries (`rows * cols`) of a Jacobian or Hessian whose dense function is
    /// printed entry by entry in Rust; past it the dense function zeroes its array and
    /// assigns only the structural nonzeros (see [`sparse`]; the C output clears any block
    /// of 8 or more zeros first, whatever its size).
    pub dense_limit: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            node_limit: None,
            max_entries: derive::DEFAULT_MAX_ENTRIES,
            dense_limit: sparse::SPARSE_ONLY_ENTRIES,
        }
    }
}

/// Parses and resolves a model from source text; `path` names it in errors.
/// Its graph has the default budget of the model ([`Options::node_limit`]).
pub fn parse_str(src: &str, path: &str) -> Result<ModelSpec, Error> {
    on_big_stack(|| declare(src, path, Options::default())).map_err(|d| d.in_file(path))
}

/// Generates the Rust code of a model from source text; `path` names it in errors.
pub fn generate_str(src: &str, path: &str) -> Result<Generated, Error> {
    generate_str_with(src, path, Options::default())
}

/// [`generate_str`] with explicit limits.
pub fn generate_str_with(src: &str, path: &str, options: Options) -> Result<Generated, Error> {
    // All of it runs on the generator's threads (big stacks, see `threads`), where a panic
    // becomes an error; each function is lowered by the thread that prints it.
    let (model, functions, operations, code) = on_big_stack(|| {
        let mut model = declare(src, path, options)?;
        let declared = model.declarations();
        let frame = std::sync::OnceLock::new();
        let (functions, printed) = rayon::scope(|s| {
            // The items around the functions need only the declarations: another thread
            // formats them while the functions are derived.
            s.spawn(|_| {
                let _ = frame.set(rust::format_frame(&declared));
            });
            let functions = derive::derive_all_with(&mut model, options.max_entries)?;
            let printed = rust::lower_and_print(&model, &functions, options.dense_limit);
            Ok::<_, Diag>((functions, printed))
        })?;
        // Formatted by now: the scope ends when all it spawned has.
        let frame = frame
            .into_inner()
            .unwrap_or_else(|| rust::format_frame(&declared));
        let operations = printed.operations();
        let code = rust::assemble_file(&model, &functions, frame, printed);
        Ok((model, functions, operations, code))
    })
    .map_err(|d| d.in_file(path))?;
    Ok(Generated {
        code: code?,
        model,
        functions,
        operations,
    })
}

/// Generates the C code of a model from source text (a header and a source, see [`c`]);
/// `path` names it in errors. The bodies are the same programs as [`generate_str`] prints.
///
/// ```
/// let src = "model! { name = m; state a: \"1\" = 0.0; param k: \"1\" = 2.0;
///     der a = -k * a.sin(); fn field = vector_field(); }";
/// let c = dynsurf_codegen::generate_c_str(src, "m.rs", &Default::default()).unwrap();
/// assert!(c.header.contains("void m_field(const double *x, const m_params *p, double *dx);"));
/// assert!(c.source.contains("    const double t0 = sin(x[0]);\n    dx[0] = -(p->k * t0);\n"));
/// assert!(c.header.contains("#define M_PARAMS_DEFAULT {2.0}"));
/// ```
pub fn generate_c_str(src: &str, path: &str, options: &COptions) -> Result<GeneratedC, Error> {
    let (model, functions, programs) = derive_and_lower(src, path, options.limits)?;
    emit_c(model, functions, programs, options)
}

/// Prints the C pair of lowered functions.
fn emit_c(
    model: ModelSpec,
    functions: Vec<GeneratedFunction>,
    programs: Vec<Program>,
    options: &COptions,
) -> Result<GeneratedC, Error> {
    let lowered = pair(&functions, programs);
    let (header, source, header_name) = c::emit(&model, &lowered, options)?;
    let operations = lowered.iter().map(|l| l.program.ops).collect();
    Ok(GeneratedC {
        header,
        source,
        header_name,
        model,
        functions,
        operations,
    })
}

/// Generates the C code of a model already parsed ([`parse_str`]) whose spec of functions
/// the caller has set: a tool that needs its own functions of a user's model (the FMU export
/// needs the vector field, its Jacobian and the outputs, whatever the model file asks for)
/// builds [`FunctionSpec`]s over the model's nodes instead of editing the file's text.
/// `path` names the model in errors. The function names are checked as a model file's are.
///
/// ```
/// use dynsurf_codegen::{FunctionKind, FunctionSpec, Pos};
/// let src = "model! { name = m; state a: \"1\" = 0.0; param k: \"1\" = 2.0;
///     der a = -k * a.sin(); output y: \"1\" = 3.0 * a; }";
/// let mut model = dynsurf_codegen::parse_str(src, "m.rs").unwrap();
/// model.functions = vec![FunctionSpec {
///     name: "values".into(),
///     doc: String::new(),
///     kind: FunctionKind::Outputs,
///     span: Pos { line: 1, column: 1 },
/// }];
/// let c = dynsurf_codegen::generate_c_spec(model, "m.rs", &Default::default()).unwrap();
/// assert!(c.header.contains("void m_values(const double *x, const m_params *p, double *y);"));
/// ```
pub fn generate_c_spec(
    model: ModelSpec,
    path: &str,
    options: &COptions,
) -> Result<GeneratedC, Error> {
    let (model, functions, programs) = on_big_stack(|| {
        use rayon::prelude::*;
        let mut model = model;
        names::check_functions(&model.name, &model.functions)?;
        if options.limits.node_limit.is_none() {
            let budget = default_budget(&model);
            model.graph.set_limit(model.graph.limit().max(budget));
        }
        let functions = derive::derive_all_with(&mut model, options.limits.max_entries)?;
        let programs = functions
            .par_iter()
            .map(|f| compile::compile_function(&model.graph, f))
            .collect();
        Ok::<_, Diag>((model, functions, programs))
    })
    .map_err(|d| d.in_file(path))?;
    emit_c(model, functions, programs, options)
}

/// Reads a model file and generates its C code.
pub fn generate_c_file(path: impl AsRef<Path>, options: &COptions) -> Result<GeneratedC, Error> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|error| Error::Read {
        path: shown.clone(),
        error,
    })?;
    generate_c_str(&src, &shown, options)
}

/// Parses, derives and lowers every function of a model: what every emitter prints.
fn derive_and_lower(
    src: &str,
    path: &str,
    options: Options,
) -> Result<(ModelSpec, Vec<GeneratedFunction>, Vec<Program>), Error> {
    // Scheduling recurses along the DAG too, which derivation deepens: it runs on the big
    // stack as well (a 4000-term sum overflowed the caller's stack).
    on_big_stack(|| derive_and_lower_here(src, path, options)).map_err(|d: Diag| d.in_file(path))
}

/// [`derive_and_lower`] on a thread of the generator's pool.
fn derive_and_lower_here(
    src: &str,
    path: &str,
    options: Options,
) -> Result<(ModelSpec, Vec<GeneratedFunction>, Vec<Program>), Diag> {
    use rayon::prelude::*;
    let (model, functions) = derive_here(src, path, options)?;
    // On the generator's threads, one function each, the results in order.
    let programs = functions
        .par_iter()
        .map(|f| compile::compile_function(&model.graph, f))
        .collect();
    Ok((model, functions, programs))
}

/// Parses, resolves and derives every function of a model, on the calling thread, which
/// must have a big stack.
fn derive_here(
    src: &str,
    path: &str,
    options: Options,
) -> Result<(ModelSpec, Vec<GeneratedFunction>), Diag> {
    let mut model = declare(src, path, options)?;
    let functions = derive::derive_all_with(&mut model, options.max_entries)?;
    Ok((model, functions))
}

/// Parses a model and resolves its declarations and equations, before any derivation.
/// The model is resolved within [`DEFAULT_NODE_LIMIT`] nodes (or the limit set); without a
/// limit set its graph's budget then grows to the model's default (see
/// [`Options::node_limit`]).
fn declare(src: &str, path: &str, options: Options) -> Result<ModelSpec, Diag> {
    let ast = ast::parse_file(src)?;
    let mut model = model::build(
        &ast,
        options.node_limit.unwrap_or(DEFAULT_NODE_LIMIT),
        dir_of(path),
    )?;
    if options.node_limit.is_none() {
        let budget = default_budget(&model);
        model.graph.set_limit(budget);
    }
    Ok(model)
}

/// The default node budget of a model: [`DEFAULT_NODE_LIMIT`], and [`NODES_PER_ENTRY`] for
/// each entry of the functions it asks for.
fn default_budget(model: &ModelSpec) -> usize {
    let entries = model
        .functions
        .iter()
        .fold(0usize, |n, f| n.saturating_add(derive::entries(model, f)));
    DEFAULT_NODE_LIMIT.saturating_add(entries.saturating_mul(NODES_PER_ENTRY))
}

/// The folder of the model file `path`, where its tables' CSV files are.
fn dir_of(path: &str) -> &Path {
    Path::new(path).parent().unwrap_or(Path::new(""))
}

fn pair(functions: &[GeneratedFunction], programs: Vec<Program>) -> Vec<compile::Compiled<'_>> {
    functions
        .iter()
        .zip(programs)
        .map(|(function, program)| compile::Compiled { function, program })
        .collect()
}

/// Reads a model file and generates its Rust code.
pub fn generate_file(path: impl AsRef<Path>) -> Result<Generated, Error> {
    generate_file_with(path, Options::default())
}

/// [`generate_file`] with explicit limits.
pub fn generate_file_with(path: impl AsRef<Path>, options: Options) -> Result<Generated, Error> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let src = std::fs::read_to_string(path).map_err(|error| Error::Read {
        path: shown.clone(),
        error,
    })?;
    generate_str_with(&src, &shown, options)
}
