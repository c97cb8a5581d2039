//! FMI 2.0 Model Exchange FMUs of a model (`dynsurf export-fmu`).
//!
//! An FMU is a zip archive: `modelDescription.xml` (the variables with their units, the
//! structure), the C source (`sources/`: the C the generator emits for the model, the
//! hand-written FMI wrapper `fmu.c`, the glue `fmu_model.h` between them, and the FMI 2.0
//! standard headers) and a shared library for this platform (`binaries/linux64/NAME.so`)
//! compiled from that source with the system C compiler (`$CC`, else `cc`).
//!
//! What the FMU computes is generated for it, whatever functions the model file asks for:
//! the vector field, the outputs `y = h(x, u)` and, when the dense Jacobians fit the
//! FMU's limit ([`MAX_JACOBIAN_ENTRIES`]), `d der(x) / d [x, u]` and `d y / d [x, u]` behind
//! `fmi2GetDirectionalDerivative` (and the structural zeros of the same Jacobians give the
//! dependencies of `ModelStructure`).
//!
//! The archive is deterministic: the same model gives the same bytes (entries in a fixed
//! order, every timestamp 1980-01-01 00:00, fixed permissions; the library is compiled in a
//! folder of its own from relative paths, so no path of this machine enters it).

mod archive;
mod description;
mod glue;

use dynsurf_codegen::{
    COptions, FunctionKind, FunctionSpec, GeneratedC, ModelSpec, Node, Pos, Var,
};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The FMI 2.0 wrapper, the same for every model.
const WRAPPER: &str = include_str!("fmu.c");

/// The FMI 2.0 standard headers (Modelica Association, 2-Clause BSD License, the licence
/// text in each file), unchanged.
const FMI2_HEADERS: [(&str, &str); 3] = [
    ("fmi2Functions.h", include_str!("fmi2/fmi2Functions.h")),
    (
        "fmi2FunctionTypes.h",
        include_str!("fmi2/fmi2FunctionTypes.h"),
    ),
    (
        "fmi2TypesPlatform.h",
        include_str!("fmi2/fmi2TypesPlatform.h"),
    ),
];

/// The names of the functions generated for the FMU (C functions `<model>_<name>`).
const DERIVATIVES: &str = "fmu_derivatives";
const OUTPUTS: &str = "fmu_outputs";
const JACOBIAN: &str = "fmu_jacobian";
const OUTPUT_JACOBIAN: &str = "fmu_output_jacobian";

/// The most entries of a dense Jacobian the FMU carries (a 500 x 500 Jacobian): its C is
/// compiled when the FMU is exported, and a bigger one makes that slow; past it the FMU has
/// no directional derivatives.
pub const MAX_JACOBIAN_ENTRIES: usize = 250_000;

/// What can go wrong exporting an FMU.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The model file is not a valid model.
    #[error(transparent)]
    Model(#[from] dynsurf_codegen::Error),
    /// The model has something FMI 2.0 cannot express, or the FMU's name is not usable.
    #[error("{0}")]
    Refused(String),
    /// The C compiler cannot be started.
    #[error(
        "cannot run the C compiler `{cc}`: {cause} (an FMU holds a binary compiled from its C \
         source; set CC to a C99 compiler)"
    )]
    NoCompiler {
        /// The compiler's command.
        cc: String,
        /// Why it did not start.
        cause: std::io::Error,
    },
    /// The C of the FMU does not compile.
    #[error(
        "the C of the FMU does not compile with `{cc}` (a bug of dynsurf; please report it):\n{stderr}"
    )]
    Compile {
        /// The compiler's command.
        cc: String,
        /// What it said.
        stderr: String,
    },
    /// The build folder cannot be used.
    #[error("cannot build the FMU in {}: {cause}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        cause: std::io::Error,
    },
    /// The archive cannot be made.
    #[error("cannot make the FMU archive: {0}")]
    Archive(String),
}

impl FmuError {
    /// True when the model or the request is at fault (exit code 2), false when the machine
    /// or dynsurf is (exit code 3).
    pub fn is_bad_input(&self) -> bool {
        match self {
            FmuError::Model(e) => e.is_bad_input(),
            FmuError::Refused(_) => true,
            _ => false,
        }
    }
}

/// An exported FMU.
#[derive(Debug)]
pub struct Fmu {
    /// The archive.
    pub bytes: Vec<u8>,
    /// The model's name.
    pub model: String,
    /// The model identifier (the binary's name, `binaries/<platform>/<identifier>.so`).
    pub identifier: String,
    /// States, inputs, outputs and parameters.
    pub counts: [usize; 4],
    /// Whether `fmi2GetDirectionalDerivative` is provided (the dense Jacobians fit the
    /// limit [`MAX_JACOBIAN_ENTRIES`]).
    pub directional_derivatives: bool,
}

/// Where the binary of this platform goes in an FMU, and its file extension.
fn platform() -> Result<(&'static str, &'static str), FmuError> {
    match (std::env::consts::OS, cfg!(target_pointer_width = "64")) {
        ("linux", true) => Ok(("linux64", "so")),
        ("linux", false) => Ok(("linux32", "so")),
        ("macos", true) => Ok(("darwin64", "dylib")),
        (os, _) => Err(FmuError::Refused(format!(
            "export-fmu builds the FMU's binary for Linux and macOS, not for {os}"
        ))),
    }
}

/// Checks that `identifier` can be an FMU's model identifier: FMI 2.0 names the binary and
/// (for source FMUs) the function prefix after it, so it must be a C identifier.
pub fn check_identifier(identifier: &str) -> Result<(), FmuError> {
    let mut chars = identifier.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(FmuError::Refused(format!(
            "the FMU's name `{identifier}` is not a C identifier (letters, digits and _, not \
             starting with a digit): FMI 2.0 names the binary and its functions after it"
        )))
    }
}

/// Refuses what FMI 2.0 cannot express: every variable of an FMU has a name of its own, so
/// an output may share its name only with the state it is (then the state is the output).
fn check_names(spec: &ModelSpec) -> Result<(), FmuError> {
    for o in &spec.outputs {
        let clash = |kind: &str| {
            FmuError::Refused(format!(
                "output `{}` has the name of {kind} `{}` but another value: the variables of an \
                 FMU have names of their own, so rename the output in the model file",
                o.name, o.name
            ))
        };
        if let Some(i) = spec.states.iter().position(|s| s.name == o.name) {
            if !matches!(spec.graph.node(o.node), Node::Var(Var::State(j)) if j == i) {
                return Err(clash("the state"));
            }
        } else if spec.inputs.iter().any(|s| s.name == o.name) {
            return Err(clash("the input"));
        } else if spec.params.iter().any(|s| s.name == o.name) {
            return Err(clash("the parameter"));
        }
    }
    Ok(())
}

/// Whether output `k` is one of the states under its own name (then it is that state's
/// variable, with causality "output").
pub(crate) fn output_state(spec: &ModelSpec, k: usize) -> Option<usize> {
    let o = &spec.outputs[k];
    spec.states.iter().position(|s| s.name == o.name)
}

/// The functions the FMU calls, over the model's own nodes.
fn fmu_functions(spec: &ModelSpec) -> (Vec<FunctionSpec>, bool) {
    let at = Pos { line: 1, column: 1 };
    let function = |name: &str, kind| FunctionSpec {
        name: name.into(),
        doc: String::new(),
        kind,
        span: at,
    };
    let wrt: Vec<Var> = (0..spec.states.len())
        .map(Var::State)
        .chain((0..spec.inputs.len()).map(Var::Input))
        .collect();
    let mut functions = vec![function(DERIVATIVES, FunctionKind::VectorField)];
    if !spec.outputs.is_empty() {
        functions.push(function(OUTPUTS, FunctionKind::Outputs));
    }
    let max = MAX_JACOBIAN_ENTRIES;
    let fits = |rows: usize| rows.saturating_mul(wrt.len()) <= max;
    let jacobians = fits(spec.states.len()) && fits(spec.outputs.len());
    if jacobians {
        functions.push(function(
            JACOBIAN,
            FunctionKind::Jacobian {
                of_names: spec
                    .states
                    .iter()
                    .map(|s| format!("der({})", s.name))
                    .collect(),
                of: spec.field.clone(),
                wrt: wrt.clone(),
            },
        ));
        if !spec.outputs.is_empty() {
            functions.push(function(
                OUTPUT_JACOBIAN,
                FunctionKind::Jacobian {
                    of_names: spec.outputs.iter().map(|o| o.name.clone()).collect(),
                    of: spec.outputs.iter().map(|o| o.node).collect(),
                    wrt,
                },
            ));
        }
    }
    (functions, jacobians)
}

/// A folder of the system's temporary directory, removed when dropped.
struct BuildDir(PathBuf);

impl Drop for BuildDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Counts the build folders of this process, so two never share a name.
static BUILT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Writes the sources into a build folder and compiles the shared library.
fn compile(sources: &[(String, String)], library: &str) -> Result<Vec<u8>, FmuError> {
    let n = BUILT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir =
        BuildDir(std::env::temp_dir().join(format!("dynsurf-fmu-{}-{n}", std::process::id())));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |cause| FmuError::Io { path, cause }
    };
    let _ = std::fs::remove_dir_all(&dir.0);
    std::fs::create_dir_all(&dir.0).map_err(io(&dir.0))?;
    for (name, text) in sources {
        let path = dir.0.join(name);
        std::fs::write(&path, text).map_err(io(&path))?;
    }
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    // Relative paths from inside the folder: no path of this machine enters the binary.
    let compiled = Command::new(&cc)
        .current_dir(&dir.0)
        .args([
            "-shared",
            "-fPIC",
            "-O2",
            "-std=c99",
            "-fvisibility=hidden",
            "-o",
        ])
        .arg(library)
        .args(["model.c", "fmu.c", "-lm"])
        .output()
        .map_err(|cause| FmuError::NoCompiler {
            cc: cc.clone(),
            cause,
        })?;
    if !compiled.status.success() {
        return Err(FmuError::Compile {
            cc,
            stderr: String::from_utf8_lossy(&compiled.stderr).into_owned(),
        });
    }
    let path = dir.0.join(library);
    std::fs::read(&path).map_err(io(&path))
}

/// Builds the FMU of the model in `source` (`path` names it in messages) under the model
/// identifier `identifier`.
pub fn export(source: &str, path: &str, identifier: &str) -> Result<Fmu, FmuError> {
    check_identifier(identifier)?;
    let (platform, extension) = platform()?;
    let mut spec = dynsurf_codegen::parse_str(source, path)?;
    check_names(&spec)?;
    let (functions, jacobians) = fmu_functions(&spec);
    spec.functions = functions;
    let options = COptions {
        header_name: Some("model.h".into()),
        ..COptions::default()
    };
    let c: GeneratedC = dynsurf_codegen::generate_c_spec(spec, path, &options)?;
    let layout = description::Layout::new(&c.model);
    let guid = glue::guid(&c);
    let glue = glue::header(&c, &layout, &guid, jacobians);
    let xml = description::model_description(&c, &layout, identifier, &guid, jacobians);
    let mut sources = vec![
        ("model.c".to_string(), c.source.clone()),
        ("model.h".to_string(), c.header.clone()),
        ("fmu_model.h".to_string(), glue),
        ("fmu.c".to_string(), WRAPPER.to_string()),
    ];
    sources.extend(
        FMI2_HEADERS
            .iter()
            .map(|(n, t)| (n.to_string(), t.to_string())),
    );
    let library = format!("{identifier}.{extension}");
    let binary = compile(&sources, &library)?;
    let mut entries = vec![archive::Entry::text("modelDescription.xml", xml)];
    entries.push(archive::Entry::binary(
        format!("binaries/{platform}/{library}"),
        binary,
    ));
    entries.extend(
        sources
            .into_iter()
            .map(|(name, text)| archive::Entry::text(format!("sources/{name}"), text)),
    );
    let bytes = archive::zip(entries)?;
    let m = &c.model;
    Ok(Fmu {
        bytes,
        model: m.name.clone(),
        identifier: identifier.to_string(),
        counts: [
            m.states.len(),
            m.inputs.len(),
            m.outputs.len(),
            m.params.len(),
        ],
        directional_derivatives: jacobians,
    })
}
