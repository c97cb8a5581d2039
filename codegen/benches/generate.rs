//! Generation of the winged-cone spec, from model text to formatted Rust.
#![allow(missing_docs)] // criterion's macros define undocumented items

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

const MODEL: &str = include_str!("../../generated/models/winged_cone.rs");

fn generate(c: &mut Criterion) {
    c.bench_function("generate winged_cone (parse to formatted code)", |b| {
        b.iter(|| {
            let g = dynsurf_codegen::generate_str(black_box(MODEL), "winged_cone.rs");
            black_box(g.map(|g| g.code.len()).unwrap_or(0))
        })
    });
    c.bench_function("parse and resolve winged_cone", |b| {
        b.iter(|| black_box(dynsurf_codegen::parse_str(black_box(MODEL), "winged_cone.rs").is_ok()))
    });
}

criterion_group!(benches, generate);
criterion_main!(benches);
