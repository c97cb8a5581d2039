//! `dynsurf verify` checks the derivatives of tables and of closed-form linear solves like
//! any other: a model with a 1-D and a 2-D spline table, and the cart-pole of the language's
//! page written with its mass matrix, pass every check (finite differences and dual numbers
//! against the generator's derivatives), and a planted error in one entry is flagged.

use dynsurf_codegen::eval::{Point, evaluate};
use dynsurf_verify::{BlockShape, FunctionUnderTest, Model, Verification, VerifyOptions};
use std::sync::Arc;

const SOURCE: &str = r#"model! {
    //! A pitch model with tabulated aerodynamics.
    name = tabled;
    /// Angle of attack
    state alpha: "rad" = 0.05 in -0.1..=0.25;
    /// Pitch rate
    state q: "rad/s" = 0.0 in -0.5..=0.5;
    /// Mach number
    state mach: "1" = 2.0 in 1.2..=3.8;
    /// Elevator
    input de: "rad" = 0.0 in -0.3..=0.3;
    /// Pitch stiffness scale
    param k: "1/s^2" = 4.0;
    table cm = spline2([1.0, 2.0, 3.0, 4.0], [-0.2, 0.0, 0.1, 0.3],
        [[0.02, 0.0, -0.01, -0.05], [0.03, 0.0, -0.02, -0.07],
         [0.025, 0.0, -0.015, -0.06], [0.02, 0.0, -0.012, -0.05]], not_a_knot, clamp);
    table damping = spline([1.0, 2.0, 3.0, 4.0], [0.8, 1.0, 0.7, 0.5], natural, extrapolate);
    der alpha = q;
    der q = k * cm(mach, alpha) - damping(mach) * q + de;
    der mach = -0.1 * alpha;
    /// Pitch
    output y: "rad" = alpha;
    /// F
    fn field = vector_field();
    /// J
    fn jac = jacobian(vector_field, [x, u]);
    /// H
    fn hess = hessian(der(q), [alpha, mach]);
    /// y'' = f + G u
    fn f_g = io_linearization([y], [2]);
}"#;

/// The model of `source` with each function evaluated by the generator's interpreter of
/// its nodes.
fn model_of(source: &str) -> Model {
    let g = match dynsurf_codegen::generate_str(source, "model.rs") {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    let graph = Arc::new(g.model.graph.clone());
    let functions = g
        .functions
        .iter()
        .map(|f| {
            let nodes: Vec<_> = f.blocks.iter().flat_map(|b| b.nodes.clone()).collect();
            let graph = graph.clone();
            FunctionUnderTest {
                sparse: None,
                name: f.name.clone(),
                blocks: f.blocks.iter().map(BlockShape::from).collect(),
                eval: Arc::new(move |x: &[f64], u: &[f64], p: &[f64], out: &mut [f64]| {
                    let at = Point {
                        x: x.to_vec(),
                        u: u.to_vec(),
                        p: p.to_vec(),
                    };
                    for (o, v) in out.iter_mut().zip(evaluate(&graph, &nodes, &at)) {
                        *o = v;
                    }
                }),
            }
        })
        .collect();
    match Model::new(source, "model.rs", functions) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn model() -> Model {
    model_of(SOURCE)
}

/// The example of `solve` on the language's page.
fn cart_pole() -> Model {
    const PAGE: &str = include_str!("../../docs/model-language.md");
    let Some(block) = PAGE
        .split("```rust\n")
        .find(|b| b.contains("name = cart_pole_mass;"))
    else {
        panic!("no cart-pole example on the page");
    };
    let Some(end) = block.find("```") else {
        panic!("an unterminated example");
    };
    model_of(&block[..end])
}

fn report(model: Model) -> dynsurf_verify::Report {
    let options = VerifyOptions {
        points: 40,
        seed: 3,
        functions: Vec::new(),
        trajectory: false,
        ..VerifyOptions::default()
    };
    match Verification::new(model, options) {
        Ok(v) => v.run(),
        Err(e) => panic!("{e}"),
    }
}

fn failures(model: Model) -> Vec<(String, dynsurf_verify::CheckKind, String)> {
    report(model).failures()
}

#[test]
fn table_and_solve_derivatives_pass_verification() {
    for m in [model(), cart_pole()] {
        passes(m);
    }
}

/// Every check passes, and every entry of every function is compared somewhere.
fn passes(m: Model) {
    let r = report(m);
    assert!(r.passed, "{:?}", r.failures());
    let kinds: Vec<_> = r.checks.iter().map(|c| c.check).collect();
    assert!(kinds.contains(&dynsurf_verify::CheckKind::FiniteDifference));
    assert!(kinds.contains(&dynsurf_verify::CheckKind::Dual));
    for c in &r.checks {
        for e in &c.entries {
            assert!(e.compared > 0, "{} {} never compared", c.function, e.entry);
        }
    }
}

#[test]
fn a_wrong_table_derivative_is_flagged() {
    let mut m = model();
    // J[q'][mach]: d q' / d mach, through both tables; row 1 of 3 rows x 4 columns.
    let planted = m.map_outputs("jac", |_, out| out[6] *= 1.01);
    assert!(planted.is_ok());
    let f = failures(m);
    assert!(!f.is_empty());
    for (function, _, entry) in &f {
        assert_eq!(
            (function.as_str(), entry.as_str()),
            ("jac", "J[1][2]"),
            "{f:?}"
        );
    }
}

#[test]
fn a_wrong_solve_derivative_is_flagged() {
    let mut m = cart_pole();
    // J[omega'][theta], row 3 of 4 rows x 5 columns.
    let planted = m.map_outputs("jac", |_, out| out[16] *= 1.01);
    assert!(planted.is_ok());
    let f = failures(m);
    assert!(!f.is_empty());
    for (function, _, entry) in &f {
        assert_eq!(
            (function.as_str(), entry.as_str()),
            ("jac", "J[3][1]"),
            "{f:?}"
        );
    }
}
