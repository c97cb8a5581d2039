//! A user's model file, evaluated through the code the generator emits for it: the C pair of
//! `dynsurf generate --lang c`, compiled with the system C compiler (`$CC`, else `cc`) into
//! a small harness that reads requests on its standard input and answers on its standard
//! output, every number as its 8 bytes (so nothing is lost in printing). The verifier then
//! checks the emitted code itself, not the generator's graph.
//!
//! The harness and the files it is built from live in a folder of the system's temporary
//! directory that this process creates and removes.

use anyhow::{Context, Result, bail};
use dynsurf_codegen::{COptions, GeneratedC};
use dynsurf_verify::{BlockShape, FunctionUnderTest, Model, SparseUnderTest};
use std::fmt::Write as _;
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex};

/// True when `name` should be read as a model file rather than a built-in model's name.
pub fn is_path(name: &str) -> bool {
    name.ends_with(".rs") || name.contains('/') || Path::new(name).is_file()
}

/// The running harness of one model file.
struct Harness {
    child: Child,
    input: ChildStdin,
    output: BufReader<ChildStdout>,
    /// The folder it was built in, removed with it.
    dir: PathBuf,
}

impl Drop for Harness {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Harness {
    /// Evaluates function `k` (of `len` outputs) at `x, u, p` into `out`; NaN when the
    /// harness is gone.
    fn call(&mut self, k: u32, xup: [&[f64]; 3], len: usize, out: &mut [f64]) {
        let mut request = Vec::with_capacity(4 + 8 * xup.iter().map(|s| s.len()).sum::<usize>());
        request.extend_from_slice(&k.to_le_bytes());
        for v in xup.iter().flat_map(|s| s.iter()) {
            request.extend_from_slice(&v.to_le_bytes());
        }
        let mut answer = vec![0u8; 8 * len];
        let ok = self.input.write_all(&request).is_ok()
            && self.input.flush().is_ok()
            && self.output.read_exact(&mut answer).is_ok();
        for (i, slot) in out.iter_mut().enumerate().take(len) {
            *slot = if ok {
                let mut b = [0u8; 8];
                b.copy_from_slice(&answer[8 * i..8 * i + 8]);
                f64::from_le_bytes(b)
            } else {
                f64::NAN
            };
        }
    }
}

/// The C source of the harness for `c`, whose header is `model.h`.
fn harness_source(c: &GeneratedC) -> String {
    let m = &c.model;
    let (nx, nu, np) = (m.states.len(), m.inputs.len(), m.params.len());
    let name = &m.name;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* Harness of dynsurf for `{name}`: requests on stdin, answers on stdout, little-endian. */\n\
         #include <stdint.h>\n#include <stdio.h>\n#include \"model.h\"\n\n\
         int main(void) {{\n    \
         double x[{}], u[{}], pv[{}], out[{}];\n    \
         uint32_t k;\n    \
         {name}_params p;\n    \
         while (fread(&k, 4, 1, stdin) == 1) {{\n        \
         size_t n = 0;\n        \
         if (fread(x, 8, {nx}, stdin) != {nx} || fread(u, 8, {nu}, stdin) != {nu} \
         || fread(pv, 8, {np}, stdin) != {np}) return 1;",
        nx.max(1),
        nu.max(1),
        np.max(1),
        c.functions
            .iter()
            .map(|f| f
                .blocks
                .iter()
                .map(|b| b.shape.iter().product::<usize>())
                .sum::<usize>())
            .max()
            .unwrap_or(1)
            .max(1)
    );
    for (i, param) in m.params.iter().enumerate() {
        let _ = writeln!(s, "        p.{} = pv[{i}];", param.name);
    }
    s.push_str("        switch (k) {\n");
    for (k, f) in c.functions.iter().enumerate() {
        let mut args = vec!["x".to_string()];
        if f.uses_input {
            args.push("u".into());
        }
        args.push("&p".into());
        let mut at = 0;
        for b in &f.blocks {
            args.push(format!("out + {at}"));
            at += b.shape.iter().product::<usize>();
        }
        let _ = writeln!(
            s,
            "        case {k}: {name}_{}({}); n = {at}; break;",
            f.name,
            args.join(", ")
        );
    }
    // The sparse form of function `k` is request `SPARSE + k`, its pattern `PATTERN + k`
    // (the four tables, each entry as a double, written here).
    for (k, f) in c.functions.iter().enumerate() {
        let Some(sp) = &f.sparsity else { continue };
        let mut args = vec!["x".to_string()];
        if f.uses_input {
            args.push("u".into());
        }
        args.push("&p".into());
        args.push("out".into());
        let upper = format!("{name}_{}", f.name).to_uppercase();
        let _ = writeln!(
            s,
            "        case {}: {name}_{}({}); n = {}; break;",
            SPARSE + k as u32,
            dynsurf_codegen::sparse::sparse_name(&f.name),
            args.join(", "),
            sp.nnz()
        );
        let _ = writeln!(s, "        case {}: {{", PATTERN + k as u32);
        let _ = writeln!(s, "            int i;");
        for (table, len) in [
            ("COLPTR", sp.cols + 1),
            ("ROWIND", sp.nnz()),
            ("ROWS", sp.nnz()),
            ("COLS", sp.nnz()),
        ] {
            if len == 0 {
                continue;
            }
            let _ = writeln!(
                s,
                "            for (i = 0; i < {len}; ++i) {{ double v = (double){upper}_{table}[i]; \
                 if (fwrite(&v, 8, 1, stdout) != 1) return 3; }}"
            );
        }
        let _ = writeln!(s, "            break;\n        }}");
    }
    s.push_str(
        "        default: return 2;\n        }\n        \
         if (fwrite(out, 8, n, stdout) != n || fflush(stdout) != 0) return 3;\n    }\n    \
         return 0;\n}\n",
    );
    s
}

/// The request of the sparse form of function `k` is `SPARSE + k`.
const SPARSE: u32 = 1 << 20;
/// The request of the pattern tables of function `k` is `PATTERN + k`.
const PATTERN: u32 = 2 << 20;

/// Counts the harness folders of this process, so two never share a name.
static BUILT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Generates the C for the model file at `path`, compiles it with its harness, and returns
/// the model with every function evaluated by the compiled code.
pub fn compiled_model(path: &Path) -> Result<Model> {
    let source = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the model file {}", path.display()))?;
    let shown = path.display().to_string();
    let options = COptions {
        header_name: Some("model.h".into()),
        ..COptions::default()
    };
    let c = dynsurf_codegen::generate_c_str(&source, &shown, &options)?;
    let n = BUILT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("dynsurf-model-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the build folder {}", dir.display()))?;
    let built = build(&dir, &c);
    let harness = match built {
        Ok(h) => h,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&dir);
            return Err(e);
        }
    };
    let harness = Arc::new(Mutex::new(harness));
    let functions = c
        .functions
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let len: usize = f
                .blocks
                .iter()
                .map(|b| b.shape.iter().product::<usize>())
                .sum();
            let sparse = f.sparsity.as_ref().map(|sp| {
                // The pattern as the compiled C states it.
                let (nnz, cols) = (sp.nnz(), sp.cols);
                let mut tables = vec![0.0; cols + 1 + 3 * nnz];
                let (x, u, p) = (
                    vec![0.0; c.model.states.len()],
                    vec![0.0; c.model.inputs.len()],
                    vec![0.0; c.model.params.len()],
                );
                if let Ok(mut h) = harness.lock() {
                    h.call(PATTERN + k as u32, [&x, &u, &p], tables.len(), &mut tables);
                }
                let ints = |a: usize, n: usize| -> Vec<usize> {
                    tables[a..a + n]
                        .iter()
                        .map(|&v| if v >= 0.0 { v as usize } else { usize::MAX })
                        .collect()
                };
                let harness = Arc::clone(&harness);
                let request = SPARSE + k as u32;
                SparseUnderTest {
                    name: dynsurf_codegen::sparse::sparse_name(&f.name),
                    rows: sp.rows,
                    cols,
                    upper_triangle: sp.triangle == dynsurf_codegen::sparse::Triangle::Upper,
                    colptr: ints(0, cols + 1),
                    rowind: ints(cols + 1, nnz),
                    row: ints(cols + 1 + nnz, nnz),
                    col: ints(cols + 1 + 2 * nnz, nnz),
                    eval: Arc::new(move |x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]| {
                        match harness.lock() {
                            Ok(mut h) => h.call(request, [x, u, p], nnz, out),
                            Err(_) => out.iter_mut().for_each(|v| *v = f64::NAN),
                        }
                    }),
                }
            });
            let harness = Arc::clone(&harness);
            let k = k as u32;
            FunctionUnderTest {
                sparse,
                name: f.name.clone(),
                blocks: f.blocks.iter().map(BlockShape::from).collect(),
                eval: Arc::new(
                    move |x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]| match harness.lock() {
                        Ok(mut h) => h.call(k, [x, u, p], len, out),
                        Err(_) => out.iter_mut().for_each(|v| *v = f64::NAN),
                    },
                ),
            }
        })
        .collect();
    Ok(Model::new(&source, &shown, functions)?)
}

/// Writes the C pair and the harness into `dir`, compiles and starts it.
fn build(dir: &Path, c: &GeneratedC) -> Result<Harness> {
    for (name, text) in [
        ("model.h", &c.header),
        ("model.c", &c.source),
        ("harness.c", &harness_source(c)),
    ] {
        std::fs::write(dir.join(name), text)
            .with_context(|| format!("cannot write {}", dir.join(name).display()))?;
    }
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let exe = dir.join("harness");
    let compiled = Command::new(&cc)
        .args(["-O2", "-std=c99", "-o"])
        .arg(&exe)
        .arg(dir.join("harness.c"))
        .arg(dir.join("model.c"))
        .arg("-lm")
        .output()
        .with_context(|| {
            format!(
                "cannot run the C compiler `{cc}` (a model file is checked through the C the \
                 generator emits for it; set CC to a C99 compiler)"
            )
        })?;
    if !compiled.status.success() {
        bail!(
            "the C emitted for the model does not compile with `{cc}` (a bug of the generator; \
             please report it):\n{}",
            String::from_utf8_lossy(&compiled.stderr)
        );
    }
    let mut child = Command::new(&exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    let (Some(input), Some(output)) = (child.stdin.take(), child.stdout.take()) else {
        let _ = child.kill();
        bail!("cannot talk to {}", exe.display());
    };
    Ok(Harness {
        child,
        input,
        output: BufReader::new(output),
        dir: dir.to_path_buf(),
    })
}
