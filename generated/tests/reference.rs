//! The generated winged cone against the independent reference values of DESIGN.md section 1.

use dynsurf_generated::winged_cone::{self as wc, Params};

const TRIM_X: [f64; 7] = [15060.0, 0.0, 110000.0, 0.0312267, 0.0, 0.176188, 0.0];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn f_and_g_match_the_reference_at_trim() {
    let (f, g) = wc::f_g(&TRIM_X, &Params::default());
    let f_ref = [-121.326268742, 11.5043814718];
    let g_ref = [[682.413495083, -157.399033194], [21.3164505426, 2197.14854888]];
    for i in 0..2 {
        assert!(rel(f[i], f_ref[i]) < 1e-9, "f[{i}] = {} vs {}", f[i], f_ref[i]);
        for j in 0..2 {
            assert!(rel(g[i][j], g_ref[i][j]) < 1e-9, "G[{i}][{j}] = {} vs {}", g[i][j], g_ref[i][j]);
        }
    }
}
