//! End-to-end tests across the dynsurf crates live in `tests/`; this library holds what
//! several of them share: generating the C code of the built-in model and driving the
//! system C compiler.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The built-in model file.
pub const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../generated/models/winged_cone.rs"
);

/// The repository root.
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// Warnings are errors: the generated C must compile cleanly in strict C99.
pub const STRICT: [&str; 6] = [
    "-std=c99",
    "-pedantic",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-O2",
];

/// A fresh, empty directory `name` under `base`.
pub fn fresh_dir(base: &str, name: &str) -> PathBuf {
    let dir = Path::new(base).join(name);
    // A leftover of an earlier run is replaced; a failure shows at the first write below.
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        panic!("cannot create {}: {e}", dir.display());
    }
    dir
}

/// Writes `text` to `dir/name`, panicking with the path on failure.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    if let Err(e) = std::fs::write(&path, text) {
        panic!("cannot write {}: {e}", path.display());
    }
    path
}

/// Generates the C code of the built-in model into `dir` as `winged_cone.h` and
/// `winged_cone.c`.
pub fn generate_c(dir: &Path, options: &dynsurf_codegen::COptions) -> dynsurf_codegen::GeneratedC {
    let generated = match dynsurf_codegen::generate_c_file(MODEL, options) {
        Ok(g) => g,
        Err(e) => panic!("generating C: {e}"),
    };
    write(dir, &generated.header_name, &generated.header);
    write(dir, "winged_cone.c", &generated.source);
    generated
}

/// Compiles C sources into the executable `out` with `cc`, the given flags and `-lm`;
/// panics with the compiler's messages when it fails.
pub fn cc(out: &Path, sources: &[&Path], flags: &[&str]) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let output = Command::new(&cc)
        .args(flags)
        .arg("-o")
        .arg(out)
        .args(sources)
        .arg("-lm")
        .output();
    match output {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "{cc} {} failed:\n{}",
            flags.join(" "),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("cannot run the C compiler `{cc}`: {e}"),
    }
}

/// Runs a program with `input` on its standard input; returns its standard output, panicking
/// when it fails.
pub fn run(program: &Path, input: &str) -> String {
    let child = Command::new(program)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => panic!("cannot run {}: {e}", program.display()),
    };
    if let Some(mut stdin) = child.stdin.take()
        && let Err(e) = stdin.write_all(input.as_bytes())
    {
        panic!("cannot feed {}: {e}", program.display());
    }
    match child.wait_with_output() {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => panic!(
            "{} failed ({}):\n{}",
            program.display(),
            o.status,
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("waiting for {}: {e}", program.display()),
    }
}

/// Parses whitespace-separated floats.
pub fn floats(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|w| match w.parse() {
            Ok(v) => v,
            Err(e) => panic!("`{w}` is not a number: {e}"),
        })
        .collect()
}
