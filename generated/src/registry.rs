//! The registry of the generated models: every model of `models/` with its metadata and
//! every function behind one slice-based call, so tools take `--model NAME` without a line
//! of code per model. `build.rs` fills [`MODELS`](crate::MODELS).

/// One returned block of a registered function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// Its name (`f`, `G`, `J`, ...).
    pub name: &'static str,
    /// `[]` scalar, `[n]` vector, `[rows, cols]` matrix (row-major).
    pub shape: &'static [usize],
    /// The name of each index along each dimension: `axes[0]` the rows (`V'`, `h_dot`, ...),
    /// `axes[1]` the columns; empty for a scalar.
    pub axes: &'static [&'static [&'static str]],
}

/// `eval(x, u, p, out)` of a [`RegisteredFunction`].
pub type SliceEval = fn(&[f64], &[f64], &[f64], &mut [f64]);

/// A generated function behind a slice-based call.
#[derive(Clone, Copy, Debug)]
pub struct RegisteredFunction {
    /// The function's name.
    pub name: &'static str,
    /// Its doc line.
    pub doc: &'static str,
    /// Whether it reads the inputs.
    pub uses_input: bool,
    /// Its returned blocks, in order.
    pub blocks: &'static [Block],
    /// Number of returned values, all blocks flattened row-major.
    pub len: usize,
    /// Operations per call.
    pub operations: usize,
    /// `eval(x, u, p, out)`: the state, the input and the parameter values in declaration
    /// order (entries missing from a slice read as NaN, extra ones are ignored); writes the
    /// flattened values into `out` (as many as fit).
    pub eval: SliceEval,
    /// For a Jacobian or a Hessian, its sparse form: the pattern and `<name>_sparse`.
    pub sparse: Option<SparseForm>,
}

/// The sparse form of a Jacobian or Hessian: the pattern of its structural nonzeros, in
/// compressed column and as coordinates over the same order, and the call that returns
/// their values in that order (bit for bit the dense function's there).
#[derive(Clone, Copy, Debug)]
pub struct SparseForm {
    /// The sparse function's name in the generated module (`<name>_sparse`).
    pub name: &'static str,
    /// Rows of the dense matrix.
    pub rows: usize,
    /// Columns of the dense matrix.
    pub cols: usize,
    /// The pattern lists the upper triangle only (`row <= col`, a Hessian: the lower
    /// triangle is its mirror); otherwise every structural nonzero.
    pub upper_triangle: bool,
    /// `cols + 1` offsets: the nonzeros of column `j` are `colptr[j]..colptr[j + 1]`.
    pub colptr: &'static [usize],
    /// The row of each nonzero (compressed column).
    pub rowind: &'static [usize],
    /// The row of each nonzero, in the same order (coordinates).
    pub row: &'static [usize],
    /// The column of each nonzero, in the same order.
    pub col: &'static [usize],
    /// `eval(x, u, p, out)` as [`RegisteredFunction::eval`]: the values of the nonzeros.
    pub eval: SliceEval,
}

impl SparseForm {
    /// Number of structural nonzeros listed.
    pub fn nnz(&self) -> usize {
        self.rowind.len()
    }
}

/// A generated model: names, units, envelope, nominal values and functions.
#[derive(Clone, Copy, Debug)]
pub struct RegisteredModel {
    /// The model's name (its module in this crate).
    pub name: &'static str,
    /// Its doc line.
    pub doc: &'static str,
    /// The model file.
    pub source: &'static str,
    /// The model file's path inside the workspace, for messages.
    pub path: &'static str,
    /// Names of the states, in order.
    pub state_names: &'static [&'static str],
    /// Their units.
    pub state_units: &'static [&'static str],
    /// Names of the inputs, in order.
    pub input_names: &'static [&'static str],
    /// Their units.
    pub input_units: &'static [&'static str],
    /// Names of the outputs, in order.
    pub output_names: &'static [&'static str],
    /// Their units.
    pub output_units: &'static [&'static str],
    /// Names of the parameters, in order.
    pub param_names: &'static [&'static str],
    /// Their units.
    pub param_units: &'static [&'static str],
    /// The nominal parameter values.
    pub params_nominal: &'static [f64],
    /// The nominal (trim) state of the model file.
    pub x_nominal: &'static [f64],
    /// The nominal input.
    pub u_nominal: &'static [f64],
    /// Lower ends of the state envelope (`-inf` where none is declared).
    pub x_min: &'static [f64],
    /// Upper ends of the state envelope.
    pub x_max: &'static [f64],
    /// Lower ends of the input range.
    pub u_min: &'static [f64],
    /// Upper ends of the input range.
    pub u_max: &'static [f64],
    /// Whether the runtime's controllers can run the model (it then has a `control` module),
    /// or why not (`it declares no io_linearization function`).
    pub controller: Result<(), &'static str>,
    /// Every generated function, in spec order.
    pub functions: &'static [RegisteredFunction],
}

impl RegisteredModel {
    /// A function by name.
    pub fn function(&self, name: &str) -> Option<&'static RegisteredFunction> {
        self.functions.iter().find(|f| f.name == name)
    }
}

/// A registered model by name.
pub fn model(name: &str) -> Option<&'static RegisteredModel> {
    crate::MODELS.iter().copied().find(|m| m.name == name)
}

/// Copies `values` into an array, NaN where the slice is short (for the slice-based calls).
pub fn padded<const N: usize>(values: &[f64]) -> [f64; N] {
    core::array::from_fn(|i| values.get(i).copied().unwrap_or(f64::NAN))
}
