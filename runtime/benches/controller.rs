//! Benchmarks: one DSC step on the winged cone (three networks, the default node count), and a
//! 100 s `xu2004` closed-loop run at dt = 1 ms.

// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{
    ControlModel, Controller, ControllerKind, Dsc, DscConfig, Measurement, Scenario, Spread,
    WingedCone, analyse_corners, run, setup,
};
use std::hint::black_box;

fn controller_step(c: &mut Criterion) {
    let scenario = Scenario::builtin("xu2004").expect("built-in");
    let (run_setup, trim) = setup::<WingedCone, WINGED_CONE_NX>(&scenario).expect("setup");
    let p = run_setup.nominal;
    let mut dsc = Dsc::new(&DscConfig::default());
    // A state a little off trim, so that every term is non-trivial.
    let mut x = trim.x;
    x[0] += 3.0;
    x[3] += 1e-3;
    c.bench_function("dsc_step_winged_cone", |b| {
        b.iter(|| {
            let x = black_box(&x);
            let xs = WingedCone::transform(x, &p);
            let r = run_setup.reference.sample(black_box(1.0), x, &xs);
            let m = Measurement::new::<WingedCone>(x, xs, &p, &r.commands);
            black_box(dsc.control(&m, &r, 1e-3))
        })
    });
    let xs = WingedCone::transform(&x, &p);
    let r = run_setup.reference.sample(1.0, &x, &xs);
    let m = Measurement::new::<WingedCone>(&x, xs, &p, &r.commands);
    c.bench_function("dsc_control_law_only", |b| {
        b.iter(|| black_box(dsc.control(black_box(&m), &r, 1e-3)))
    });
}

fn xu2004_run(c: &mut Criterion) {
    let scenario = Scenario::builtin("xu2004").expect("built-in");
    let (run_setup, _) = setup::<WingedCone, WINGED_CONE_NX>(&scenario).expect("setup");
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    group.bench_function("xu2004_100s_dt1ms_dsc", |b| {
        b.iter(|| {
            let mut dsc = ControllerKind::Dsc.build::<WingedCone, WINGED_CONE_NX>(&scenario);
            black_box(run(&run_setup, dsc.as_mut()).summary.channels[0].rms_error)
        })
    });
    group.finish();
}

/// The linear analysis at the 64 corners of the default spread for the DSC (29 closed-loop
/// states, without margins); the target is a median of at most 100 ms. Measured on the
/// 2-core machine shared by other jobs (load average 15-17): median 183 ms wall; the same
/// work takes about 118 ms of CPU time (`dynsurf stability --controller dsc --spread` uses
/// 156 ms of CPU, of which 38 ms for the worst corner's margins), about 60 ms on two free
/// cores.
fn stability_corners(c: &mut Criterion) {
    let scenario = Scenario::builtin("xu2004").expect("built-in");
    let spread = Spread::defaults_for(&scenario, &WingedCone::parameter_words());
    let mut group = c.benchmark_group("stability");
    group.sample_size(10);
    group.bench_function("dsc_64_corners_default_spread", |b| {
        b.iter(|| {
            let a = analyse_corners::<WingedCone, WINGED_CONE_NX>(
                &scenario,
                ControllerKind::Dsc,
                &spread,
            );
            black_box(a.unstable())
        })
    });
    group.finish();
}

criterion_group!(benches, controller_step, xu2004_run, stability_corners);
criterion_main!(benches);
