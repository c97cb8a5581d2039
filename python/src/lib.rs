//! dynsurf for Python (`pip install ./python`): generate flat Rust or C from a model, evaluate
//! its generated functions on NumPy arrays (one point or a stack of them, the GIL released),
//! and verify its derivatives; trim, simulate, run Monte Carlo campaigns of, linearise and
//! choose the gains of the winged cone's closed loop, each answer the data the command line
//! writes as JSON. A built-in model is evaluated through the code compiled into this module;
//! a user's model file through the C the generator emits for it, compiled with the system C
//! compiler (as `dynsurf eval --model FILE` does).
//!
//! A long call runs with the GIL released and checks for signals while it runs: Ctrl-C
//! raises `KeyboardInterrupt` within a fraction of a second (a campaign's workers stop after
//! the runs in flight; a computation that cannot stop midway finishes in the background and
//! its result is dropped).
//!
//! ```python
//! import dynsurf, numpy as np
//! m = dynsurf.Model.builtin("winged_cone")
//! out = m.eval("f_g", m.x_nominal)          # {"f": array (2,), "G": array (2, 2)}
//! batch = m.eval("f_g", np.tile(m.x_nominal, (1000, 1)))   # G: (1000, 2, 2)
//! ```

use dynsurf_runtime::{ControlModel, WINGED_CONE_NX, WingedCone};
use dynsurf_verify::EvalFn;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

pyo3::create_exception!(
    dynsurf,
    DynsurfError,
    PyException,
    "An error of dynsurf: a model error (with its file:line:column), a bad argument, or a \
     failure of the tool."
);

fn error(e: impl std::fmt::Display) -> PyErr {
    DynsurfError::new_err(e.to_string())
}

/// How often a long call looks for a signal (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a thread of its own with the GIL released, checking for signals every
/// [`SIGNAL_POLL`]: a pending `KeyboardInterrupt` (or any exception a signal handler
/// raises) is returned at once, after setting `stop` (if given) so that work which watches
/// it ends early; the thread finishes in the background and its result is dropped.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    stop: Option<Arc<AtomicBool>>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, mut rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("dynsurf".into())
        .spawn(move || {
            // The receiver is gone when the call was interrupted: nothing to tell.
            let _ = tx.send(work());
        })
        .map_err(|e| error(format!("cannot start a thread: {e}")))?;
    loop {
        // The receiver moves in and out: it is Send but not Sync.
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match got {
            Ok(value) => return Ok(value),
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    if let Some(stop) = &stop {
                        stop.store(true, Ordering::SeqCst);
                    }
                    return Err(e);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(error("the computation failed (a panic in dynsurf)"));
            }
        }
    }
}

/// `value` (serialised by serde) as the Python object `json.loads` makes of its JSON.
fn to_python(py: Python<'_>, value: &impl serde::Serialize) -> PyResult<Py<PyAny>> {
    let json = serde_json::to_string(value).map_err(error)?;
    let loads = py.import("json")?.getattr("loads")?;
    Ok(loads.call1((json,))?.unbind())
}

/// TOML given as a path to a file or as the text itself: a string naming an existing file
/// is read; anything else holding `=` or `[` is taken as the text.
fn toml_text(what: &str, value: &str) -> PyResult<String> {
    let path = std::path::Path::new(value);
    if !value.contains('\n') && path.is_file() {
        return std::fs::read_to_string(path)
            .map_err(|e| error(format!("{value}: cannot read the {what} file: {e}")));
    }
    if value.contains('=') || value.contains('[') {
        return Ok(value.to_string());
    }
    Err(error(format!(
        "{what} {value:?} is neither a file nor TOML text"
    )))
}

/// The model's text and the name to give it in messages: `model` is a path to a model file,
/// or the text of one (anything holding `model!`).
fn model_text(model: &str) -> PyResult<(String, String)> {
    if model.contains("model!") {
        return Ok((model.to_string(), "<model text>".to_string()));
    }
    let text = std::fs::read_to_string(model)
        .map_err(|e| error(format!("{model}: cannot read the model file: {e}")))?;
    Ok((text, model.to_string()))
}

/// Generates code for a model: `lang` "rust" (one file, f64) or "c" (the source; the header
/// is `generate_header`), `float` "f64" or "f32" (C only).
#[pyfunction]
#[pyo3(signature = (model, lang = "rust", float = "f64"))]
fn generate(model: &str, lang: &str, float: &str) -> PyResult<String> {
    let (text, path) = model_text(model)?;
    match (lang, float) {
        ("rust", "f64") => dynsurf_codegen::generate_str(&text, &path)
            .map(|g| g.code)
            .map_err(error),
        ("rust", _) => Err(error(
            "float='f32' is for lang='c' only; the Rust output is f64",
        )),
        ("c", _) => generate_c(&text, &path, float).map(|c| c.source),
        _ => Err(error(format!("lang must be 'rust' or 'c', not {lang:?}"))),
    }
}

/// The C header of a model (see `generate`).
#[pyfunction]
#[pyo3(signature = (model, float = "f64"))]
fn generate_header(model: &str, float: &str) -> PyResult<String> {
    let (text, path) = model_text(model)?;
    generate_c(&text, &path, float).map(|c| c.header)
}

fn generate_c(text: &str, path: &str, float: &str) -> PyResult<dynsurf_codegen::GeneratedC> {
    let float = match float {
        "f64" => dynsurf_codegen::CFloat::F64,
        "f32" => dynsurf_codegen::CFloat::F32,
        other => {
            return Err(error(format!(
                "float must be 'f64' or 'f32', not {other:?}"
            )));
        }
    };
    let options = dynsurf_codegen::COptions {
        float,
        ..dynsurf_codegen::COptions::default()
    };
    dynsurf_codegen::generate_c_str(text, path, &options).map_err(error)
}

/// Points evaluated between two looks for Ctrl-C in a batched `eval`.
const EVAL_CHUNK: usize = 16384;

/// One generated function: its blocks (name, shape) and its call.
struct Function {
    name: String,
    blocks: Vec<(String, Vec<usize>)>,
    eval: EvalFn,
}

impl Function {
    fn len(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| b.1.iter().product::<usize>())
            .sum()
    }
}

/// A model: names, units, envelope, nominal values, and its generated functions.
#[pyclass(frozen)]
struct Model {
    #[pyo3(get)]
    name: String,
    #[pyo3(get)]
    state_names: Vec<String>,
    #[pyo3(get)]
    state_units: Vec<String>,
    #[pyo3(get)]
    input_names: Vec<String>,
    #[pyo3(get)]
    input_units: Vec<String>,
    #[pyo3(get)]
    param_names: Vec<String>,
    #[pyo3(get)]
    x_nominal: Vec<f64>,
    #[pyo3(get)]
    u_nominal: Vec<f64>,
    #[pyo3(get)]
    params_nominal: Vec<f64>,
    /// `(lo, hi)` of each state, `None` where the model declares no envelope.
    #[pyo3(get)]
    envelope: Vec<Option<(f64, f64)>>,
    functions: Vec<Function>,
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// `values` as an array of `shape` (one point) or `(n, *shape)` (a stack of `n`).
fn array<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
    n: Option<usize>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut dims: Vec<usize> = n.into_iter().collect();
    dims.extend_from_slice(shape);
    let a = ArrayD::from_shape_vec(IxDyn(&dims), values).map_err(error)?;
    Ok(a.into_pyarray(py))
}

/// Rows of an argument (anything `numpy.asarray` takes): `(rows, n)` where `n` is `None`
/// for one point of `width` values.
fn rows(what: &str, a: &Bound<'_, PyAny>, width: usize) -> PyResult<(Vec<f64>, Option<usize>)> {
    let np = a.py().import("numpy")?;
    let a = np.getattr("asarray")?.call1((a, "float64"))?;
    let a: PyReadonlyArrayDyn<'_, f64> = a
        .extract()
        .map_err(|_| error(format!("{what} is not an array of numbers")))?;
    let shape = a.shape().to_vec();
    let values: Vec<f64> = a.as_array().iter().copied().collect();
    match shape.as_slice() {
        [w] if *w == width => Ok((values, None)),
        [n, w] if *w == width => Ok((values, Some(*n))),
        _ => Err(error(format!(
            "{what} has shape {shape:?}; expected ({width},) or (n, {width})"
        ))),
    }
}

#[pymethods]
impl Model {
    /// A model built into dynsurf (any file of `generated/models/`), by name.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Model> {
        let Some(m) = dynsurf_generated::model(name) else {
            return Err(error(format!(
                "unknown model `{name}` (known: {})",
                dynsurf_verify::builtin_names().join(", ")
            )));
        };
        Ok(Model {
            name: m.name.to_string(),
            state_names: strings(m.state_names),
            state_units: strings(m.state_units),
            input_names: strings(m.input_names),
            input_units: strings(m.input_units),
            param_names: strings(m.param_names),
            x_nominal: m.x_nominal.to_vec(),
            u_nominal: m.u_nominal.to_vec(),
            params_nominal: m.params_nominal.to_vec(),
            envelope: m
                .x_min
                .iter()
                .zip(m.x_max)
                .map(|(lo, hi)| (lo.is_finite() || hi.is_finite()).then_some((*lo, *hi)))
                .collect(),
            functions: m
                .functions
                .iter()
                .map(|f| {
                    let eval = f.eval;
                    Function {
                        name: f.name.to_string(),
                        blocks: f
                            .blocks
                            .iter()
                            .map(|b| (b.name.to_string(), b.shape.to_vec()))
                            .collect(),
                        eval: std::sync::Arc::new(eval),
                    }
                })
                .collect(),
        })
    }

    /// A model file of the user's: its functions are the C the generator emits for it,
    /// compiled with the system C compiler (`$CC`, else `cc`).
    #[staticmethod]
    fn load(py: Python<'_>, path: &str) -> PyResult<Model> {
        let path = path.to_string();
        let m = py
            .detach(|| dynsurf::model_file::compiled_model(std::path::Path::new(&path)))
            .map_err(|e| error(format!("{e:#}")))?;
        let spec = &m.spec;
        let pick = |v: &[dynsurf_codegen::Symbol], f: fn(&dynsurf_codegen::Symbol) -> String| {
            v.iter().map(f).collect::<Vec<_>>()
        };
        Ok(Model {
            name: m.name.clone(),
            state_names: pick(&spec.states, |s| s.name.clone()),
            state_units: pick(&spec.states, |s| s.unit.clone()),
            input_names: pick(&spec.inputs, |s| s.name.clone()),
            input_units: pick(&spec.inputs, |s| s.unit.clone()),
            param_names: pick(&spec.params, |s| s.name.clone()),
            x_nominal: spec.states.iter().map(|s| s.nominal).collect(),
            u_nominal: spec.inputs.iter().map(|s| s.nominal).collect(),
            params_nominal: spec.params.iter().map(|s| s.nominal).collect(),
            envelope: spec.states.iter().map(|s| s.range).collect(),
            functions: m
                .functions
                .iter()
                .map(|f| Function {
                    name: f.name.clone(),
                    blocks: f
                        .blocks
                        .iter()
                        .map(|b| (b.name.clone(), b.shape.clone()))
                        .collect(),
                    eval: f.eval.clone(),
                })
                .collect(),
        })
    }

    /// The generated functions: `{name: {block: shape}}`.
    #[getter]
    fn functions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for f in &self.functions {
            let blocks = PyDict::new(py);
            for (name, shape) in &f.blocks {
                blocks.set_item(name, shape.clone())?;
            }
            d.set_item(&f.name, blocks)?;
        }
        Ok(d)
    }

    /// Evaluates function `name` at `x` (shape `(nx,)`, or `(n, nx)` for `n` points at once,
    /// evaluated with the GIL released), with the inputs `u` (default: nominal; `(nu,)` for
    /// all points or `(n, nu)`) and the parameters `params` (default: nominal; `(np,)`).
    /// Returns `{block: array}`, each of the block's shape, or `(n, *shape)` for a stack.
    #[pyo3(signature = (name, x, u = None, params = None))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        x: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let Some(f) = self.functions.iter().find(|f| f.name == name) else {
            let known: Vec<&str> = self.functions.iter().map(|f| f.name.as_str()).collect();
            return Err(error(format!(
                "model `{}` has no function `{name}` (its functions: {})",
                self.name,
                known.join(", ")
            )));
        };
        let (nx, nu, np) = (
            self.state_names.len(),
            self.input_names.len(),
            self.param_names.len(),
        );
        let (xs, n) = rows("x", x, nx)?;
        let (us, nu_rows) = match u {
            Some(u) => rows("u", u, nu)?,
            None => (self.u_nominal.clone(), None),
        };
        let p = match params {
            Some(p) => match rows("params", p, np)? {
                (p, None) => p,
                (_, Some(_)) => return Err(error("params is one vector of the parameters")),
            },
            None => self.params_nominal.clone(),
        };
        let points = n.unwrap_or(1);
        if let Some(k) = nu_rows
            && k != points
        {
            return Err(error(format!("u has {k} rows where x has {points}")));
        }
        let len = f.len();
        let mut out = vec![0.0; len * points];
        // In chunks, the GIL released for each, looking for Ctrl-C between them.
        for (c, chunk) in out.chunks_mut(len.max(1) * EVAL_CHUNK).enumerate() {
            let first = c * EVAL_CHUNK;
            let eval = &f.eval;
            let (xs, us, p) = (&xs, &us, &p);
            py.detach(move || {
                for (j, o) in chunk.chunks_mut(len.max(1)).enumerate() {
                    let k = first + j;
                    let xk = &xs[k * nx..(k + 1) * nx];
                    let uk = match nu_rows {
                        Some(_) => &us[k * nu..(k + 1) * nu],
                        None => &us[..],
                    };
                    eval(xk, uk, p, o);
                }
            });
            py.check_signals()?;
        }
        let result = PyDict::new(py);
        let mut at = 0;
        for (name, shape) in &f.blocks {
            let size: usize = shape.iter().product();
            let mut values = Vec::with_capacity(size * points);
            for k in 0..points {
                values.extend_from_slice(&out[k * len + at..k * len + at + size]);
            }
            result.set_item(name, array(py, values, shape, n)?)?;
            at += size;
        }
        Ok(result)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({:?}: {} states, {} inputs, {} functions)",
            self.name,
            self.state_names.len(),
            self.input_names.len(),
            self.functions.len()
        )
    }
}

/// Verifies every generated function of a model (a built-in name or a model file) at
/// `points` random points of its envelope; returns the report as `dynsurf verify` writes it
/// in JSON (a dict; `report["passed"]` is the verdict).
#[pyfunction]
#[pyo3(signature = (model, points = 1000, seed = 1))]
fn verify(py: Python<'_>, model: &str, points: usize, seed: u64) -> PyResult<Py<PyAny>> {
    let model = model.to_string();
    let json = interruptible(py, None, move || -> Result<String, String> {
        let m = if dynsurf_generated::model(&model).is_some() {
            dynsurf_verify::Model::builtin(&model).map_err(|e| e.to_string())?
        } else {
            dynsurf::model_file::compiled_model(std::path::Path::new(&model))
                .map_err(|e| format!("{e:#}"))?
        };
        let options = dynsurf_verify::VerifyOptions {
            points,
            seed,
            ..dynsurf_verify::VerifyOptions::default()
        };
        let report = dynsurf_verify::Verification::new(m, options)
            .map_err(|e| e.to_string())?
            .run();
        report.to_json().map_err(|e| e.to_string())
    })?
    .map_err(error)?;
    let loads = py.import("json")?.getattr("loads")?;
    Ok(loads.call1((json,))?.unbind())
}

/// The controller of a name: `dsc`, `dsc-plain` or `feedback-linearization`.
fn controller(name: &str) -> PyResult<dynsurf_runtime::ControllerKind> {
    name.parse().map_err(error)
}

/// Runs `job` for the model named `name`.
fn with_model<J: dynsurf_runtime::ModelJob<Output = PyResult<T>>, T>(
    name: &str,
    job: J,
) -> PyResult<T> {
    dynsurf_runtime::with_control_model(name, job).map_err(error)?
}

/// One closed-loop run, once the model is known.
struct Simulate<'a, 'py> {
    py: Python<'py>,
    scenario: &'a str,
    kind: dynsurf_runtime::ControllerKind,
}

impl dynsurf_runtime::ModelJob for Simulate<'_, '_> {
    type Output = PyResult<dynsurf_runtime::RunResult>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output {
        let scenario = dynsurf::inputs::scenario::<M, NX>(self.scenario).map_err(error)?;
        let kind = self.kind;
        interruptible(self.py, None, move || {
            dynsurf_runtime::run_scenario::<M, NX>(&scenario, kind)
        })?
        .map_err(error)
    }
}

/// A closed-loop run on `scenario` (a built-in name such as `xu2004`, `paper-dist-unc`,
/// `arm-step` or `step-dist`, or a scenario TOML file) with `controller`, of `model` (default:
/// the built-in scenario's, else the winged cone): `{column: array}` of its time series (the
/// columns of `timeseries.csv`, docs/results.md), `"summary"`, the run's summary as
/// `summary.json` holds it, and, when pandas is installed, `"frame"`: the time series as a
/// `pandas.DataFrame` (one column each, in the file's order).
#[pyfunction]
#[pyo3(signature = (scenario, controller = "dsc", model = None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    controller: &str,
    model: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = self::controller(controller)?;
    let run = with_model(
        &dynsurf::inputs::model_for(model, scenario),
        Simulate { py, scenario, kind },
    )?;
    let d = PyDict::new(py);
    let columns = PyDict::new(py);
    for name in &run.columns {
        let values = run.column(name).unwrap_or_default();
        let n = values.len();
        let a = array(py, values, &[n], None)?;
        d.set_item(name, &a)?;
        columns.set_item(name, a)?;
    }
    d.set_item("summary", to_python(py, &run.summary)?)?;
    // Only a missing pandas leaves the frame out; any other failure is the caller's to see.
    match py.import("pandas") {
        Ok(pandas) => {
            let frame = pandas.getattr("DataFrame")?.call1((columns,))?;
            d.set_item("frame", frame)?;
        }
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyImportError>(py) => {}
        Err(e) => return Err(e),
    }
    Ok(d)
}

/// The scenario and spread of a campaign or a stability analysis.
fn scenario_and_spread<M: ControlModel<NX>, const NX: usize>(
    scenario: &str,
    spread: Option<&str>,
) -> PyResult<(dynsurf_runtime::Scenario, Option<dynsurf_runtime::Spread>)> {
    let words = M::parameter_words();
    let scenario = dynsurf::inputs::scenario::<M, NX>(scenario).map_err(error)?;
    let spread = match spread {
        Some(path) => Some(
            dynsurf::inputs::spread(std::path::Path::new(path), &scenario, &words)
                .map_err(error)?,
        ),
        None => None,
    };
    Ok((scenario, spread))
}

/// CPU time of this process (user + system) from /proc, where it is there.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// A Monte Carlo campaign of `model` (default: the built-in scenario's, else the winged cone;
/// `dynsurf campaign`, docs/campaign.md): `runs` runs of `scenario` (a built-in name or a TOML file) over the plant's scale factors drawn
/// from `spread` (a spread TOML file; the defaults when `None`), run `i` seeded with `seed`
/// on stream `i`, on `threads` worker threads (default one per core). Returns the campaign's
/// summary as `dynsurf campaign --json` prints it (docs/schemas/campaign.schema.json). With
/// `out`, also writes the campaign's files there as the command does (`summary.json`,
/// `runs.csv`, `histograms.svg`, `parameters.svg`, `worst/*.toml`), and the worst cases name
/// their rerun files; without, their `scenario_file` and `command` are `None`. Ctrl-C stops
/// the workers after the runs in flight and raises `KeyboardInterrupt`; nothing is written.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed = 0, spread = None, controller = "dsc", worst = 5, threads = None, out = None, model = None))]
#[allow(clippy::too_many_arguments)]
fn campaign(
    py: Python<'_>,
    scenario: &str,
    runs: usize,
    seed: u64,
    spread: Option<&str>,
    controller: &str,
    worst: usize,
    threads: Option<usize>,
    out: Option<std::path::PathBuf>,
    model: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let kind = self::controller(controller)?;
    let job = Campaign {
        py,
        scenario,
        runs,
        seed,
        spread,
        kind,
        worst,
        threads,
        out,
    };
    with_model(&dynsurf::inputs::model_for(model, scenario), job)
}

/// A campaign, once the model is known.
struct Campaign<'a, 'py> {
    py: Python<'py>,
    scenario: &'a str,
    runs: usize,
    seed: u64,
    spread: Option<&'a str>,
    kind: dynsurf_runtime::ControllerKind,
    worst: usize,
    threads: Option<usize>,
    out: Option<std::path::PathBuf>,
}

impl dynsurf_runtime::ModelJob for Campaign<'_, '_> {
    type Output = PyResult<Py<PyAny>>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output {
        campaign_of::<M, NX>(self)
    }
}

fn campaign_of<M: ControlModel<NX>, const NX: usize>(job: Campaign<'_, '_>) -> PyResult<Py<PyAny>> {
    use dynsurf_runtime::{CampaignOptions, Spread, run_campaign, worker_threads};
    let (py, runs, out) = (job.py, job.runs, job.out);
    let (scenario, spread) = scenario_and_spread::<M, NX>(job.scenario, job.spread)?;
    let spread = spread.unwrap_or_else(|| Spread::defaults_for(&scenario, &M::parameter_words()));
    let options = CampaignOptions {
        runs,
        seed: job.seed,
        controller: job.kind,
        worst: job.worst,
        shard: None,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (threads, _capped) = worker_threads(job.threads, runs, cores).map_err(error)?;
    // Before any run: the folder can take the output, and no other run writes there.
    let folder = match &out {
        Some(dir) => Some(dynsurf::output::OutputDir::open(dir).map_err(error)?),
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let (campaign, wall, cpu, threads) = interruptible(py, Some(stop), move || {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| format!("cannot start the worker threads: {e}"))?;
        let cpu0 = cpu_seconds();
        let start = std::time::Instant::now();
        let c =
            pool.install(|| run_campaign::<M, NX>(&scenario, &spread, &options, &flag, &|_| {}));
        let wall = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
        c.map(|c| (c, wall, cpu, pool.current_num_threads()))
            .map_err(|e| e.to_string())
    })?
    .map_err(error)?;
    let timing = cpu.map(
        |cpu| serde_json::json!({"wall_seconds": wall, "cpu_seconds": cpu, "threads": threads}),
    );
    let worst = match (&out, folder) {
        (Some(dir), Some(folder)) => {
            let files = dynsurf::campaign_files::write_campaign_to(
                folder.staging(),
                dir,
                &campaign,
                timing.clone(),
            )
            .map_err(error)?;
            folder.commit().map_err(error)?;
            files.worst
        }
        _ => Vec::new(),
    };
    let stats = campaign.statistics();
    let doc = dynsurf::campaign_files::campaign_json(&campaign, &stats, &worst, timing);
    to_python(py, &doc)
}

/// The closed loop of `model` (default: the built-in scenario's, else the winged cone)
/// linearised at its equilibrium (`dynsurf stability --json`): for `controller` (default all three) on `scenario` (its trim and gains), a list
/// of analyses (eigenvalues with frequency and damping, the dominant and least-damped modes,
/// per-input gain margins, the networks' integrator gains;
/// docs/schemas/stability.schema.json); with `spread` (a spread TOML file), every corner of
/// its box and the worst per controller (docs/schemas/stability-corners.schema.json).
#[pyfunction]
#[pyo3(signature = (scenario = None, controller = None, spread = None, model = None))]
fn stability(
    py: Python<'_>,
    scenario: Option<&str>,
    controller: Option<&str>,
    spread: Option<&str>,
    model: Option<&str>,
) -> PyResult<Py<PyAny>> {
    use dynsurf_runtime::ControllerKind;
    let kinds: Vec<ControllerKind> = match controller {
        Some(name) => vec![self::controller(name)?],
        None => ControllerKind::ALL.to_vec(),
    };
    let scenario = scenario.unwrap_or_else(|| dynsurf::inputs::analysis_scenario(model));
    let json = with_model(
        &dynsurf::inputs::model_for(model, scenario),
        Stability {
            py,
            scenario,
            spread,
            kinds,
        },
    )?;
    let loads = py.import("json")?.getattr("loads")?;
    Ok(loads.call1((json,))?.unbind())
}

/// A stability analysis, once the model is known: its JSON text.
struct Stability<'a, 'py> {
    py: Python<'py>,
    scenario: &'a str,
    spread: Option<&'a str>,
    kinds: Vec<dynsurf_runtime::ControllerKind>,
}

impl dynsurf_runtime::ModelJob for Stability<'_, '_> {
    type Output = PyResult<String>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Self::Output {
        let (scenario, spread) = scenario_and_spread::<M, NX>(self.scenario, self.spread)?;
        let kinds = self.kinds;
        interruptible(self.py, None, move || -> Result<String, String> {
            let text = match spread {
                None => {
                    let analyses = dynsurf::stability::at_scenario::<M, NX>(&scenario, &kinds)
                        .map_err(|e| e.to_string())?;
                    serde_json::to_string(&analyses)
                }
                Some(spread) => {
                    let all = dynsurf::stability::over_spread::<M, NX>(&scenario, &kinds, &spread);
                    serde_json::to_string(&all)
                }
            };
            text.map_err(|e| e.to_string())
        })?
        .map_err(error)
    }
}

/// The feasible region of a partial gain set (the missing `tau_i`, `eta_i`), as
/// `dynsurf gains --check FILE --json` prints it for one certificate.
#[derive(serde::Serialize)]
struct Region {
    certificate: dynsurf_verify::gains::Certificate,
    missing: Vec<String>,
    alpha0_max: f64,
    rows: Vec<dynsurf_verify::gains::RegionRow>,
}

/// Gain feasibility under the paper's stability proof (`dynsurf gains --json`,
/// docs/gains.md): with `query` (a query TOML file or its text; `None` for the defaults),
/// the answer of the query (docs/schemas/gains-query.schema.json); with `check` (a gain-set
/// TOML file or its text), the check of a complete set under each certificate
/// (gains-check.schema.json), or, for a partial one (without some `tau_i`, `eta_i`), the
/// region of the missing values that makes it admissible (gains-region.schema.json).
/// `dynsurf gains --simulate` (the closed-loop confirmation) has no counterpart here: run
/// `simulate` with the gains in a scenario file.
#[pyfunction]
#[pyo3(signature = (query = None, check = None))]
fn gains(py: Python<'_>, query: Option<&str>, check: Option<&str>) -> PyResult<Py<PyAny>> {
    use dynsurf_verify::gains::{self, Certificate, CheckFile, GainQuery, RawQuery};
    let check = check.map(|c| toml_text("gain set", c)).transpose()?;
    let query = query.map(|q| toml_text("query", q)).transpose()?;
    let json = interruptible(py, None, move || -> Result<String, String> {
        let text = match (query, check) {
            (Some(_), Some(_)) => {
                return Err("give a query or a gain set to check, not both".into());
            }
            (query, None) => {
                let raw = match query {
                    Some(q) => GainQuery::raw_from_toml(&q).map_err(|e| e.to_string())?,
                    None => RawQuery::default(),
                };
                let query = raw.into_query().map_err(|e| e.to_string())?;
                let outcome = gains::solve(&query).map_err(|e| e.to_string())?;
                serde_json::to_string(&outcome)
            }
            (None, Some(text)) => {
                let file = CheckFile::from_toml(&text).map_err(|e| e.to_string())?;
                let certs = match file.certificate {
                    Some(c) => vec![c],
                    None => vec![Certificate::Paper, Certificate::CrossTerms],
                };
                if file.missing.is_empty() {
                    let checks: Vec<_> = certs
                        .iter()
                        .map(|c| {
                            gains::check(&file.gains, *c, file.alpha0_min, file.estimates.as_ref())
                        })
                        .collect();
                    serde_json::to_string(&checks)
                } else {
                    let regions: Vec<Region> = certs
                        .iter()
                        .map(|&c| {
                            let alpha0_max =
                                gains::region_alpha0_max(&file.gains, c, file.tau_floor);
                            let mut alphas = vec![0.0];
                            if let Some(m) = file.alpha0_min
                                && m < alpha0_max
                            {
                                alphas.push(m);
                            }
                            if alpha0_max > 0.0 {
                                alphas.push(alpha0_max);
                            }
                            Region {
                                certificate: c,
                                missing: file.missing.clone(),
                                alpha0_max,
                                rows: alphas
                                    .iter()
                                    .map(|&a| gains::region(&file.gains.k, &file.gains.gamma, c, a))
                                    .collect(),
                            }
                        })
                        .collect();
                    serde_json::to_string(&regions)
                }
            }
        };
        text.map_err(|e| e.to_string())
    })?
    .map_err(error)?;
    let loads = py.import("json")?.getattr("loads")?;
    Ok(loads.call1((json,))?.unbind())
}

/// The trim of the winged cone at airspeed `V` (ft/s), altitude `h` (ft) and flight-path
/// angle `gamma` (rad): `{"x": state, "u": input, "residual": ..., "iterations": ...}`; an
/// error names what a trim outside the envelope or the actuator limits violates.
#[pyfunction]
#[pyo3(signature = (V, h, gamma = 0.0))]
#[allow(non_snake_case)]
fn trim<'py>(py: Python<'py>, V: f64, h: f64, gamma: f64) -> PyResult<Bound<'py, PyDict>> {
    use dynsurf_runtime::NU;
    let params = dynsurf_generated::winged_cone::Params::default();
    let t = dynsurf_runtime::trim::<WingedCone, WINGED_CONE_NX>(
        &[("V", V), ("h", h), ("gamma", gamma)],
        &params,
    )
    .map_err(error)?;
    let envelope = std::array::from_fn(|i| [WingedCone::X_MIN[i], WingedCone::X_MAX[i]]);
    dynsurf_runtime::check_limits::<WingedCone, WINGED_CONE_NX>(&t, &envelope).map_err(error)?;
    let d = PyDict::new(py);
    d.set_item("x", array(py, t.x.to_vec(), &[WINGED_CONE_NX], None)?)?;
    d.set_item("u", array(py, t.u.to_vec(), &[NU], None)?)?;
    d.set_item("residual", t.residual)?;
    d.set_item("iterations", t.iterations)?;
    Ok(d)
}

/// The module `dynsurf`.
#[pymodule]
#[pyo3(name = "dynsurf")]
fn dynsurf_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(generate_header, m)?)?;
    m.add_function(wrap_pyfunction!(verify, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(trim, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(gains, m)?)?;
    m.add_class::<Model>()?;
    m.add("DynsurfError", m.py().get_type::<DynsurfError>())?;
    Ok(())
}
