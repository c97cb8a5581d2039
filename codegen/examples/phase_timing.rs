//! Times generation of the winged cone, whole and one spec item at a time (a profiling aid;
//! the benchmark is in benches/).
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let src = include_str!("../../generated/models/winged_cone.rs");
    let items: Vec<&str> = src
        .lines()
        .filter(|l| l.trim_start().starts_with("fn "))
        .collect();
    let time = |text: &str| {
        let t = std::time::Instant::now();
        for _ in 0..n {
            let g = dynsurf_codegen::generate_str(text, "w.rs").map(|g| g.code.len());
            std::hint::black_box(g.ok());
        }
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    };
    println!("whole spec: {:.3} ms", time(src));
    let only = std::env::args().nth(2);
    let base: String = src
        .lines()
        .filter(|l| !l.trim_start().starts_with("fn "))
        .collect::<Vec<_>>()
        .join("\n");
    for item in items {
        if only.as_deref().is_some_and(|o| !item.contains(o)) {
            continue;
        }
        let one = {
            let cut = base.rfind('}').unwrap_or(base.len());
            format!("{}{item}\n{}", &base[..cut], &base[cut..])
        };
        println!("{:<70} {:.3} ms", item.trim(), time(&one));
    }
}
