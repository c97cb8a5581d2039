//! A model's control facts (`control KEY = VALUE;`): defaults, what a line changes, every
//! bad line's exact error, and when the controllers can run a model (`controller_plan`).

use dynsurf_codegen::{ControlFacts, controller_plan, parse_str};

/// Two carts on springs, each pushed by its own force: outputs the positions, relative
/// degree 2. Tests append `control` lines.
const BASE: &str = r#"model! {
    name = carts;
    /// Cart 1 position
    state p1: "m" = 0.0 in -1.0..1.0;
    /// Cart 2 position
    state p2: "m" = 0.0 in -1.0..1.0;
    /// Cart 1 speed
    state v1: "m/s" = 0.0;
    /// Cart 2 speed
    state v2: "m/s" = 0.0 in -2.0..2.0;
    /// Force on cart 1
    input f1: "N" = 0.0 in -5.0..5.0;
    /// Force on cart 2
    input f2: "N" = 0.0 in -5.0..5.0;
    /// Mass
    param m: "kg" = 1.0;
    /// Spring constant
    param c: "N/m" = 2.0;
    der p1 = v1;
    der p2 = v2;
    der v1 = (f1 - c * (p1 - p2)) / m;
    der v2 = (f2 - c * (p2 - p1)) / m;
    /// y1
    output y1: "m" = p1;
    /// y2
    output y2: "m" = p2;
    fn field = vector_field();
    fn jac = jacobian(vector_field, [x, u]);
    fn f_g = io_linearization([y1, y2], [2, 2]);
}
"#;

fn with(lines: &str) -> String {
    format!("{}\n{lines}\n}}", BASE.trim_end().trim_end_matches('}'))
}

fn facts(src: &str) -> ControlFacts {
    parse_str(src, "m.rs").expect("valid").control
}

#[track_caller]
fn check(lines: &str, expect: &str) {
    match parse_str(&with(lines), "m.rs") {
        Ok(_) => panic!("expected `{expect}`, the model was accepted"),
        Err(e) => assert_eq!(e.to_string(), expect),
    }
}

#[test]
fn without_control_lines_every_fact_takes_its_default() {
    let f = facts(BASE);
    // The inputs, solved from the derivatives that depend on them.
    assert_eq!(f.trim_unknowns, [4, 5]);
    assert_eq!(f.trim_balance, [2, 3]);
    let inf = f64::INFINITY;
    assert_eq!(
        f.limits,
        [(-1.0, 1.0), (-1.0, 1.0), (-inf, inf), (-2.0, 2.0)]
    );
    assert!(f.spread.is_empty());
    assert_eq!(f.disturbance, 0);
    let plan = controller_plan(&parse_str(BASE, "m.rs").expect("valid")).expect("controlled");
    assert_eq!(
        (
            plan.vector_field.as_str(),
            plan.jacobian.as_str(),
            plan.io_linearization.as_str(),
            plan.relative_degree
        ),
        ("field", "jac", "f_g", 2)
    );
}

#[test]
fn each_line_sets_its_fact() {
    let f = facts(&with(
        "    control trim_unknowns = [f1, p2];\n    control trim_balance = [v1, v2];\n    \
         control limits = [v1 = -pi..2.0 * pi];\n    control spread = [c = 0.2, m = 0.1];\n    \
         control disturbance = f2;",
    ));
    assert_eq!(f.trim_unknowns, [4, 1]);
    assert_eq!(f.trim_balance, [2, 3]);
    let pi = std::f64::consts::PI;
    assert_eq!(f.limits[2], (-pi, 2.0 * pi));
    assert_eq!(f.limits[0], (-1.0, 1.0));
    assert_eq!(f.spread, [(1, 0.2), (0, 0.1)]);
    assert_eq!(f.disturbance, 1);
}

#[test]
fn bad_lines_name_the_place_and_the_fix() {
    check(
        "    control trim = [f1];",
        "m.rs:31:13: `control trim` is not a control fact (the facts: trim_unknowns, trim_balance, limits, spread, disturbance, step, bandwidth, network)",
    );
    check(
        "    control disturbance = f1;\n    control disturbance = f2;",
        "m.rs:32:13: `control disturbance` is given twice (first at line 31)",
    );
    check(
        "    control trim_unknowns = [f1, v9];",
        "m.rs:31:34: `control trim_unknowns`: `v9` is not a state or an input",
    );
    check(
        "    control trim_unknowns = [f1, f1];",
        "m.rs:31:34: `control trim_unknowns` names `f1` twice",
    );
    check(
        "    control trim_unknowns = [f1, f2];\n    control trim_balance = [v1];",
        "m.rs:32:28: `control trim_balance` names 1 derivative(s) but `control trim_unknowns` 2 unknown(s): a trim solves as many equations as unknowns",
    );
    check(
        "    control trim_balance = [f1];",
        "m.rs:31:29: `control trim_balance`: `f1` is not a state",
    );
    check(
        "    control limits = [v1 = 2.0..1.0];",
        "m.rs:31:28: `control limits`: the limits of `v1` are empty (2 >= 1)",
    );
    check(
        "    control limits = [v1 = 2.0];",
        "m.rs:31:28: `control limits`: the limits of `v1` are a range `lo..hi`",
    );
    check(
        "    control limits = v1;",
        "m.rs:31:22: `control limits` takes a list `[dq1 = -10.0..10.0]`",
    );
    check(
        "    control limits = [v1 = -p1..1.0];",
        "m.rs:31:28: a control fact's number is a constant expression (numbers, constants, `pi`, `e`)",
    );
    check(
        "    control spread = [k = 0.1];",
        "m.rs:31:23: `control spread`: `k` is not a parameter",
    );
    check(
        "    control spread = [m = 1.5];",
        "m.rs:31:27: `control spread`: the width of `m` is 1.5; a scale factor uniform on [1 - w, 1 + w] needs 0 < w < 1",
    );
    check(
        "    control spread = [m = 0.1, m = 0.2];",
        "m.rs:31:32: `control spread`: `m` is given twice",
    );
    check(
        "    control disturbance = p1;",
        "m.rs:31:27: `control disturbance`: `p1` is not an input",
    );
    check(
        "    control disturbance = [f1, f2];",
        "m.rs:31:27: `control disturbance` names one input",
    );
}

#[test]
fn the_plan_says_why_the_controllers_cannot_run_a_model() {
    let why = |src: String| {
        controller_plan(&parse_str(&src, "m.rs").expect("valid")).expect_err("not controlled")
    };
    assert_eq!(
        why(BASE.replace("    fn f_g = io_linearization([y1, y2], [2, 2]);\n", "")),
        "it declares no `io_linearization` function"
    );
    assert_eq!(
        why(BASE.replace("    fn jac = jacobian(vector_field, [x, u]);\n", "")),
        "it declares no Jacobian of the vector field over `[x, u]` (`fn j = jacobian(vector_field, [x, u]);`)"
    );
    assert_eq!(
        why(BASE.replace("    fn field = vector_field();\n", "")),
        "it declares no `vector_field()` function"
    );
    assert_eq!(
        why(BASE.replace(
            "io_linearization([y1, y2], [2, 2])",
            "io_linearization([y1], [2])"
        )),
        "its io_linearization `f_g` has 1 output(s); the controllers take 2"
    );
    // One input moved into the equations: the trim's default no longer squares.
    assert_eq!(
        why(with("    control trim_unknowns = [f1, f2, p1];")),
        "its trim is not square: 3 unknown(s) [f1, f2, p1] and 2 balanced derivative(s) [v1, v2]; declare `control trim_unknowns` and `control trim_balance`"
    );
}

#[test]
fn the_step_scenario_facts_default_to_a_tenth_of_the_envelope() {
    let f = facts(BASE);
    assert_eq!((f.step, f.bandwidth), (vec![0.2, 0.2], 1.0));
    let f = facts(&with(
        "    control step = [y2 = -0.4];\n    control bandwidth = 2.0;",
    ));
    assert_eq!((f.step, f.bandwidth), (vec![0.2, -0.4], 2.0));
    check(
        "    control step = [p1 = 0.1];",
        "m.rs:31:21: `control step`: `p1` is not an output",
    );
    check(
        "    control bandwidth = -1.0;",
        "m.rs:31:25: `control bandwidth` is -1; a bandwidth is a positive number of rad/s",
    );
}

#[test]
fn the_network_line_names_two_states() {
    assert_eq!(facts(BASE).network, None);
    assert_eq!(
        facts(&with("    control network = [v2, p1];")).network,
        Some([3, 0])
    );
    check(
        "    control network = [v1];",
        "m.rs:31:23: `control network` names two states: `[a, b]`",
    );
    check(
        "    control network = [v1, f1];",
        "m.rs:31:28: `control network`: `f1` is not a state",
    );
    check(
        "    control network = [v1, v1];",
        "m.rs:31:28: `control network` names `v1` twice",
    );
}
