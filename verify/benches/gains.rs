//! How long a gain query takes: `cargo bench -p dynsurf-verify --bench gains`
//! (add `--features lmi` for the PSD-cone certificate). Targets: 5 ms median for the LP,
//! 50 ms for the LMI.

use criterion::{Criterion, criterion_main};
use dynsurf_verify::gains::{self, GainQuery};
use std::hint::black_box;

fn query(text: &str) -> GainQuery {
    GainQuery::from_toml(text).expect("the benchmark queries are valid")
}

fn bench(c: &mut Criterion) {
    let cases = [
        ("paper LP, max alpha0", "alpha0_min = 0.5\n"),
        (
            "paper LP, min effort",
            "objective = \"min-effort\"\nalpha0_min = 0.5\n",
        ),
        (
            "paper LP, min bound (Charnes-Cooper)",
            "objective = \"min-bound\"\nalpha0_min = 0.5\n[estimates]\nw_star = [1, 1, 1]\nb = [1, 1]\n",
        ),
        (
            "paper LP, infeasible + explanation",
            "alpha0_min = 0.5\n[gains]\nk2 = [0, 2.5]\n",
        ),
        (
            "cross terms SOCP, min effort",
            "certificate = \"cross-terms\"\nobjective = \"min-effort\"\nalpha0_min = 0.5\n",
        ),
        #[cfg(feature = "lmi")]
        (
            "cross terms LMI (PSD 10x10), min effort",
            "certificate = \"lmi\"\nobjective = \"min-effort\"\nalpha0_min = 0.5\n[gains]\nk1_offdiag = [-1, 1]\n",
        ),
    ];
    for (name, text) in cases {
        let q = query(text);
        c.bench_function(name, |b| {
            b.iter(|| gains::solve(black_box(&q)).expect("solver"))
        });
    }
}

// The macro defines an undocumented `pub fn benches`.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::bench);
}
criterion_main!(group::benches);
