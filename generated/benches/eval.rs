//! Evaluation of the generated f and G together (one call of `f_g`), and of other functions.
#![allow(missing_docs)] // criterion's macros define undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use dynsurf_generated::winged_cone::{self as wc, Params};
use std::hint::black_box;

fn eval(c: &mut Criterion) {
    let p = Params::default();
    let x = wc::X_NOMINAL;
    let u = wc::U_NOMINAL;
    c.bench_function("f_g (f and G at trim)", |b| {
        b.iter(|| wc::f_g(black_box(&x), black_box(&p)))
    });
    // One call after another, each state waiting for the last call's result (as in a
    // control loop, where the next state depends on this input): the latency of a call,
    // where the line above measures calls that overlap. `f * 0.0` is not folded (it is NaN
    // for an infinite f), so the dependence is real; it adds one multiply and one add.
    c.bench_function("f_g, each call waiting for the last (latency)", |b| {
        let mut xs = x;
        b.iter(|| {
            let r = wc::f_g(&xs, &p);
            let d = r.0[0] * 0.0;
            for (xi, x0) in xs.iter_mut().zip(&x) {
                *xi = x0 + d;
            }
            r
        })
    });
    // The same call with the nominal parameters known to the compiler (a plant that never
    // changes them), which may fold the parameter arithmetic, as CasADi's anchor does by
    // baking the parameters in as constants.
    c.bench_function("f_g, nominal parameters known at compile time", |b| {
        b.iter(|| wc::f_g(black_box(&x), &Params::NOMINAL))
    });
    c.bench_function("appendix_f_g", |b| {
        b.iter(|| wc::appendix_f_g(black_box(&x), black_box(&p)))
    });
    c.bench_function("dynamics", |b| {
        b.iter(|| wc::dynamics(black_box(&x), black_box(&u), black_box(&p)))
    });
    c.bench_function("dynamics_jacobian", |b| {
        b.iter(|| wc::dynamics_jacobian(black_box(&x), black_box(&u), black_box(&p)))
    });
    // The transcendental floor of f_g: one exp and two sin_cos.
    c.bench_function("exp + 2 sin_cos (floor)", |b| {
        b.iter(|| {
            let (a, g, h) = (black_box(x[3]), black_box(x[1]), black_box(x[2]));
            let e = (-h / 24000.0).exp();
            let (s1, c1) = a.sin_cos();
            let (s2, c2) = g.sin_cos();
            e + s1 + c1 + s2 + c2
        })
    });
}

criterion_group!(benches, eval);
criterion_main!(benches);
