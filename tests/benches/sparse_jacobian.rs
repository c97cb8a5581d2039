//! Dense against sparse evaluation of the Jacobian of the chain of N pendulums (the scaling
//! study's model, `dynsurf_tests::chain_model`), in Rust, side by side in one run: the dense
//! function printed entry by entry (`--dense-limit` past its size), the dense function as a
//! zeroed array with only the nonzeros assigned (what is emitted past 1024 entries), and the
//! sparse values alone (`jac_sparse`). The generated Rust is compiled with `rustc -C
//! opt-level=3` (the default target: no target-cpu, no FMA) into one harness program per N,
//! which times the variants in interleaved rounds over the same 1000 points (a monotonic
//! clock around each loop; every result passed to `black_box`, so the dense array is
//! written); the table gives the median of the rounds and the ratios.
//!
//! `cargo bench -p dynsurf-tests --bench sparse_jacobian` (the timed code is the harness's,
//! so `cargo test -p dynsurf-tests --bench sparse_jacobian -- --bench` measures the same);
//! without `--bench` (as `cargo test --all-targets` runs it) it times N = 4 with a few calls
//! only, at opt-level 1, as a smoke test.

use dynsurf_codegen::Options;
use dynsurf_tests::{UNIT_STREAM, chain_model, fresh_dir, median, rustc, write};
use std::process::Command;

/// Times `entry::jac`, `wrapper::jac` (zero-filled) and `wrapper::jac_sparse` (the same in both modules)
/// over POINTS points, `rounds` interleaved rounds of `calls` calls each; prints one line
/// per round: the nanoseconds per call of each, then the checksum.
const HARNESS: &str = r#"
#![allow(dead_code, clippy::all)]
mod entry {
    include!("entry.rs");
}
mod wrapper {
    include!("wrapper.rs");
}
use std::hint::black_box;
use std::time::Instant;

const POINTS: usize = 1000;

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (rounds, calls) = (args[0], args[1]);
    // The same points for every variant: a fixed linear congruential stream in -1..1.
    let mut unit = unit_stream();
    let mut next = || unit() * 2.0 - 1.0;
    let xs: Vec<[f64; wrapper::NX]> = (0..POINTS).map(|_| core::array::from_fn(|_| next())).collect();
    let us: Vec<[f64; wrapper::NU]> = (0..POINTS).map(|_| core::array::from_fn(|_| next())).collect();
    let (pe, pw) = (entry::Params::NOMINAL, wrapper::Params::NOMINAL);
    let mut sum = 0.0;
    for _ in 0..rounds {
        let t = Instant::now();
        for i in 0..calls {
            let j = entry::jac(black_box(&xs[i % POINTS]), black_box(&us[i % POINTS]), black_box(&pe));
            sum += black_box(&j)[0][0];
        }
        let a = t.elapsed().as_secs_f64() * 1e9 / calls as f64;
        let t = Instant::now();
        for i in 0..calls {
            let j = wrapper::jac(black_box(&xs[i % POINTS]), black_box(&us[i % POINTS]), black_box(&pw));
            sum += black_box(&j)[0][0];
        }
        let b = t.elapsed().as_secs_f64() * 1e9 / calls as f64;
        let t = Instant::now();
        for i in 0..calls {
            let v = wrapper::jac_sparse(black_box(&xs[i % POINTS]), black_box(&us[i % POINTS]), black_box(&pw));
            sum += black_box(&v)[0];
        }
        let c = t.elapsed().as_secs_f64() * 1e9 / calls as f64;
        println!("{a:.2} {b:.2} {c:.2}");
    }
    println!("checksum {sum:?}");
}
"#;

struct Row {
    n: usize,
    entries: usize,
    nnz: usize,
    ops: usize,
    entry: f64,
    wrapper: f64,
    sparse: f64,
    rounds: usize,
    calls: usize,
}

fn measure(n: usize, bench: bool) -> Row {
    let src = chain_model(n);
    let name = format!("chain{n}.rs");
    let generate = |dense_limit: usize| {
        let options = Options {
            dense_limit,
            ..Options::default()
        };
        dynsurf_codegen::generate_str_with(&src, &name, options).unwrap_or_else(|e| panic!("{e}"))
    };
    let wrapper = generate(0);
    let entry = generate(usize::MAX);
    let k = wrapper
        .functions
        .iter()
        .position(|f| f.name == "jac")
        .expect("the chain has jac");
    let s = wrapper.functions[k].sparsity.clone().expect("a pattern");
    let dir = fresh_dir(
        env!("CARGO_TARGET_TMPDIR"),
        &format!("bench_sparse_jacobian_{n}"),
    );
    write(&dir, "entry.rs", &entry.code);
    write(&dir, "wrapper.rs", &wrapper.code);
    let main = write(&dir, "main.rs", &format!("{HARNESS}{UNIT_STREAM}"));
    let exe = dir.join("harness");
    let opt = if bench { "opt-level=3" } else { "opt-level=1" };
    rustc(&exe, &main, &["-C", opt]);
    let entries = s.rows * s.cols;
    // About 20 ms a variant a round at a few ns an entry.
    let (rounds, calls) = if bench {
        (21, (4_000_000 / (entries + 100)).max(200))
    } else {
        (1, 100)
    };
    let out = Command::new(&exe)
        .args([rounds.to_string(), calls.to_string()])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", exe.display()));
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for line in out.lines().filter(|l| !l.starts_with("checksum")) {
        let v: Vec<f64> = line
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        if let [x, y, z] = v[..] {
            a.push(x);
            b.push(y);
            c.push(z);
        }
    }
    assert_eq!(a.len(), rounds, "{out}");
    std::fs::remove_dir_all(&dir).ok();
    Row {
        n,
        entries,
        nnz: s.nnz(),
        ops: wrapper.operations[k].total(),
        entry: median(a),
        wrapper: median(b),
        sparse: median(c),
        rounds,
        calls,
    }
}

fn main() {
    let bench = std::env::args().any(|a| a == "--bench");
    let ns: &[usize] = if bench { &[4, 8, 12, 16, 32, 64] } else { &[4] };
    let rows: Vec<Row> = ns.iter().map(|&n| measure(n, bench)).collect();
    println!(
        "J of the chain of N pendulums in [x, u], Rust (rustc -C {}), ns per call, median of interleaved rounds",
        if bench {
            "opt-level=3"
        } else {
            "opt-level=1, smoke test"
        }
    );
    println!(
        "| N | entries | nonzeros | operations | dense, entry by entry | dense, zero-filled | sparse | sparse / entry by entry | zero-filled / entry by entry | rounds x calls |"
    );
    println!("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {} x {} |",
            r.n,
            r.entries,
            r.nnz,
            r.ops,
            r.entry,
            r.wrapper,
            r.sparse,
            r.sparse / r.entry,
            r.wrapper / r.entry,
            r.rounds,
            r.calls
        );
    }
}
