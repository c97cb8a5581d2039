//! A full verification of the winged-cone spec at 1000 random points (and the trajectory),
//! as `dynsurf verify` runs it. Target: under 2 s on 2 cores.

#![allow(missing_docs)] // criterion_group! defines an undocumented function

use criterion::{Criterion, criterion_group, criterion_main};
use dynsurf_verify::{Model, Verification, VerifyOptions};
use std::time::Duration;

fn full_verification(c: &mut Criterion) {
    let model = match Model::builtin("winged_cone") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let options = VerifyOptions {
        points: 1000,
        seed: 1,
        functions: Vec::new(),
        trajectory: true,
        ..VerifyOptions::default()
    };
    let verification = match Verification::new(model, options) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    };
    let mut group = c.benchmark_group("verify");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("winged_cone_1000_points", |b| {
        b.iter(|| {
            let report = verification.run();
            assert!(report.passed);
            report
        })
    });
    // Building the model (parse and derive the spec) is part of a command-line run.
    group.bench_function("winged_cone_model", |b| {
        b.iter(|| Model::builtin("winged_cone").is_ok())
    });
    group.finish();
}

criterion_group!(benches, full_verification);
criterion_main!(benches);
