//! Times whole generations of the winged cone (a profiling aid; the benchmark is in benches/).
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let src = include_str!("../../generated/models/winged_cone.rs");
    for _ in 0..n {
        let t = std::time::Instant::now();
        let g = dynsurf_codegen::generate_str(src, "w.rs").map(|g| g.code.len());
        println!("generate {:?} ({:?} bytes)", t.elapsed(), g.ok());
    }
}
