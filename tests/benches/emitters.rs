//! dynsurf's own two emitters side by side: the C it generates (`cc -O3`) against the Rust
//! it generates, on f and G (`f_g`) of the winged cone. It is not a comparison with CasADi
//! (that is `benches/casadi.rs`, which runs CasADi's generated C). In one run: the same 1000
//! envelope points, cycled through the same number of calls, timed in the same way (a
//! monotonic clock around the loop, the median of interleaved rounds). The C is timed by a
//! harness program this bench writes and compiles, once calling the generated function in
//! its own translation unit (a library call, as a user links it) and once with the
//! generated source included into the harness (so the compiler may inline it, as Rust does
//! with the `#[inline]` generated function), and once with `-fno-math-errno` (the math
//! functions then need not set `errno`, as in Rust).
//!
//! `cargo bench -p dynsurf-tests --bench emitters`; without `--bench` (as `cargo test
//! --all-targets` runs it) it makes a few calls only, as a smoke test.

use dynsurf_codegen::{CFloat, COptions};
use dynsurf_generated::winged_cone::{self as wc, Params};
use dynsurf_tests::{cc, fresh_dir, generate_c, median, run, write};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;

const POINTS: usize = 1000;

/// Reads `N ROUNDS`, then `POINTS` states; prints the nanoseconds per call of each round and
/// the checksum of the last.
const HARNESS: &str = r#"
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#ifdef SAME_UNIT
#include "winged_cone.c"
#else
#include "winged_cone.h"
#endif
#ifndef REAL
#define REAL double
#endif
#define POINTS 1000

static REAL xs[POINTS][WINGED_CONE_NX];

int main(void)
{
    const winged_cone_params p = WINGED_CONE_PARAMS_DEFAULT;
    REAL f[WINGED_CONE_F_G_F_LEN], G[WINGED_CONE_F_G_G_LEN];
    long n, rounds, r, i;
    int k, j;
    double v;
    volatile double sink = 0.0;
    if (scanf("%ld %ld", &n, &rounds) != 2) {
        return 1;
    }
    for (k = 0; k < POINTS; k++) {
        for (j = 0; j < WINGED_CONE_NX; j++) {
            if (scanf("%lf", &v) != 1) {
                return 1;
            }
            xs[k][j] = (REAL)v;
        }
    }
    for (r = 0; r < rounds; r++) {
        struct timespec a, b;
        double acc = 0.0;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (i = 0; i < n; i++) {
            winged_cone_f_g(xs[i % POINTS], &p, f, G);
            acc += (double)f[0] + (double)G[0];
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        sink = acc;
        printf("%.3f\n", ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec)) / (double)n);
    }
    printf("checksum %.17g\n", sink);
    return 0;
}
"#;

/// Rust: the same loop over the same points.
fn rust_round(xs: &[[f64; wc::NX]], n: usize) -> (f64, f64) {
    let p = Params::NOMINAL;
    let start = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let (f, g) = wc::f_g(black_box(&xs[i % POINTS]), black_box(&p));
        acc += f[0] + g[0][0];
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / n as f64;
    (ns, black_box(acc))
}

struct CRun {
    ns: Vec<f64>,
    checksum: String,
}

fn c_round(exe: &std::path::Path, input: &str) -> CRun {
    let out = run(exe, input);
    let mut ns = Vec::new();
    let mut checksum = String::new();
    for line in out.lines() {
        if let Some(c) = line.strip_prefix("checksum ") {
            checksum = c.to_string();
        } else if let Ok(v) = line.parse() {
            ns.push(v);
        }
    }
    CRun { ns, checksum }
}

fn main() {
    let bench = std::env::args().any(|a| a == "--bench");
    let (n, rounds) = if bench { (200_000, 15) } else { (1000, 1) };

    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let xs: Vec<[f64; wc::NX]> = (0..POINTS)
        .map(|_| std::array::from_fn(|i| rng.random_range(wc::X_MIN[i]..wc::X_MAX[i])))
        .collect();
    let mut points = String::new();
    for x in &xs {
        for v in x {
            points.push_str(&format!("{v:?} "));
        }
        points.push('\n');
    }

    let dir = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "bench_emitters");
    let dir32 = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "bench_emitters_f32");
    generate_c(&dir, &COptions::default());
    generate_c(
        &dir32,
        &COptions {
            float: CFloat::F32,
            ..COptions::default()
        },
    );
    let harness = write(&dir, "harness.c", HARNESS);
    let harness32 = write(&dir32, "harness.c", HARNESS);
    let flags = ["-O3", "-std=c99"];
    let lib = dir.join("bench_lib");
    let same = dir.join("bench_same_unit");
    let lib32 = dir32.join("bench_lib");
    let no_errno = dir.join("bench_no_errno");
    let include = format!("-I{}", dir.display());
    let include32 = format!("-I{}", dir32.display());
    cc(&lib, &[&harness, &dir.join("winged_cone.c")], &flags);
    cc(
        &same,
        &[&harness],
        &[&flags[..], &["-DSAME_UNIT", &include]].concat(),
    );
    cc(
        &no_errno,
        &[&harness, &dir.join("winged_cone.c")],
        &[&flags[..], &["-fno-math-errno"]].concat(),
    );
    cc(
        &lib32,
        &[&harness32, &dir32.join("winged_cone.c")],
        &[&flags[..], &["-DREAL=float", &include32]].concat(),
    );

    let input = format!("{n} 1\n{points}");
    let (mut rust, mut c_lib, mut c_same, mut c_f32, mut c_no_errno) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut rust_sum, mut c_sum) = (0.0, String::new());
    // Interleaved rounds, so that a change of machine load hits every variant alike.
    for _ in 0..rounds {
        let (ns, acc) = rust_round(&xs, n);
        rust.push(ns);
        rust_sum = acc;
        let r = c_round(&lib, &input);
        c_lib.extend(r.ns);
        c_sum = r.checksum;
        c_same.extend(c_round(&same, &input).ns);
        c_f32.extend(c_round(&lib32, &input).ns);
        c_no_errno.extend(c_round(&no_errno, &input).ns);
    }
    let cc_name = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    println!(
        "f_g (f and G of the winged cone), {n} calls over {POINTS} envelope points, median of {rounds} rounds"
    );
    let rows = [
        ("Rust f64, bench profile (#[inline] fn)".to_string(), rust),
        (
            format!("C f64, {cc_name} -O3, separate translation unit"),
            c_lib,
        ),
        (
            format!("C f64, {cc_name} -O3, same translation unit"),
            c_same,
        ),
        (
            format!("C f64, {cc_name} -O3 -fno-math-errno, separate unit"),
            c_no_errno,
        ),
        (
            format!("C f32, {cc_name} -O3, separate translation unit"),
            c_f32,
        ),
    ];
    for (name, ns) in rows {
        println!("  {name:<48} {:>8.1} ns/call", median(ns));
    }
    println!("  checksums: Rust {rust_sum:?}, C {c_sum}");
    let c_value: f64 = c_sum.parse().unwrap_or(f64::NAN);
    assert_eq!(
        c_value, rust_sum,
        "the C and Rust loops computed different values"
    );
}
