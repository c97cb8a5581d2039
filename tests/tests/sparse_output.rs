//! The sparse forms as compiled code: the chain of 16 pendulums (its 32 x 34 Jacobian past
//! the size limit, so its dense function is zero-filled (only its nonzeros assigned); its 32 x 32 Hessian printed
//! entry by entry) and the winged cone, in Rust (compiled with `rustc`, and the registry)
//! and in C (strict C99): the pattern tables are the generator's, every sparse value is the
//! dense one at its entry bit for bit, every other entry is 0, and the C computes what the
//! Rust computes.

use dynsurf_codegen::sparse::{SPARSE_ONLY_ENTRIES, Sparsity, Triangle};
use dynsurf_tests::{STRICT, cc, chain_model, fresh_dir, run, rustc, write};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 16;

/// Every line: `jac` flattened, `jac_sparse`, `hess` flattened, `hess_sparse`; the first
/// line the tables `JAC_ROWS`, `JAC_COLS`, `HESS_ROWS`, `HESS_COLS`.
const RUST_DRIVER: &str = r#"
#![allow(dead_code)]
mod m {
    include!("chain.rs");
}
use m::*;
use std::io::Read;

fn main() {
    let p = Params::default();
    let mut input = String::new();
    if std::io::stdin().read_to_string(&mut input).is_err() {
        std::process::exit(1);
    }
    let tables = JAC_ROWS.iter().chain(&JAC_COLS).chain(&HESS_ROWS).chain(&HESS_COLS);
    println!("{}", tables.map(|v| format!("{v} ")).collect::<String>());
    let values: Vec<f64> = input.split_whitespace().filter_map(|w| w.parse().ok()).collect();
    for point in values.chunks(NX + NU) {
        let x: [f64; NX] = core::array::from_fn(|i| point[i]);
        let u: [f64; NU] = core::array::from_fn(|i| point[NX + i]);
        let (j, js) = (jac(&x, &u, &p), jac_sparse(&x, &u, &p));
        let (h, hs) = (hess(&x, &p), hess_sparse(&x, &p));
        let all = j.as_flattened().iter().chain(&js).chain(h.as_flattened()).chain(&hs);
        println!("{}", all.map(|v| format!("{v:?} ")).collect::<String>());
    }
}
"#;

fn c_driver(n: usize) -> String {
    format!(
        r#"
#include <stdio.h>
#include "chain{n}.h"

int main(void)
{{
    const chain{n}_params p = CHAIN{n}_PARAMS_DEFAULT;
    static double x[CHAIN{n}_NX], u[CHAIN{n}_NU];
    static double J[CHAIN{n}_JAC_J_LEN], Jnz[CHAIN{n}_JAC_NNZ];
    static double H[CHAIN{n}_HESS_H_LEN], Hnz[CHAIN{n}_HESS_NNZ];
    int i;
    for (i = 0; i < CHAIN{n}_JAC_NNZ; i++) printf("%d ", CHAIN{n}_JAC_ROWS[i]);
    for (i = 0; i < CHAIN{n}_JAC_NNZ; i++) printf("%d ", CHAIN{n}_JAC_COLS[i]);
    for (i = 0; i < CHAIN{n}_HESS_NNZ; i++) printf("%d ", CHAIN{n}_HESS_ROWS[i]);
    for (i = 0; i < CHAIN{n}_HESS_NNZ; i++) printf("%d ", CHAIN{n}_HESS_COLS[i]);
    printf("\n");
    for (;;) {{
        for (i = 0; i < CHAIN{n}_NX + CHAIN{n}_NU; i++) {{
            double *slot = i < CHAIN{n}_NX ? &x[i] : &u[i - CHAIN{n}_NX];
            if (scanf("%lf", slot) != 1) return 0;
        }}
        chain{n}_jac(x, u, &p, J);
        chain{n}_jac_sparse(x, u, &p, Jnz);
        chain{n}_hess(x, &p, H);
        chain{n}_hess_sparse(x, &p, Hnz);
        for (i = 0; i < CHAIN{n}_JAC_J_LEN; i++) printf("%.17g ", J[i]);
        for (i = 0; i < CHAIN{n}_JAC_NNZ; i++) printf("%.17g ", Jnz[i]);
        for (i = 0; i < CHAIN{n}_HESS_H_LEN; i++) printf("%.17g ", H[i]);
        for (i = 0; i < CHAIN{n}_HESS_NNZ; i++) printf("%.17g ", Hnz[i]);
        printf("\n");
    }}
}}
"#
    )
}

/// Checks one line of a driver against the patterns: the sparse values are the dense ones
/// bit for bit, every entry outside the pattern (and its mirror) is 0.
fn check_line(line: &[f64], jac: &Sparsity, hess: &Sparsity, what: &str) {
    let mut at = 0;
    for s in [jac, hess] {
        let len = s.rows * s.cols;
        let (dense, sparse) = (&line[at..at + len], &line[at + len..at + len + s.nnz()]);
        at += len + s.nnz();
        let mut listed = vec![false; len];
        for (k, value) in sparse.iter().enumerate() {
            let e = s.row[k] * s.cols + s.col[k];
            listed[e] = true;
            assert_eq!(dense[e].to_bits(), value.to_bits(), "{what}: nonzero {k}");
            if s.triangle == Triangle::Upper {
                let m = s.col[k] * s.cols + s.row[k];
                listed[m] = true;
                assert_eq!(dense[m].to_bits(), value.to_bits(), "{what}: mirror {k}");
            }
        }
        for (e, v) in dense.iter().enumerate() {
            assert!(
                listed[e] || *v == 0.0,
                "{what}: entry {e} = {v} is not listed"
            );
        }
    }
    assert_eq!(at, line.len(), "{what}");
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .map(|w| w.parse().unwrap_or_else(|e| panic!("`{w}`: {e}")))
        .collect()
}

#[test]
fn the_compiled_sparse_forms_of_the_chain_are_its_dense_values() {
    let src = chain_model(N);
    let name = format!("chain{N}.rs");
    let g = dynsurf_codegen::generate_str(&src, &name).unwrap_or_else(|e| panic!("{e}"));
    let pattern = |k: usize| g.functions[k].sparsity.clone().expect("a pattern");
    let (jac, hess) = (pattern(1), pattern(2));
    assert!(jac.rows * jac.cols > SPARSE_ONLY_ENTRIES);
    assert!(hess.rows * hess.cols <= SPARSE_ONLY_ENTRIES);
    assert!(g.code.contains(&format!(
        "    let mut m = [[0.0; {}]; {}];\n",
        jac.cols, jac.rows
    )));
    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "sparse_output");
    write(&dir, "chain.rs", &g.code);
    let main = write(&dir, "main.rs", RUST_DRIVER);
    let exe = dir.join("rust_driver");
    rustc(&exe, &main, &["-C", "opt-level=1"]);
    let c = dynsurf_codegen::generate_c_str(&src, &name, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    write(&dir, &c.header_name, &c.header);
    let source = write(&dir, &format!("chain{N}.c"), &c.source);
    let driver = write(&dir, "driver.c", &c_driver(N));
    let c_exe = dir.join("c_driver");
    cc(&c_exe, &[&driver, &source], &STRICT);

    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut input = String::new();
    for _ in 0..20 {
        for _ in 0..(2 * N + 2) {
            input.push_str(&format!("{:?} ", rng.random_range(-1.0..1.0)));
        }
        input.push('\n');
    }
    let want_tables: Vec<f64> = [&jac.row, &jac.col, &hess.row, &hess.col]
        .iter()
        .flat_map(|t| t.iter().map(|&v| v as f64))
        .collect();
    let rust_out = run(&exe, &input);
    let c_out = run(&c_exe, &input);
    let (mut rust_lines, mut c_lines) = (rust_out.lines(), c_out.lines());
    assert_eq!(rust_lines.next().map(numbers), Some(want_tables.clone()));
    assert_eq!(c_lines.next().map(numbers), Some(want_tables));
    let (rust, c): (Vec<Vec<f64>>, Vec<Vec<f64>>) = (
        rust_lines.map(numbers).collect(),
        c_lines.map(numbers).collect(),
    );
    assert_eq!((rust.len(), c.len()), (20, 20));
    for (k, (r, c)) in rust.iter().zip(&c).enumerate() {
        check_line(r, &jac, &hess, &format!("Rust, point {k}"));
        check_line(c, &jac, &hess, &format!("C, point {k}"));
        for (a, b) in r.iter().zip(c) {
            assert!(
                (a - b).abs() <= 1e-14 * a.abs().max(1.0),
                "point {k}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn the_registered_sparse_forms_are_the_dense_values() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for m in dynsurf_generated::MODELS {
        for f in m.functions {
            let Some(s) = f.sparse else { continue };
            for _ in 0..50 {
                let draw = |lo: &[f64], hi: &[f64], rng: &mut ChaCha8Rng| -> Vec<f64> {
                    lo.iter()
                        .zip(hi)
                        .map(|(&a, &b)| match a.is_finite() && b.is_finite() && a < b {
                            true => rng.random_range(a..b),
                            false => rng.random_range(-1.0..1.0),
                        })
                        .collect()
                };
                let (x, u) = (
                    draw(m.x_min, m.x_max, &mut rng),
                    draw(m.u_min, m.u_max, &mut rng),
                );
                let mut dense = vec![0.0; f.len];
                (f.eval)(&x, &u, m.params_nominal, &mut dense);
                let mut sparse = vec![f64::NAN; s.nnz()];
                (s.eval)(&x, &u, m.params_nominal, &mut sparse);
                let mut listed = vec![false; f.len];
                for k in 0..s.nnz() {
                    let e = s.row[k] * s.cols + s.col[k];
                    listed[e] = true;
                    if s.upper_triangle {
                        listed[s.col[k] * s.cols + s.row[k]] = true;
                    }
                    assert_eq!(dense[e].to_bits(), sparse[k].to_bits(), "{} {k}", s.name);
                }
                for (e, v) in dense.iter().enumerate() {
                    assert!(listed[e] || *v == 0.0, "{}: {e} = {v} unlisted", f.name);
                }
            }
        }
    }
}
