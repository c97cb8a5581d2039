//! dynsurf against CasADi 3.8's generated C, side by side in one run (medians of interleaved
//! rounds, and their ratios):
//!
//! - **J of the chain** of N pendulums (`dynsurf_tests::chain_model`, the study's
//!   `../shared/anchors/chain.py`) at N = 4 and N = 64: dynsurf's Rust `jac_sparse` (the
//!   structural nonzeros, compressed column like CasADi's) and `jac` (the dense array: entry
//!   by entry at N = 4, the scatter of the sparse values past 1024 entries at N = 64), and
//!   dynsurf's own C of both, against CasADi's C of the same Jacobian with sparse output
//!   (`chain.casadi_generate(N, path)`, SX with cse);
//! - **f and G of the winged cone** (`f_g` of `generated/models/winged_cone.rs`): dynsurf's
//!   Rust and C against CasADi's C of `../shared/anchors/casadi_fg.py` (which bakes the
//!   nominal parameters in as constants; dynsurf's functions read them from `Params`);
//! - **generation of the N = 32 chain**: the release `dynsurf generate` binary as a whole
//!   process (start, parse, derive, print, write; Rust, and C), against CasADi's derivation
//!   and code generation in its Python process as `chain.casadi_generate` times it (the
//!   interpreter's start and `import casadi` not counted).
//!
//! Every evaluation is timed by one program: the generated Rust is compiled with `rustc -C
//! opt-level=3` (the default target: no target-cpu, no FMA), the C (CasADi's and dynsurf's)
//! with `cc -O3 -ffp-contract=off` into a static library it links; each round times `CALLS`
//! calls of each variant over the same 1000 points with the monotonic clock, rounds short
//! (well under a scheduler slice, since the machine is shared) and many, the variants in turn
//! within each round. The program first checks that the variants agree: the same pattern as
//! CasADi's and the values to 1e-12 relative.
//!
//! `cargo build --release -p dynsurf && cargo bench -p dynsurf-tests --bench casadi`. It needs
//! `python3` with `casadi` and the study's scripts in `../shared/anchors` beside the
//! repository (or `DYNSURF_ANCHORS=DIR`); without them it prints why it skips and exits 0, and
//! without the release binary it skips the generation part. Without `--bench` (as `cargo test
//! --all-targets` runs it) it does nothing.

use dynsurf_codegen::COptions;
use dynsurf_tests::{MODEL, ROOT, UNIT_STREAM, chain_model, fresh_dir, median, write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Times the chain's J: `rounds` rounds of `calls` calls of each variant; prints the median
/// nanoseconds per call of each, then the check of the values. `@N@` is N.
const CHAIN_DRIVER: &str = r#"
#![allow(dead_code, non_snake_case, clippy::all)]
mod gen { include!("chain@N@.rs"); }
use std::hint::black_box;
use std::time::Instant;

const POINTS: usize = 1000;

extern "C" {
    fn chain@N@_jac_sparse(x: *const f64, u: *const f64, p: *const f64, out: *mut f64);
    fn chain@N@_jac(x: *const f64, u: *const f64, p: *const f64, out: *mut f64);
    fn cas@N@_jac(arg: *const *const f64, res: *const *mut f64, iw: *mut i64, w: *mut f64, mem: i32) -> i32;
    fn cas@N@_jac_sparsity_out(i: i64) -> *const i64;
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (rounds, calls) = (args[0], args[1]);
    // The same points for every variant: a fixed linear congruential stream in -1..1.
    let mut unit = unit_stream();
    let mut next = || unit() * 2.0 - 1.0;
    let xs: Vec<[f64; gen::NX]> = (0..POINTS).map(|_| core::array::from_fn(|_| next())).collect();
    let us: Vec<[f64; gen::NU]> = (0..POINTS).map(|_| core::array::from_fn(|_| next())).collect();
    let p = gen::Params::NOMINAL;
    let pv = p.values();
    let mut out = vec![0.0f64; gen::NX * (gen::NX + gen::NU)];
    let cas = |x: &[f64], u: &[f64], out: &mut [f64]| {
        let arg = [x.as_ptr(), u.as_ptr(), pv.as_ptr()];
        let res = [out.as_mut_ptr()];
        unsafe { cas@N@_jac(arg.as_ptr(), res.as_ptr(), std::ptr::null_mut(), std::ptr::null_mut(), 0) }
    };

    // The checks: CasADi's pattern is dynsurf's, and the values agree.
    let sp = unsafe { cas@N@_jac_sparsity_out(0) };
    let (nrow, ncol) = unsafe { (*sp as usize, *sp.add(1) as usize) };
    let colptr: Vec<usize> = (0..=ncol).map(|j| unsafe { *sp.add(2 + j) as usize }).collect();
    let nnz = colptr[ncol];
    let rowind: Vec<usize> = (0..nnz).map(|k| unsafe { *sp.add(3 + ncol + k) as usize }).collect();
    let same = (nrow, ncol) == (gen::NX, gen::NX + gen::NU) && colptr[..] == gen::JAC_COLPTR[..] && rowind[..] == gen::JAC_ROWIND[..];
    let mut worst: f64 = 0.0;
    let mut c_worst: f64 = 0.0;
    for i in 0..POINTS {
        let r = gen::jac_sparse(&xs[i], &us[i], &p);
        cas(&xs[i], &us[i], &mut out);
        for k in 0..nnz.min(r.len()) {
            worst = worst.max((r[k] - out[k]).abs() / r[k].abs().max(1.0));
        }
        unsafe { chain@N@_jac_sparse(xs[i].as_ptr(), us[i].as_ptr(), pv.as_ptr(), out.as_mut_ptr()) };
        for k in 0..r.len() {
            c_worst = c_worst.max((r[k] - out[k]).abs());
        }
    }
    println!("check pattern_equal={same} nnz_casadi={nnz} nnz_dynsurf={} max_rel_diff_casadi={worst:e} max_abs_diff_c={c_worst:e}", gen::JAC_NNZ);

    let mut times = vec![Vec::new(); 5];
    let mut sum = 0.0;
    for _ in 0..rounds {
        let t = Instant::now();
        for i in 0..calls {
            let v = gen::jac_sparse(black_box(&xs[i % POINTS]), black_box(&us[i % POINTS]), black_box(&p));
            sum += black_box(&v)[0];
        }
        times[0].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            let v = gen::jac(black_box(&xs[i % POINTS]), black_box(&us[i % POINTS]), black_box(&p));
            sum += black_box(&v)[0][0];
        }
        times[1].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            unsafe { chain@N@_jac_sparse(xs[i % POINTS].as_ptr(), us[i % POINTS].as_ptr(), pv.as_ptr(), out.as_mut_ptr()) };
            sum += black_box(&out)[0];
        }
        times[2].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            unsafe { chain@N@_jac(xs[i % POINTS].as_ptr(), us[i % POINTS].as_ptr(), pv.as_ptr(), out.as_mut_ptr()) };
            sum += black_box(&out)[0];
        }
        times[3].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            cas(&xs[i % POINTS], &us[i % POINTS], &mut out);
            sum += black_box(&out)[0];
        }
        times[4].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
    }
    for mut t in times {
        t.sort_by(f64::total_cmp);
        print!("{:.2} ", t[t.len() / 2]);
    }
    println!();
    println!("checksum {sum:?}");
}
"#;

/// Times f and G of the winged cone, as [`CHAIN_DRIVER`] the chain's J.
const FG_DRIVER: &str = r#"
#![allow(dead_code, non_snake_case, clippy::all)]
mod gen { include!("winged_cone.rs"); }
use std::hint::black_box;
use std::time::Instant;

const POINTS: usize = 1000;

extern "C" {
    fn winged_cone_f_g(x: *const f64, p: *const f64, f: *mut f64, g: *mut f64);
    fn fG(arg: *const *const f64, res: *const *mut f64, iw: *mut i64, w: *mut f64, mem: i32) -> i32;
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (rounds, calls) = (args[0], args[1]);
    // Points of the envelope, from a fixed linear congruential stream.
    let mut next = unit_stream();
    let xs: Vec<[f64; gen::NX]> = (0..POINTS)
        .map(|_| core::array::from_fn(|i| gen::X_MIN[i] + next() * (gen::X_MAX[i] - gen::X_MIN[i])))
        .collect();
    let p = gen::Params::NOMINAL;
    let pv = p.values();
    // CasADi's work arrays, larger than its fG_SZ_IW and fG_SZ_W.
    let mut iw = vec![0i64; 1000];
    let mut w = vec![0.0f64; 100000];
    let (mut f, mut g) = ([0.0f64; 2], [0.0f64; 4]);
    let mut cas = |x: &[f64], f: &mut [f64; 2], g: &mut [f64; 4]| {
        let arg = [x.as_ptr()];
        let res = [f.as_mut_ptr(), g.as_mut_ptr()];
        unsafe { fG(arg.as_ptr(), res.as_ptr(), iw.as_mut_ptr(), w.as_mut_ptr(), 0) }
    };

    // The check: CasADi's G is column-major, dynsurf's row-major.
    let mut worst: f64 = 0.0;
    let mut c_worst: f64 = 0.0;
    for x in &xs {
        let (rf, rg) = gen::f_g(x, &p);
        cas(x, &mut f, &mut g);
        let theirs = [f[0], f[1], g[0], g[2], g[1], g[3]];
        let ours = [rf[0], rf[1], rg[0][0], rg[0][1], rg[1][0], rg[1][1]];
        for (a, b) in ours.iter().zip(theirs) {
            worst = worst.max((a - b).abs() / a.abs().max(1e-300));
        }
        unsafe { winged_cone_f_g(x.as_ptr(), pv.as_ptr(), f.as_mut_ptr(), g.as_mut_ptr()) };
        let c = [f[0], f[1], g[0], g[1], g[2], g[3]];
        for (a, b) in ours.iter().zip(c) {
            c_worst = c_worst.max((a - b).abs() / a.abs().max(1e-300));
        }
    }
    println!("check max_rel_diff_casadi={worst:e} max_rel_diff_c={c_worst:e}");

    let mut times = vec![Vec::new(); 3];
    let mut sum = 0.0;
    for _ in 0..rounds {
        let t = Instant::now();
        for i in 0..calls {
            let (f, g) = gen::f_g(black_box(&xs[i % POINTS]), black_box(&p));
            sum += black_box(f)[0] + black_box(g)[0][0];
        }
        times[0].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            unsafe { winged_cone_f_g(xs[i % POINTS].as_ptr(), pv.as_ptr(), f.as_mut_ptr(), g.as_mut_ptr()) };
            sum += black_box(&f)[0] + black_box(&g)[0];
        }
        times[1].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        let t = Instant::now();
        for i in 0..calls {
            cas(&xs[i % POINTS], &mut f, &mut g);
            sum += black_box(&f)[0] + black_box(&g)[0];
        }
        times[2].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
    }
    for mut t in times {
        t.sort_by(f64::total_cmp);
        print!("{:.2} ", t[t.len() / 2]);
    }
    println!();
    println!("checksum {sum:?}");
}
"#;

/// The C compiler's flags, for CasADi's C and dynsurf's alike.
const CFLAGS: [&str; 2] = ["-O3", "-ffp-contract=off"];

/// Runs a command; its standard output, or why it failed.
fn output(cmd: &mut Command) -> Result<String, String> {
    match cmd.output() {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).into_owned()),
        Ok(o) => Err(format!(
            "{:?} failed ({}): {}",
            cmd,
            o.status,
            String::from_utf8_lossy(&o.stderr)
        )),
        Err(e) => Err(format!("cannot run {cmd:?}: {e}")),
    }
}

fn must(cmd: &mut Command) -> String {
    output(cmd).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs Python code with the anchors' folder on its path.
fn python(anchors: &Path, code: &str) -> Result<String, String> {
    let code = format!(
        "import sys\nsys.path.insert(0, {:?})\n{code}",
        anchors.display()
    );
    output(Command::new("python3").arg("-c").arg(code))
}

/// Compiles C sources into the static library `dir/lib<name>.a`.
fn c_library(dir: &Path, name: &str, sources: &[PathBuf]) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut objects = Vec::new();
    for s in sources {
        let o = s.with_extension("o");
        must(
            Command::new(&cc)
                .args(CFLAGS)
                .arg(format!("-I{}", dir.display()))
                .arg("-c")
                .arg(s)
                .arg("-o")
                .arg(&o),
        );
        objects.push(o);
    }
    let lib = dir.join(format!("lib{name}.a"));
    let _ = std::fs::remove_file(&lib);
    must(Command::new("ar").arg("rcs").arg(&lib).args(&objects));
}

/// Compiles the driver `main.rs` of `dir` against `lib<lib>.a`, runs it; its output.
fn drive(dir: &Path, driver: &str, lib: &str, rounds: usize, calls: usize) -> String {
    let main = write(dir, "main.rs", &format!("{driver}{UNIT_STREAM}"));
    let exe = dir.join("driver");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    must(
        Command::new(rustc)
            .args(["--edition", "2021", "-C", "opt-level=3", "-L"])
            .arg(dir)
            .args(["-l", &format!("static={lib}"), "-l", "dylib=m", "-o"])
            .arg(&exe)
            .arg(&main),
    );
    must(Command::new(&exe).args([rounds.to_string(), calls.to_string()]))
}

/// The `check` line and the medians of a driver's output.
fn parse(out: &str) -> (String, Vec<f64>) {
    let check = out
        .lines()
        .find_map(|l| l.strip_prefix("check "))
        .unwrap_or("(no check line)")
        .to_string();
    let times = out
        .lines()
        .find(|l| !l.starts_with("check") && !l.starts_with("checksum"))
        .map(|l| {
            l.split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    (check, times)
}

fn chain(anchors: &Path, base: &Path, n: usize) {
    let dir = base.join(format!("chain{n}"));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let src = chain_model(n);
    let name = format!("chain{n}.rs");
    let rust = dynsurf_codegen::generate_str(&src, &name).unwrap_or_else(|e| panic!("{e}"));
    write(&dir, &name, &rust.code);
    let c = dynsurf_codegen::generate_c_str(&src, &name, &COptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    write(&dir, &c.header_name, &c.header);
    let ours = write(&dir, &format!("chain{n}.c"), &c.source);
    let theirs = dir.join(format!("cas{n}.c"));
    let seconds = python(
        anchors,
        &format!(
            "import chain\nt, _ = chain.casadi_generate({n}, {:?})\nprint(t)",
            theirs.display()
        ),
    )
    .unwrap_or_else(|e| panic!("CasADi's C of the chain: {e}"));
    c_library(&dir, "cside", &[ours, theirs]);
    let k = rust
        .functions
        .iter()
        .position(|f| f.name == "jac")
        .expect("the chain has jac");
    let s = rust.functions[k].sparsity.clone().expect("a pattern");
    // About 0.1 ms a variant a round.
    let calls = (100_000 / (s.rows * s.cols + 50)).max(5);
    let out = drive(
        &dir,
        &CHAIN_DRIVER.replace("@N@", &n.to_string()),
        "cside",
        301,
        calls,
    );
    let (check, t) = parse(&out);
    assert_eq!(t.len(), 5, "{out}");
    println!(
        "\nJ of the chain, N = {n} ({} x {}, {} nonzeros of {} entries; dynsurf {} operations); CasADi generated it in {:.2} s",
        s.rows,
        s.cols,
        s.nnz(),
        s.rows * s.cols,
        rust.operations[k].total(),
        seconds.trim().parse::<f64>().unwrap_or(f64::NAN)
    );
    println!("  {check}");
    println!("  301 rounds x {calls} calls, ns per call (median) and ratio to CasADi's sparse C:");
    let rows = [
        "dynsurf Rust jac_sparse",
        "dynsurf Rust jac (dense)",
        "dynsurf C jac_sparse",
        "dynsurf C jac (dense)",
        "CasADi C (sparse)",
    ];
    for (name, v) in rows.iter().zip(&t) {
        println!("  | {name:<26} | {v:>9.1} | {:.2}x |", v / t[4]);
    }
    println!(
        "  dynsurf C / dynsurf Rust: sparse {:.2}x, dense {:.2}x",
        t[2] / t[0],
        t[3] / t[1]
    );
}

fn winged_cone(anchors: &Path, base: &Path) {
    let dir = base.join("winged_cone");
    let fg = dir.join("fg");
    std::fs::create_dir_all(&fg).unwrap_or_else(|e| panic!("{}: {e}", fg.display()));
    let rust = dynsurf_codegen::generate_file(MODEL).unwrap_or_else(|e| panic!("{e}"));
    write(&dir, "winged_cone.rs", &rust.code);
    let ours = dynsurf_tests::generate_c(&dir, &COptions::default());
    let k = ours
        .functions
        .iter()
        .position(|f| f.name == "f_g")
        .expect("the winged cone has f_g");
    // The anchor as it is, its output folder in target/: it generates fG.c, then compiles
    // and times it in its own loop at the trim point (printed as it says).
    let anchor = python(
        anchors,
        &format!(
            "import tempfile\ntempfile.mkdtemp = lambda: {:?}\nimport casadi_fg\ncasadi_fg.casadi_anchor([{:?}, {:?}])",
            fg.display(),
            CFLAGS[0],
            CFLAGS[1]
        ),
    )
    .unwrap_or_else(|e| panic!("CasADi's C of f and G: {e}"));
    c_library(&dir, "cside", &[dir.join("winged_cone.c"), fg.join("fG.c")]);
    let out = drive(&dir, FG_DRIVER, "cside", 301, 1000);
    let (check, t) = parse(&out);
    assert_eq!(t.len(), 3, "{out}");
    println!(
        "\nf and G of the winged cone over 1000 envelope points (dynsurf {} operations)",
        ours.operations[k].total()
    );
    for line in anchor.lines() {
        println!("  anchor: {line}");
    }
    println!("  {check}");
    println!("  301 rounds x 1000 calls, ns per call (median) and ratio to CasADi's C:");
    for (name, v) in ["dynsurf Rust f_g", "dynsurf C f_g", "CasADi C fG"]
        .iter()
        .zip(&t)
    {
        println!("  | {name:<26} | {v:>9.1} | {:.2}x |", v / t[2]);
    }
}

fn generation(anchors: &Path, base: &Path) {
    // The release binary beside this bench's folder (target/release/deps/..).
    let exe = std::env::current_exe()
        .ok()
        .and_then(|e| Some(e.parent()?.parent()?.join("dynsurf")))
        .filter(|p| p.is_file());
    let Some(exe) = exe else {
        println!(
            "\ngeneration: skipped, no release `dynsurf` binary beside this bench (run `cargo build --release -p dynsurf` first)"
        );
        return;
    };
    let dir = base.join("generation");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let model = write(&dir, "chain32.rs", &chain_model(32));
    let (mut rust, mut c, mut cas) = (Vec::new(), Vec::new(), Vec::new());
    let rounds = 7;
    for _ in 0..rounds {
        for (lang, out, times) in [("rust", "out.rs", &mut rust), ("c", "out.c", &mut c)] {
            let t = Instant::now();
            must(
                Command::new(&exe)
                    .arg("generate")
                    .arg(&model)
                    .args(["--lang", lang, "-o"])
                    .arg(dir.join(out)),
            );
            times.push(t.elapsed().as_secs_f64());
        }
        let s = python(
            anchors,
            &format!(
                "import chain\nt, _ = chain.casadi_generate(32, {:?})\nprint(t)",
                dir.join("cas32.c").display()
            ),
        )
        .unwrap_or_else(|e| panic!("CasADi's generation: {e}"));
        cas.push(s.trim().parse::<f64>().unwrap_or(f64::NAN));
    }
    let (r, c, k) = (median(rust), median(c), median(cas));
    println!(
        "\ngeneration of the N = 32 chain (dynamics, jac, hess), median of {rounds} interleaved rounds:"
    );
    println!(
        "  | dynsurf generate (Rust), whole process | {:>8.1} ms | {:.2}x |",
        r * 1e3,
        r / k
    );
    println!(
        "  | dynsurf generate --lang c, whole process | {:>8.1} ms | {:.2}x |",
        c * 1e3,
        c / k
    );
    println!(
        "  | CasADi derive + codegen, in process | {:>8.1} ms | 1.00x |",
        k * 1e3
    );
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        println!(
            "casadi: nothing to do without --bench (`cargo bench -p dynsurf-tests --bench casadi`)"
        );
        return;
    }
    let anchors = std::env::var_os("DYNSURF_ANCHORS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(ROOT).join("../shared/anchors"));
    if !anchors.join("chain.py").is_file() || !anchors.join("casadi_fg.py").is_file() {
        println!(
            "casadi: skipped, no chain.py and casadi_fg.py in {} (set DYNSURF_ANCHORS to their folder)",
            anchors.display()
        );
        return;
    }
    let version = match python(&anchors, "import casadi\nprint(casadi.__version__)") {
        Ok(v) => v.trim().to_string(),
        Err(e) => {
            println!("casadi: skipped, python3 with casadi is needed ({e})");
            return;
        }
    };
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let cc_version = output(Command::new(&cc).arg("--version"))
        .ok()
        .and_then(|v| v.lines().next().map(str::to_string))
        .unwrap_or_default();
    println!(
        "dynsurf against CasADi {version}: C by `{cc} {}` ({cc_version}), Rust by `rustc -C opt-level=3`, default target",
        CFLAGS.join(" ")
    );
    let base = fresh_dir(env!("CARGO_TARGET_TMPDIR"), "bench_casadi");
    for n in [4, 64] {
        chain(&anchors, &base, n);
    }
    winged_cone(&anchors, &base);
    generation(&anchors, &base);
}
