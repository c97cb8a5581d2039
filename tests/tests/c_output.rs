//! The generated C, compiled with the system C compiler, computes what the generated Rust
//! computes: f and G of the winged cone at random points of the envelope, to 1e-14 relative.

use dynsurf_codegen::{CFloat, COptions};
use dynsurf_generated::winged_cone::{self as wc, Params};
use dynsurf_tests::{STRICT, cc, floats, fresh_dir, generate_c, run, write};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Reads states (NX numbers each) from stdin until the end, and prints f and G of each on
/// one line, with enough digits to read back the same double.
const DRIVER: &str = r#"
#include <stdio.h>
#include "winged_cone.h"

#ifndef REAL
#define REAL double
#endif

int main(void)
{
    const winged_cone_params p = WINGED_CONE_PARAMS_DEFAULT;
    REAL x[WINGED_CONE_NX], f[WINGED_CONE_F_G_F_LEN], G[WINGED_CONE_F_G_G_LEN];
    double v;
    int i;
    for (;;) {
        for (i = 0; i < WINGED_CONE_NX; i++) {
            if (scanf("%lf", &v) != 1) {
                return 0;
            }
            x[i] = (REAL)v;
        }
        winged_cone_f_g(x, &p, f, G);
        for (i = 0; i < WINGED_CONE_F_G_F_LEN; i++) {
            printf("%.17g ", (double)f[i]);
        }
        for (i = 0; i < WINGED_CONE_F_G_G_LEN; i++) {
            printf("%.17g ", (double)G[i]);
        }
        printf("\n");
    }
}
"#;

/// 100 states drawn uniformly in the envelope, and their f and G from the Rust output,
/// flattened `[f0, f1, G00, G01, G10, G11]`.
fn points() -> (String, Vec<[f64; wc::NX]>, Vec<[f64; 6]>) {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let p = Params::default();
    let mut input = String::new();
    let mut xs = Vec::new();
    let mut expected = Vec::new();
    for _ in 0..100 {
        let x: [f64; wc::NX] =
            std::array::from_fn(|i| rng.random_range(wc::X_MIN[i]..wc::X_MAX[i]));
        for v in x {
            // `{:?}` is the shortest text that reads back to the same double.
            input.push_str(&format!("{v:?} "));
        }
        input.push('\n');
        let (f, g) = wc::f_g(&x, &p);
        expected.push([f[0], f[1], g[0][0], g[0][1], g[1][0], g[1][1]]);
        xs.push(x);
    }
    (input, xs, expected)
}

fn run_driver(name: &str, options: &COptions, extra: &[&str]) -> Vec<[f64; 6]> {
    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), name);
    let generated = generate_c(&dir, options);
    assert_eq!(generated.header_name, "winged_cone.h");
    let driver = write(&dir, "driver.c", DRIVER);
    let exe = dir.join("driver");
    let mut flags: Vec<&str> = STRICT.to_vec();
    flags.extend_from_slice(extra);
    cc(&exe, &[&driver, &dir.join("winged_cone.c")], &flags);
    let (input, _, expected) = points();
    let out = run(&exe, &input);
    let rows: Vec<[f64; 6]> = out
        .lines()
        .map(|l| {
            let v = floats(l);
            assert_eq!(v.len(), 6, "a line of the driver: {l}");
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect();
    assert_eq!(rows.len(), expected.len(), "one line per point");
    rows
}

#[test]
fn c_f64_agrees_with_rust_to_1e_14() {
    let (_, xs, expected) = points();
    let rows = run_driver("c_f64", &COptions::default(), &[]);
    let mut worst = 0.0f64;
    for (k, (c, r)) in rows.iter().zip(&expected).enumerate() {
        for i in 0..6 {
            assert!(
                r[i].is_finite(),
                "Rust value {i} at point {k} is not finite"
            );
            let err = (c[i] - r[i]).abs();
            worst = worst.max(err / r[i].abs());
            assert!(
                err <= 1e-14 * r[i].abs(),
                "entry {i} at x = {:?}: C {} vs Rust {} (relative {:e})",
                xs[k],
                c[i],
                r[i],
                err / r[i].abs()
            );
        }
    }
    println!("worst relative difference C vs Rust over 100 points: {worst:e}");
}

/// Single precision: the same API with `float`; compiled with warnings on every implicit
/// conversion to or from double, so none is left in the generated code. Its values are
/// those of f64 to single-precision accuracy relative to the size of each block (entries
/// of a block are sums whose terms cancel, so a small entry carries the rounding of the
/// block's large terms).
#[test]
fn c_f32_has_the_same_api_and_single_precision_values() {
    let options = COptions {
        float: CFloat::F32,
        ..COptions::default()
    };
    let (_, xs, expected) = points();
    let rows = run_driver(
        "c_f32",
        &options,
        &["-DREAL=float", "-Wdouble-promotion", "-Wfloat-conversion"],
    );
    let mut worst = 0.0f64;
    for (k, (c, r)) in rows.iter().zip(&expected).enumerate() {
        for block in [0..2, 2..4, 4..6] {
            let scale = r[block.clone()].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in block {
                let err = (c[i] - r[i]).abs() / scale;
                worst = worst.max(err);
                assert!(
                    err <= F32_TOLERANCE,
                    "entry {i} at x = {:?}: f32 C {} vs f64 Rust {} ({err:e} of the block's size)",
                    xs[k],
                    c[i],
                    r[i]
                );
            }
        }
    }
    println!("worst f32 difference relative to the block size: {worst:e}");
}

/// See [`c_f32_has_the_same_api_and_single_precision_values`]: 84 single-precision
/// epsilons (2^-23); the worst seen over these points is 1.0e-6.
const F32_TOLERANCE: f64 = 1e-5;

#[test]
fn c_output_counts_the_same_operations_as_rust() {
    let rust = match dynsurf_codegen::generate_file(dynsurf_tests::MODEL) {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    let c = match dynsurf_codegen::generate_c_file(dynsurf_tests::MODEL, &COptions::default()) {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(rust.operations, c.operations);
    let names: Vec<&str> = c.functions.iter().map(|f| f.name.as_str()).collect();
    for (f, ops) in c.functions.iter().zip(&c.operations) {
        // The count is printed in both outputs.
        let line = format!("{} operations (", ops.total());
        assert!(
            rust.code.contains(&line) && c.header.contains(&line),
            "{}",
            f.name
        );
        assert!(
            c.header.contains(&format!("void winged_cone_{}(", f.name)),
            "{} declared",
            f.name
        );
    }
    assert!(names.contains(&"f_g"));
}

#[test]
fn generating_twice_gives_the_same_bytes() {
    let a = dynsurf_codegen::generate_file(dynsurf_tests::MODEL).map(|g| g.code);
    let b = dynsurf_codegen::generate_file(dynsurf_tests::MODEL).map(|g| g.code);
    assert!(a.is_ok());
    assert_eq!(a.ok(), b.ok(), "Rust output");
    for float in [CFloat::F64, CFloat::F32] {
        let options = COptions {
            float,
            ..COptions::default()
        };
        let gen_c = || {
            dynsurf_codegen::generate_c_file(dynsurf_tests::MODEL, &options)
                .map(|g| (g.header, g.source))
                .ok()
        };
        let first = gen_c();
        assert!(first.is_some());
        assert_eq!(first, gen_c(), "C output ({float:?})");
    }
}
