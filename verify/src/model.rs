//! The models the verifier knows, and the generated functions under test as values.
//!
//! A [`Model`] pairs the parsed spec of a model file (what each function derives from) with
//! the functions under test, each an [`EvalFn`] closure writing its outputs flattened
//! row-major. Tests wrap one of them ([`Model::map_outputs`]) to hand the verifier a
//! deliberately wrong derivative.

use crate::error::VerifyError;
use crate::tape::Tape;
use dynsurf_codegen::eval::Point;
use dynsurf_codegen::{GeneratedFunction, ModelSpec};
use std::sync::Arc;

/// A generated function behind a uniform call: `eval(x, u, p, out)` writes every output,
/// flattened row-major, into `out`; `p` holds the parameters in declaration order.
pub type EvalFn = Arc<dyn Fn(&[f64], &[f64], &[f64], &mut [f64]) + Send + Sync>;

/// One returned block of a function: its name and shape (`[]`, `[n]` or `[rows, cols]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockShape {
    /// Name (`f`, `G`, `H`, ...).
    pub name: String,
    /// Shape, row-major.
    pub shape: Vec<usize>,
}

impl From<&dynsurf_codegen::derive::Block> for BlockShape {
    fn from(b: &dynsurf_codegen::derive::Block) -> Self {
        BlockShape {
            name: b.name.clone(),
            shape: b.shape.clone(),
        }
    }
}

impl BlockShape {
    fn len(&self) -> usize {
        self.shape.iter().product()
    }
}

/// A function under test.
#[derive(Clone)]
pub struct FunctionUnderTest {
    /// Its name in the generated code.
    pub name: String,
    /// Its blocks, in order.
    pub blocks: Vec<BlockShape>,
    /// Evaluates it.
    pub eval: EvalFn,
    /// For a Jacobian or Hessian, its sparse form as the generated code states it.
    pub sparse: Option<SparseUnderTest>,
}

/// The sparse form of a Jacobian or Hessian under test: the pattern the generated code
/// states (compressed column and coordinates) and its call returning the values of the
/// nonzeros in that order.
#[derive(Clone)]
pub struct SparseUnderTest {
    /// The sparse function's name in the generated code (`<name>_sparse`).
    pub name: String,
    /// Rows of the dense matrix.
    pub rows: usize,
    /// Columns of the dense matrix.
    pub cols: usize,
    /// The pattern lists the upper triangle only (a Hessian; the lower is its mirror).
    pub upper_triangle: bool,
    /// `cols + 1` offsets of the compressed columns.
    pub colptr: Vec<usize>,
    /// The row of each nonzero (compressed column).
    pub rowind: Vec<usize>,
    /// The row of each nonzero, in the same order (coordinates).
    pub row: Vec<usize>,
    /// The column of each nonzero.
    pub col: Vec<usize>,
    /// Writes the values of the nonzeros, in the pattern's order.
    pub eval: EvalFn,
}

impl SparseUnderTest {
    /// Number of nonzeros the coordinates list.
    pub fn nnz(&self) -> usize {
        self.row.len()
    }

    /// Evaluates the nonzeros at a point.
    pub fn call(&self, at: &Point) -> Vec<f64> {
        let mut out = vec![f64::NAN; self.nnz()];
        (self.eval)(&at.x, &at.u, &at.p, &mut out);
        out
    }

    /// What is wrong with the pattern, if anything: the compressed columns and the
    /// coordinates must list the same entries, in range, rows increasing within a column
    /// (and in the upper triangle for a Hessian).
    pub fn malformed(&self) -> Option<String> {
        let n = self.rowind.len();
        if self.colptr.len() != self.cols + 1 {
            return Some(format!(
                "{} column pointers for {} columns",
                self.colptr.len(),
                self.cols
            ));
        }
        if self.colptr.first() != Some(&0) || self.colptr.last() != Some(&n) {
            return Some(format!(
                "the column pointers run from {:?} to {:?}, not 0 to {n}",
                self.colptr.first(),
                self.colptr.last()
            ));
        }
        if self.row.len() != n || self.col.len() != n {
            return Some(format!(
                "{n} compressed-column rows but {} coordinate rows and {} columns",
                self.row.len(),
                self.col.len()
            ));
        }
        for j in 0..self.cols {
            let (a, b) = (self.colptr[j], self.colptr[j + 1]);
            if a > b {
                return Some(format!(
                    "column pointer {j} is past column pointer {}",
                    j + 1
                ));
            }
            for k in a..b {
                let i = self.rowind[k];
                if i >= self.rows || (k > a && self.rowind[k - 1] >= i) {
                    return Some(format!(
                        "row {i} of nonzero {k} is out of range or out of order"
                    ));
                }
                if self.row[k] != i || self.col[k] != j {
                    return Some(format!(
                        "nonzero {k} is ({}, {}) in coordinates and ({i}, {j}) in compressed column",
                        self.row[k], self.col[k]
                    ));
                }
                if self.upper_triangle && i > j {
                    return Some(format!("nonzero {k} ({i}, {j}) is below the diagonal"));
                }
            }
        }
        None
    }
}

impl FunctionUnderTest {
    /// Number of outputs, all blocks flattened.
    pub fn len(&self) -> usize {
        self.blocks.iter().map(BlockShape::len).sum()
    }

    /// True when the function returns nothing.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Evaluates it at a point.
    pub fn call(&self, at: &Point) -> Vec<f64> {
        let mut out = vec![f64::NAN; self.len()];
        (self.eval)(&at.x, &at.u, &at.p, &mut out);
        out
    }

    /// The label of the flattened entry `k`: `G[1][0]`, `grad[3]`, `lie`.
    pub fn entry_label(&self, mut k: usize) -> String {
        for b in &self.blocks {
            let n = b.len();
            if k < n {
                return match b.shape.as_slice() {
                    [] => b.name.clone(),
                    [_] => format!("{}[{k}]", b.name),
                    [_, cols] => format!("{}[{}][{}]", b.name, k / cols, k % cols),
                    _ => format!("{}[{k}]", b.name),
                };
            }
            k -= n;
        }
        format!("out[{k}]")
    }
}

/// A model: its spec, the generator's derivation of it, and the functions under test.
#[derive(Clone)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// The parsed model file: states, inputs, parameters with envelopes, the DAG of the
    /// equations and the spec of each function.
    pub spec: ModelSpec,
    /// What the generator derives from the spec, in emission order (used for the layout of
    /// each function and to bound its rounding error, never as a reference value).
    pub derived: Vec<GeneratedFunction>,
    /// The functions under test.
    pub functions: Vec<FunctionUnderTest>,
    /// Tape of each function's own DAG nodes (same order as `functions`), for rounding bounds.
    pub(crate) own_tapes: Vec<Tape>,
}

/// The names of the built-in models: every model of `dynsurf-generated`'s registry.
pub fn builtin_names() -> Vec<&'static str> {
    dynsurf_generated::MODELS.iter().map(|m| m.name).collect()
}

impl Model {
    /// A built-in model by name (any model file of `generated/models/`).
    pub fn builtin(name: &str) -> Result<Model, VerifyError> {
        match dynsurf_generated::model(name) {
            Some(m) => registered(m),
            None => Err(VerifyError::UnknownModel {
                name: name.to_string(),
                known: builtin_names().join(", "),
            }),
        }
    }

    /// Builds a model from its source and its generated functions.
    pub fn new(
        source: &str,
        path: &str,
        functions: Vec<FunctionUnderTest>,
    ) -> Result<Model, VerifyError> {
        let spec = dynsurf_codegen::parse_str(source, path).map_err(VerifyError::Model)?;
        let mut derived_spec = spec.clone();
        let derived = dynsurf_codegen::derive::derive_all(&mut derived_spec)
            .map_err(|d| VerifyError::Model(d.in_file(path)))?;
        let mismatch = |message: String| VerifyError::Mismatch {
            model: spec.name.clone(),
            message,
        };
        let mut own_tapes = Vec::new();
        for f in &functions {
            let Some(d) = derived.iter().find(|d| d.name == f.name) else {
                return Err(mismatch(format!(
                    "`{}` is not derived from the model file",
                    f.name
                )));
            };
            let shapes: Vec<BlockShape> = d.blocks.iter().map(BlockShape::from).collect();
            if shapes != f.blocks {
                return Err(mismatch(format!(
                    "`{}` has other blocks than its spec",
                    f.name
                )));
            }
            let roots: Vec<_> = d
                .blocks
                .iter()
                .flat_map(|b| b.nodes.iter().copied())
                .collect();
            own_tapes.push(Tape::new(&derived_spec.graph, &roots));
        }
        // The derivation only adds nodes: the spec's graph is a prefix of the derived one, so
        // every id of `spec` means the same node in `derived_spec`.
        Ok(Model {
            name: spec.name.clone(),
            spec: derived_spec,
            derived,
            functions,
            own_tapes,
        })
    }

    /// The index of a function by name.
    pub fn function_index(&self, name: &str) -> Result<usize, VerifyError> {
        self.functions
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| VerifyError::UnknownFunction {
                model: self.name.clone(),
                name: name.to_string(),
                known: self
                    .functions
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Replaces a function by itself followed by `edit(p, outputs)` on its flattened
    /// outputs (`p`: the parameter values): the way a test plants a deliberate error in one
    /// entry.
    pub fn map_outputs(
        &mut self,
        name: &str,
        edit: impl Fn(&[f64], &mut [f64]) + Send + Sync + 'static,
    ) -> Result<(), VerifyError> {
        let k = self.function_index(name)?;
        let inner = self.functions[k].eval.clone();
        self.functions[k].eval = Arc::new(move |x, u, p, out| {
            inner(x, u, p, out);
            edit(p, out);
        });
        Ok(())
    }

    /// Replaces the sparse form of a function by `edit` of it: the way a test plants a
    /// deliberate error in a pattern (an entry left out) or in the sparse values.
    pub fn map_sparse(
        &mut self,
        name: &str,
        edit: impl FnOnce(&mut SparseUnderTest),
    ) -> Result<(), VerifyError> {
        let k = self.function_index(name)?;
        match self.functions[k].sparse.as_mut() {
            Some(s) => {
                edit(s);
                Ok(())
            }
            None => Err(VerifyError::Mismatch {
                model: self.name.clone(),
                message: format!("`{name}` has no sparse form"),
            }),
        }
    }

    /// The nominal point (the trim point of the model file), nominal parameters.
    pub fn trim_point(&self) -> Point {
        self.spec.nominal_point()
    }

    /// The rounding bound of a function's own evaluation at a point.
    pub(crate) fn own_error(&self, k: usize, at: &Point) -> Vec<f64> {
        self.own_error_with(k, at, &[])
    }

    /// As [`Model::own_error`], with the states known only to within `x_err`.
    pub(crate) fn own_error_with(&self, k: usize, at: &Point, x_err: &[f64]) -> Vec<f64> {
        self.own_tapes[k].eval_with_state_error(at, x_err).1
    }
}

/// A model of `dynsurf-generated`'s registry, its functions called through their slices.
fn registered(m: &dynsurf_generated::RegisteredModel) -> Result<Model, VerifyError> {
    let functions = m
        .functions
        .iter()
        .map(|info| {
            let eval = info.eval;
            let sparse = info.sparse.map(|s| {
                let eval = s.eval;
                SparseUnderTest {
                    name: s.name.to_string(),
                    rows: s.rows,
                    cols: s.cols,
                    upper_triangle: s.upper_triangle,
                    colptr: s.colptr.to_vec(),
                    rowind: s.rowind.to_vec(),
                    row: s.row.to_vec(),
                    col: s.col.to_vec(),
                    eval: Arc::new(move |x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]| {
                        eval(x, u, p, out)
                    }) as EvalFn,
                }
            });
            FunctionUnderTest {
                sparse,
                name: info.name.to_string(),
                blocks: info
                    .blocks
                    .iter()
                    .map(|b| BlockShape {
                        name: b.name.to_string(),
                        shape: b.shape.to_vec(),
                    })
                    .collect(),
                eval: Arc::new(move |x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]| {
                    eval(x, u, p, out)
                }),
            }
        })
        .collect();
    Model::new(m.source, m.path, functions)
}
