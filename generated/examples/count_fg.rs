//! Calls `f_g` a given number of times (for instruction counting under callgrind).
use dynsurf_generated::winged_cone::{self as wc, Params};
use std::hint::black_box;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1000);
    let p = Params::default();
    let mut x = wc::X_NOMINAL;
    let mut acc = 0.0;
    for i in 0..n {
        x[0] = 15060.0 + 1e-9 * i as f64;
        let (f, g) = wc::f_g(black_box(&x), black_box(&p));
        acc += f[0] + g[0][0];
    }
    println!("{acc}");
}
