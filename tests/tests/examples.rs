//! The embedding examples of `examples/` build and run, and print what the library computes.

use dynsurf_codegen::COptions;
use dynsurf_generated::winged_cone::{self as wc, Params};
use dynsurf_tests::{ROOT, STRICT, cc, fresh_dir, generate_c, run};
use std::path::Path;

/// `examples/rust/main.rs`, built as the binary `dynsurf-example-rust`, prints f and G at
/// trim exactly as the generated crate computes them.
#[test]
fn rust_example_prints_f_and_g_at_trim() {
    let out = run(Path::new(env!("CARGO_BIN_EXE_dynsurf-example-rust")), "");
    let (f, g) = wc::f_g(&wc::X_NOMINAL, &Params::NOMINAL);
    assert_eq!(out, format!("f = {f:?}\nG = {g:?}\n"));
}

/// `examples/c/main.c`, compiled as its Makefile does (with `-pedantic` on top) against
/// freshly generated code, prints f and G at trim; they agree with the Rust output to
/// 1e-14 relative.
#[test]
fn c_example_prints_f_and_g_at_trim() {
    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "c_example");
    generate_c(&dir, &COptions::default());
    let main = Path::new(ROOT).join("examples/c/main.c");
    let exe = dir.join("main");
    let include = format!("-I{}", dir.display());
    let mut flags: Vec<&str> = STRICT.to_vec();
    flags.push(&include);
    cc(&exe, &[&main, &dir.join("winged_cone.c")], &flags);
    let out = run(&exe, "");
    let (f, g) = wc::f_g(&wc::X_NOMINAL, &Params::NOMINAL);
    let expected = [
        ("f[0]", f[0]),
        ("f[1]", f[1]),
        ("G[0][0]", g[0][0]),
        ("G[0][1]", g[0][1]),
        ("G[1][0]", g[1][0]),
        ("G[1][1]", g[1][1]),
    ];
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), expected.len(), "{out}");
    for (line, (name, want)) in lines.iter().zip(expected) {
        let rest = line.strip_prefix(&format!("{name} = "));
        let value: Option<f64> = rest
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.parse().ok());
        let Some(value) = value else {
            panic!("unexpected line `{line}`, wanted `{name} = <value> ...`");
        };
        assert!(
            (value - want).abs() <= 1e-14 * want.abs(),
            "{name}: C {value} vs Rust {want}"
        );
    }
}
