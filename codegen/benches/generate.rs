//! Generation of the winged-cone spec, from model text to formatted Rust.
#![allow(missing_docs)] // criterion's macros define undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

const MODEL: &str = include_str!("../../generated/models/winged_cone.rs");

fn generate(c: &mut Criterion) {
    c.bench_function("generate winged_cone (parse to formatted code)", |b| {
        b.iter(|| {
            let g = dynsurf_codegen::generate_str(black_box(MODEL), "winged_cone.rs");
            black_box(g.map(|g| g.code.len()).expect("generates"))
        })
    });
    // The job CasADi's and SymPy's anchors do: f and G alone (the spec cut to `f_g`, each
    // other `fn` dropped with its doc line).
    let lines: Vec<&str> = MODEL.lines().collect();
    let dropped = |l: &str| l.trim_start().starts_with("fn ") && !l.contains("io_linearization");
    let fg_only: String = lines
        .iter()
        .enumerate()
        .filter(|&(i, l)| !dropped(l) && !lines.get(i + 1).is_some_and(|next| dropped(next)))
        .map(|(_, l)| *l)
        .collect::<Vec<_>>()
        .join("\n");
    let check = dynsurf_codegen::generate_str(&fg_only, "winged_cone.rs")
        .expect("the cut spec is a valid model");
    assert_eq!(check.functions.len(), 2, "f_g and its transform");
    c.bench_function("generate winged_cone f and G only", |b| {
        b.iter(|| {
            let g = dynsurf_codegen::generate_str(black_box(&fg_only), "winged_cone.rs");
            black_box(g.map(|g| g.code.len()).expect("generates"))
        })
    });
    c.bench_function("parse and resolve winged_cone", |b| {
        b.iter(|| {
            let m = dynsurf_codegen::parse_str(black_box(MODEL), "winged_cone.rs");
            black_box(m.map(|m| m.graph.len()).expect("parses"))
        })
    });
}

criterion_group!(benches, generate);
criterion_main!(benches);
