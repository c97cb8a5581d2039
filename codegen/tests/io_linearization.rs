//! Input-output linearization on outputs with a direct input term (relative degree 0) and
//! on models with an equation that is not affine in the inputs but that the outputs' derivatives
//! never reach: the values of f and G against derivations by hand.

use dynsurf_codegen::eval::evaluate;
use dynsurf_codegen::{Generated, generate_str};

fn generate(src: &str) -> Generated {
    match generate_str(src, "m.rs") {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    }
}

/// The values of every block of function `name` at the nominal point with `x` and `u` set.
fn values(g: &Generated, name: &str, x: &[f64], u: &[f64]) -> Vec<Vec<f64>> {
    let mut at = g.model.nominal_point();
    at.x = x.to_vec();
    at.u = u.to_vec();
    let Some(f) = g.functions.iter().find(|f| f.name == name) else {
        panic!("no function `{name}`");
    };
    f.blocks
        .iter()
        .map(|b| evaluate(&g.model.graph, &b.nodes, &at))
        .collect()
}

const LAG: &str = r#"model! {
    name = lag;
    /// a
    state a: "1" = 0.0;
    /// b
    state b: "1" = 0.0;
    /// w
    input w: "1" = 0.0;
    /// v
    input v: "1" = 0.0;
    /// time constant
    param tc: "s" = 0.5;
    der a = (w - a) / tc;
    der b = a * v;
    /// the lag plus a command
    output y: "1" = a + 3.0 * w * b;
    /// the lag's rate
    output rate: "1" = der(a);
    /// b
    output z: "1" = b;
    /// y
    fn f_g = io_linearization([y], [0]);
    /// mixed
    fn mixed = io_linearization([rate, z], [0, 1]);
}"#;

#[test]
fn an_output_with_an_input_term_is_f_plus_g_u_itself() {
    let g = generate(LAG);
    let (a, b) = (0.3, -0.7);
    // y = a + 3 b w: f = a, G = [3 b, 0].
    let v = values(&g, "f_g", &[a, b], &[0.9, 0.4]);
    assert_eq!(v, vec![vec![a], vec![3.0 * b, 0.0]]);
    // rate = (w - a) / tc: f = -a / tc, G = [1 / tc, 0]; z' = a v: f = 0, G = [0, a].
    let v = values(&g, "mixed", &[a, b], &[0.9, 0.4]);
    assert_eq!(v, vec![vec![-a / 0.5, 0.0], vec![1.0 / 0.5, 0.0, 0.0, a]]);
    // No coordinates to transform for relative degree 0, and unequal degrees have none.
    assert!(g.functions.iter().all(|f| !f.name.ends_with("_transform")));
    assert!(
        g.code
            .contains("pub fn f_g(x: &[f64; NX], p: &Params) -> ([f64; 1], [[f64; 2]; 1])")
    );
}

/// A rocket whose mass flow is the norm of the thrust: the position's derivatives never
/// reach the mass equation below the relative degree, so its linearization exists.
const ROCKET: &str = r#"model! {
    name = rocket;
    /// position
    state px: "m" = 0.0;
    /// velocity
    state vx: "m/s" = 0.0;
    /// mass
    state mass: "kg" = 1.0;
    /// thrust
    input tx: "N" = 0.0;
    /// thrust
    input tz: "N" = 0.0;
    /// exhaust velocity
    param ve: "m/s" = 3000.0;
    der px = vx;
    der vx = tx / mass;
    der mass = -(tx.powi(2) + tz.powi(2)).sqrt() / ve;
    /// position
    output y: "m" = px;
    /// velocity
    output yv: "m/s" = vx;
    /// f and G
    fn f_g = io_linearization([y], [2]);
    /// of the velocity
    fn f_g_v = io_linearization([yv], [1]);
}"#;

#[test]
fn an_equation_the_derivatives_do_not_reach_need_not_be_affine() {
    let g = generate(ROCKET);
    let m = 1500.0;
    let v = values(&g, "f_g", &[1.0, 2.0, m], &[0.0, 0.0]);
    assert_eq!(v, vec![vec![0.0], vec![1.0 / m, 0.0]]);
    let v = values(&g, "f_g_v", &[1.0, 2.0, m], &[0.0, 0.0]);
    assert_eq!(v, vec![vec![0.0], vec![1.0 / m, 0.0]]);
    // The third derivative reaches the mass equation.
    let src = ROCKET
        .replace("[y], [2]", "[y], [3]")
        .replace("der vx = tx / mass;", "der vx = 1.0 / mass;");
    match generate_str(&src, "m.rs") {
        Ok(_) => panic!("accepted"),
        Err(e) => assert_eq!(
            e.to_string(),
            "m.rs:23:32: the equation of `mass` is not affine in the inputs and the derivatives of `y` reach it, so y^(r) = f + G u does not hold"
        ),
    }
}
