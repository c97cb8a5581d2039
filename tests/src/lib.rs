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

/// Compiles the Rust program `main` (edition 2021) into the executable `out` with `rustc`
/// (`$RUSTC`, else `rustc`) and the given flags; panics with the compiler's messages when it
/// fails.
pub fn rustc(out: &Path, main: &Path, flags: &[&str]) {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let output = Command::new(&rustc)
        .args(["--edition", "2021"])
        .args(flags)
        .arg("-o")
        .arg(out)
        .arg(main)
        .output();
    match output {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "{rustc} {} failed:\n{}",
            flags.join(" "),
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("cannot run {rustc}: {e}"),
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

/// The model file of the chain of `n` pendulums (`n >= 2`) of the scaling study: neighbours
/// coupled by sine springs and a velocity-product term, every link pulled by a spring on the
/// tip position and by a tip force, a base torque, cubic damping; `dynamics`, `jac` (in
/// `[x, u]`, `2n x (2n + 2)`) and `hess` (of an energy, in `x`). Byte for byte the text the
/// study's `chain.py N` prints (compared at N = 4 and 64), written here so that no
/// generated model is committed.
pub fn chain_model(n: usize) -> String {
    let mut out = vec![
        "model! {".to_string(),
        format!("    //! Chain of {n} pendulums: sine springs, tip spring and tip force."),
        format!("    name = chain{n};"),
    ];
    for i in 1..=n {
        out.push(format!("    /// Angle {i}"));
        out.push(format!("    state th{i}: \"rad\" = 0.0 in -1.0..1.0;"));
    }
    for i in 1..=n {
        out.push(format!("    /// Rate {i}"));
        out.push(format!("    state w{i}: \"rad/s\" = 0.0 in -1.0..1.0;"));
    }
    out.push("    /// Base torque".into());
    out.push("    input tau: \"N m\" = 0.0 in -1.0..1.0;".into());
    out.push("    /// Tip force".into());
    out.push("    input fx: \"N\" = 0.0 in -1.0..1.0;".into());
    for (k, v) in [
        ("g", "9.81"),
        ("k", "2.0"),
        ("c", "0.1"),
        ("kt", "0.5"),
        ("a", "0.2"),
    ] {
        out.push(format!("    /// {k}"));
        out.push(format!("    param {k}: \"1\" = {v};"));
    }
    let sum = |terms: Vec<String>| terms.join(" + ");
    out.push(format!(
        "    let tip_x = {};",
        sum((1..=n).map(|i| format!("th{i}.sin()")).collect())
    ));
    for i in 2..=n {
        out.push(format!("    let s{i} = (th{i} - th{}).sin();", i - 1));
        out.push(format!("    let c{i} = (th{i} - th{}).cos();", i - 1));
    }
    for i in 1..=n {
        out.push(format!("    der th{i} = w{i};"));
    }
    for i in 1..=n {
        let mut e = format!("-g * th{i}.sin()");
        if i >= 2 {
            e += &format!(" - k * s{i}");
        }
        if i < n {
            e += &format!(" + k * s{}", i + 1);
        }
        e += &format!(" - c * w{i} * (1.0 + w{i}.powi(2)) + (fx - kt * tip_x) * th{i}.cos()");
        if i >= 2 {
            e += &format!(" - a * w{} * w{i} * c{i}", i - 1);
        }
        if i == 1 {
            e += " + tau";
        }
        out.push(format!("    der w{i} = {e};"));
    }
    let kin = sum((1..=n).map(|i| format!("w{i}.powi(2)")).collect());
    let pot = (1..=n)
        .map(|i| match i {
            1 => "1.0 - th1.cos()".to_string(),
            _ => format!("(1.0 - th{i}.cos())"),
        })
        .collect::<Vec<_>>()
        .join(" + ");
    let spr = (2..=n)
        .map(|i| match i {
            2 => "1.0 - c2".to_string(),
            _ => format!("(1.0 - c{i})"),
        })
        .collect::<Vec<_>>()
        .join(" + ");
    let cross = sum((2..=n)
        .map(|i| format!("w{i} * w{} * c{i}", i - 1))
        .collect());
    out.push(format!(
        "    let energy = 0.5 * ({kin}) + g * ({pot}) + 0.5 * kt * tip_x.powi(2) + k * ({spr}) + a * ({cross});"
    ));
    for line in [
        "    /// Vector field",
        "    fn dynamics = vector_field();",
        "    /// Jacobian in [x, u]",
        "    fn jac = jacobian(vector_field, [x, u]);",
        "    /// Hessian of the energy",
        "    fn hess = hessian(energy, [x]);",
        "}",
    ] {
        out.push(line.into());
    }
    out.join("\n") + "\n"
}

/// The median of timings (the upper one of an even count), as the benches quote them.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Source text for the benches' harness programs: `unit_stream()`, a fixed linear
/// congruential stream of numbers in `0..1`, so every variant of a bench sees the same points.
pub const UNIT_STREAM: &str = r#"
fn unit_stream() -> impl FnMut() -> f64 {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
"#;

#[cfg(test)]
mod tests {
    /// The chain generates, with the structural nonzeros the study counts at N = 4.
    #[test]
    fn the_chain_model_parses_and_has_the_study_s_pattern() {
        let g = dynsurf_codegen::generate_str(&super::chain_model(4), "chain4.rs");
        let g = g.unwrap_or_else(|e| panic!("{e}"));
        let nnz: Vec<usize> = g
            .functions
            .iter()
            .filter_map(|f| f.sparsity.as_ref().map(|s| s.nnz()))
            .collect();
        assert_eq!(nnz, [32, 27]);
    }
}
