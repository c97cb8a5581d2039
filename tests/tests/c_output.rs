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

/// A model calling every function, comparison, operator and kind of table of the model
/// language.
const EVERY: &str = r#"
model! {
    //! Every function of the model language.
    name = every;
    /// First
    state a: "1" = 0.7 in 0.1..2.0;
    /// Second
    state b: "1" = -0.3 in -1.0..1.0;
    /// Input
    input w: "1" = 0.5 in -1.0..1.0;
    /// Large
    param k: "1" = 1e16;
    /// Two
    param c: "1" = 2.0;
    let s1 = if b < 0.0 { a } else { -b };
    let s2 = if a <= b { 1.0 } else { 2.0 };
    let s3 = if a > 1.0 { a * a } else { a };
    let s4 = if b >= 0.5 { b } else { 0.25 };
    table t1 = spline([0.0, 0.5, 1.0, 2.0], [1.0, 0.5, 0.8, 0.2], not_a_knot, extrapolate);
    table t2 = spline2([-1.0, 0.0, 1.0], [0.0, 1.0, 2.5], [[0.1, 0.2, 0.3], [0.0, -0.5, 0.4],
        [1.0, 0.7, 0.2]], natural, clamp);
    der a = a.sqrt() + a.exp() + a.ln() + b.sin() * b.cos() + b.tan() + b.tanh() + b.abs()
        + a.powf(c) + b.atan2(a) + a.min(b) + a.max(b) + s1 + s2 + s3 + s4 + a.powi(-3) + w / k
        + w * w * a + (0.5 * b).asin() + b.acos() + b.atan() + b.sinh() + b.cosh() + a.cbrt()
        + a.hypot(b);
    der b = -(-a * b) - 1.5e-7 * a.powi(5) / (1.0 + b * b) + w * c + t1(a) * t2(b, a);
    fn field = vector_field();
    fn jac = jacobian(vector_field, [x, u]);
}
"#;

const EVERY_DRIVER: &str = r#"
#include <stdio.h>
#include "every.h"

#ifndef REAL
#define REAL double
#endif

int main(void)
{
    const every_params p = EVERY_PARAMS_DEFAULT;
    REAL x[EVERY_NX], u[EVERY_NU], dx[EVERY_FIELD_DX_LEN], J[EVERY_JAC_J_LEN];
    double v;
    int i;
    for (;;) {
        for (i = 0; i < EVERY_NX + EVERY_NU; i++) {
            if (scanf("%lf", &v) != 1) {
                return 0;
            }
            if (i < EVERY_NX) {
                x[i] = (REAL)v;
            } else {
                u[i - EVERY_NX] = (REAL)v;
            }
        }
        every_field(x, u, &p, dx);
        every_jac(x, u, &p, J);
        for (i = 0; i < EVERY_FIELD_DX_LEN; i++) {
            printf("%.17g ", (double)dx[i]);
        }
        for (i = 0; i < EVERY_JAC_J_LEN; i++) {
            printf("%.17g ", (double)J[i]);
        }
        printf("\n");
    }
}
"#;

/// Every function of the model language compiles in strict C99 in both precisions, and in
/// double precision agrees with the generator's own interpreter of the expression graph
/// (which evaluates the unscheduled expressions, so not bit for bit: 1e-14 relative).
#[test]
fn every_function_compiles_and_agrees_with_the_interpreter() {
    for (float, extra) in [
        (CFloat::F64, vec![]),
        (
            CFloat::F32,
            vec!["-DREAL=float", "-Wdouble-promotion", "-Wfloat-conversion"],
        ),
    ] {
        let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), &format!("every_{float:?}"));
        let options = COptions {
            float,
            ..COptions::default()
        };
        let generated = match dynsurf_codegen::generate_c_str(EVERY, "every.rs", &options) {
            Ok(g) => g,
            Err(e) => panic!("{e}"),
        };
        write(&dir, "every.h", &generated.header);
        let source = write(&dir, "every.c", &generated.source);
        let driver = write(&dir, "driver.c", EVERY_DRIVER);
        let exe = dir.join("driver");
        let mut flags: Vec<&str> = STRICT.to_vec();
        flags.extend_from_slice(&extra);
        cc(&exe, &[&driver, &source], &flags);
        if float == CFloat::F32 {
            continue;
        }
        let model = &generated.model;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut input = String::new();
        let mut expected = Vec::new();
        for _ in 0..50 {
            let mut at = model.nominal_point();
            for (v, s) in
                at.x.iter_mut()
                    .zip(&model.states)
                    .chain(at.u.iter_mut().zip(&model.inputs))
            {
                if let Some((lo, hi)) = s.range {
                    *v = rng.random_range(lo..hi);
                }
                input.push_str(&format!("{v:?} "));
            }
            input.push('\n');
            let mut values = Vec::new();
            for f in &generated.functions {
                for b in &f.blocks {
                    values.extend(dynsurf_codegen::eval::evaluate(&model.graph, &b.nodes, &at));
                }
            }
            expected.push(values);
        }
        let out = run(&exe, &input);
        let rows: Vec<Vec<f64>> = out.lines().map(floats).collect();
        assert_eq!(rows.len(), expected.len());
        for (c, r) in rows.iter().zip(&expected) {
            assert_eq!(c.len(), r.len());
            for (i, (c, r)) in c.iter().zip(r).enumerate() {
                assert!(
                    (c - r).abs() <= 1e-14 * r.abs(),
                    "entry {i}: C {c} vs interpreter {r}"
                );
            }
        }
    }
}
