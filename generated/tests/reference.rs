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
    let g_ref = [
        [682.413495083, -157.399033194],
        [21.3164505426, 2197.14854888],
    ];
    for i in 0..2 {
        assert!(
            rel(f[i], f_ref[i]) < 1e-9,
            "f[{i}] = {} vs {}",
            f[i],
            f_ref[i]
        );
        for j in 0..2 {
            assert!(
                rel(g[i][j], g_ref[i][j]) < 1e-9,
                "G[{i}][{j}] = {} vs {}",
                g[i][j],
                g_ref[i][j]
            );
        }
    }
}

/// Newton's method on (V', gamma', q') = 0 for (alpha, beta, delta_e) with beta_c = beta,
/// using the generated Jacobian.
fn trim(v: f64, h: f64) -> ([f64; 7], [f64; 2]) {
    let p = Params::default();
    let (mut alpha, mut beta, mut de) = (0.03, 0.2, 0.0);
    for _ in 0..50 {
        let x = [v, 0.0, h, alpha, 0.0, beta, 0.0];
        let u = [beta, de];
        let dx = wc::dynamics(&x, &u, &p);
        let j = wc::dynamics_jacobian(&x, &u, &p);
        // Residual rows V', gamma', q'; unknowns alpha (col 3), beta (col 5 plus beta_c col 7), delta_e (col 8).
        let rows = [0, 1, 4];
        let r = rows.map(|i| dx[i]);
        let m = rows.map(|i| [j[i][3], j[i][5] + j[i][7], j[i][8]]);
        let step = solve3(m, r);
        alpha -= step[0];
        beta -= step[1];
        de -= step[2];
        if step.iter().all(|s| s.abs() < 1e-15) {
            break;
        }
    }
    ([v, 0.0, h, alpha, 0.0, beta, 0.0], [beta, de])
}

fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = r[i];
        }
        *o = det(a) / d;
    }
    out
}

#[test]
fn trim_matches_the_reference_and_the_field_vanishes() {
    let (x, u) = trim(15060.0, 110000.0);
    assert!((x[3] - 0.0312267).abs() < 5e-8, "alpha {}", x[3]);
    assert!((x[5] - 0.176188).abs() < 5e-7, "beta {}", x[5]);
    assert!((u[1] - -0.0069454).abs() < 5e-8, "delta_e {}", u[1]);
    let p = Params::default();
    let dx = wc::dynamics(&x, &u, &p);
    // Scale of each equation: the size of a leading term at trim (gravity for V' and
    // gamma', the airspeed for h', the elevator moment for q', the actuator for beta_dot').
    let g0 = p.mu / (p.R_E + x[2]).powi(2);
    let qbar = 0.5 * p.rho0 * (-x[2] / p.hs).exp() * x[0] * x[0];
    let moment = qbar * p.S * p.cbar * p.c_e * x[3].abs() / p.I_yy;
    let scale = [
        g0,
        g0 / x[0],
        x[0],
        g0 / x[0],
        moment,
        1.0,
        p.omega_n.powi(2) * x[5],
    ];
    for i in 0..7 {
        assert!(
            dx[i].abs() <= 1e-9 * scale[i],
            "{}' = {} (scale {})",
            wc::STATE_NAMES[i],
            dx[i],
            scale[i]
        );
    }
}

/// A small deterministic generator (SplitMix64), so the test needs no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[test]
fn direct_and_appendix_routes_agree_at_random_points() {
    let p = Params::default();
    let mut rng = Rng(2026);
    // The envelope of the issue: V, gamma, h, alpha, q, beta, beta_dot.
    let envelope = [
        (7000.0, 16000.0),
        (-0.05, 0.05),
        (70000.0, 135000.0),
        (-0.05, 0.15),
        (-0.1, 0.1),
        (0.05, 0.95),
        (-0.5, 0.5),
    ];
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let x = envelope.map(|(lo, hi)| rng.range(lo, hi));
        let u = [rng.range(0.05, 0.95), rng.range(-0.35, 0.35)];
        let (f1, g1) = wc::f_g(&x, &p);
        let (f2, g2) = wc::appendix_f_g(&x, &p);
        for i in 0..2 {
            // y''' = f + G u row by row, and f and G themselves.
            let y1 = f1[i] + g1[i][0] * u[0] + g1[i][1] * u[1];
            let y2 = f2[i] + g2[i][0] * u[0] + g2[i][1] * u[1];
            for (a, b) in [
                (y1, y2),
                (f1[i], f2[i]),
                (g1[i][0], g2[i][0]),
                (g1[i][1], g2[i][1]),
            ] {
                let r = rel(a, b);
                worst = worst.max(r);
                assert!(
                    r < 1e-10,
                    "routes differ at x = {x:?}: {a} vs {b} (relative {r:e})"
                );
            }
        }
    }
    eprintln!("worst relative difference between the routes: {worst:e}");
}
