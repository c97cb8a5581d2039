//! Every model of the test corpus (`tests/models/*.rs`, the built-in models of
//! `generated/models/` and the examples of `docs/model-language.md`) generates, and the emitted code compiles: the Rust with `rustc` as a
//! library (edition 2024, warnings denied), also inside a `no_std` crate with its math
//! through `libm`, and the C with the strict C99 flags, in double and single precision.

use dynsurf_codegen::{CFloat, COptions};
use dynsurf_tests::{ROOT, STRICT, fresh_dir, write};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The model files of the corpus, sorted.
fn corpus() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["tests/models", "generated/models"] {
        let dir = Path::new(ROOT).join(dir);
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) => panic!("cannot list {}: {e}", dir.display()),
        };
        files.extend(
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "rs")),
        );
    }
    files.sort();
    // The examples of the language's page, each as a file of its own.
    let page = Path::new(ROOT).join("docs/model-language.md");
    let text = match std::fs::read_to_string(&page) {
        Ok(t) => t,
        Err(e) => panic!("cannot read {}: {e}", page.display()),
    };
    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "corpus-docs");
    for (k, block) in text.split("```rust\n").skip(1).enumerate() {
        let Some(end) = block.find("```") else {
            panic!("an unterminated example in {}", page.display());
        };
        files.push(write(&dir, &format!("example_{k}.rs"), &block[..end]));
    }
    files
}

/// Runs a compiler; panics with its messages and the model when it fails.
fn compile(model: &Path, program: &str, args: &[&str]) {
    let output = Command::new(program).args(args).output();
    match output {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "{program} {} failed on the code of {}:\n{}",
            args.join(" "),
            model.display(),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("cannot run `{program}`: {e}"),
    }
}

/// A stand-in for the `libm` crate with the signatures of every function the emitted
/// `mod math` may call: the `no_std` build is type-checked only, never run.
const LIBM_STUB: &str = "#![no_std]
pub fn sqrt(x: f64) -> f64 { x }
pub fn exp(x: f64) -> f64 { x }
pub fn log(x: f64) -> f64 { x }
pub fn sin(x: f64) -> f64 { x }
pub fn cos(x: f64) -> f64 { x }
pub fn tan(x: f64) -> f64 { x }
pub fn tanh(x: f64) -> f64 { x }
pub fn fabs(x: f64) -> f64 { x }
pub fn sincos(x: f64) -> (f64, f64) { (x, x) }
pub fn pow(x: f64, y: f64) -> f64 { x + y }
pub fn atan2(x: f64, y: f64) -> f64 { x + y }
pub fn fmin(x: f64, y: f64) -> f64 { x + y }
pub fn fmax(x: f64, y: f64) -> f64 { x + y }
pub fn asin(x: f64) -> f64 { x }
pub fn acos(x: f64) -> f64 { x }
pub fn atan(x: f64) -> f64 { x }
pub fn sinh(x: f64) -> f64 { x }
pub fn cosh(x: f64) -> f64 { x }
pub fn cbrt(x: f64) -> f64 { x }
pub fn hypot(x: f64, y: f64) -> f64 { x + y }
";

fn rustc() -> String {
    std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into())
}

fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

#[test]
fn every_model_of_the_corpus_generates_code_that_compiles() {
    let models = corpus();
    assert!(models.len() >= 9, "the corpus: {models:?}");
    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "corpus");
    let stub = write(&dir, "libm.rs", LIBM_STUB);
    let libm = dir.join("liblibm.rlib");
    compile(
        &stub,
        &rustc(),
        &[
            "--crate-type",
            "rlib",
            "--crate-name",
            "libm",
            "--edition",
            "2024",
            "-o",
            &libm.display().to_string(),
            &stub.display().to_string(),
        ],
    );
    for model in &models {
        let rust = match dynsurf_codegen::generate_file(model) {
            Ok(g) => g,
            Err(e) => panic!("{e}"),
        };
        let name = rust.model.name.clone();
        let file = write(&dir, &format!("{name}.rs"), &rust.code);
        let out = dir.join(format!("lib{name}.rmeta"));
        let lib = |extra: &[&str], source: &Path, out: &Path| {
            let mut args = vec![
                "--crate-type",
                "lib",
                "--edition",
                "2024",
                "--emit=metadata",
                "-D",
                "warnings",
                "--crate-name",
                &name,
            ];
            args.extend_from_slice(extra);
            let (out, source) = (out.display().to_string(), source.display().to_string());
            args.extend_from_slice(&["-o", &out, &source]);
            compile(model, &rustc(), &args);
        };
        lib(&[], &file, &out);
        // no_std, the math through `libm`.
        let wrapper = write(
            &dir,
            &format!("{name}_nostd.rs"),
            &format!(
                "#![no_std]\n#[allow(dead_code)]\npub mod m {{\n    include!(\"{name}.rs\");\n}}\n"
            ),
        );
        let extern_libm = format!("libm={}", libm.display());
        lib(
            &["--cfg", "feature=\"libm\"", "--extern", &extern_libm],
            &wrapper,
            &dir.join(format!("lib{name}_nostd.rmeta")),
        );
        for (float, extra) in [
            (CFloat::F64, &[][..]),
            (
                CFloat::F32,
                &["-Wdouble-promotion", "-Wfloat-conversion"][..],
            ),
        ] {
            let options = COptions {
                float,
                ..COptions::default()
            };
            let c = match dynsurf_codegen::generate_c_file(model, &options) {
                Ok(g) => g,
                Err(e) => panic!("{e}"),
            };
            write(&dir, &c.header_name, &c.header);
            let source = write(&dir, &format!("{name}.c"), &c.source);
            let object = dir.join(format!("{name}_{float:?}.o"));
            let mut args: Vec<&str> = STRICT.to_vec();
            args.extend_from_slice(extra);
            let (object, source) = (object.display().to_string(), source.display().to_string());
            args.extend_from_slice(&["-c", "-o", &object, &source]);
            compile(model, &cc(), &args);
        }
    }
}
