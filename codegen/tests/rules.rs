//! One test per simplification rule and per differentiation rule.

use dynsurf_codegen::diff::{derivative, hessian, lie_derivative};
use dynsurf_codegen::eval::{Point, evaluate};
use dynsurf_codegen::expr::{Cmp, Func, Func2, Graph, Node, NodeId, Var};

fn setup() -> (Graph, NodeId, NodeId) {
    let mut g = Graph::default();
    let x = g.var(Var::State(0));
    let y = g.var(Var::State(1));
    (g, x, y)
}

// ---- simplifications -------------------------------------------------------------------

#[test]
fn hash_consing_shares_equal_nodes_and_orders_commutative_operands() {
    let (mut g, x, y) = setup();
    let a = g.mul(x, y);
    let b = g.mul(y, x);
    assert_eq!(a, b);
    let s1 = g.add(x, y);
    let s2 = g.add(y, x);
    assert_eq!(s1, s2);
    let n = g.len();
    let _ = g.add(x, y);
    assert_eq!(g.len(), n);
}

#[test]
fn constants_fold_when_finite() {
    let (mut g, _, _) = setup();
    let (two, three) = (g.constant(2.0), g.constant(3.0));
    let s = g.add(two, three);
    assert_eq!(g.as_const(s), Some(5.0));
    let p = g.mul(two, three);
    assert_eq!(g.as_const(p), Some(6.0));
    let e = g.unary(Func::Exp, two);
    assert_eq!(g.as_const(e), Some(2f64.exp()));
    let zero = g.constant(0.0);
    let inf = g.div(two, zero);
    assert_eq!(
        g.as_const(inf),
        None,
        "2/0 is not folded into a non-finite constant"
    );
    assert!(matches!(g.node(inf), Node::Div(..)));
}

#[test]
fn additive_identities() {
    let (mut g, x, y) = setup();
    let zero = g.constant(0.0);
    assert_eq!(g.add(x, zero), x);
    assert_eq!(g.add(zero, x), x);
    assert_eq!(g.sub(x, zero), x);
    let nx = g.neg(x);
    assert_eq!(g.sub(zero, x), nx);
    let r = g.sub(x, x);
    assert_eq!(g.as_const(r), Some(0.0));
    let ny = g.neg(y);
    let xy = g.sub(x, y);
    assert_eq!(g.add(x, ny), xy);
    let xpy = g.add(x, y);
    assert_eq!(g.sub(x, ny), xpy);
}

#[test]
fn like_terms_collect() {
    let (mut g, x, y) = setup();
    let two = g.constant(2.0);
    let twox = g.mul(two, x);
    assert_eq!(g.add(x, x), twox);
    // 2x + (y - x) = x + y
    let ymx = g.sub(y, x);
    let r = g.add(twox, ymx);
    let xpy = g.add(x, y);
    assert_eq!(r, xpy);
}

#[test]
fn common_factors_come_out_of_sums() {
    let (mut g, x, y) = setup();
    let z = g.var(Var::State(2));
    let xy = g.mul(x, y);
    let xz = g.mul(x, z);
    let s = g.add(xy, xz);
    let yz = g.add(y, z);
    let want = g.mul(x, yz);
    assert_eq!(s, want);
    let half = g.constant(0.5);
    let hy = g.mul(half, y);
    let hz = g.mul(half, z);
    let d = g.sub(hy, hz);
    let ymz = g.sub(y, z);
    let want = g.mul(half, ymz);
    assert_eq!(d, want);
}

#[test]
fn multiplicative_identities() {
    let (mut g, x, y) = setup();
    let (zero, one, m1) = (g.constant(0.0), g.constant(1.0), g.constant(-1.0));
    assert_eq!(g.mul(x, one), x);
    assert_eq!(g.mul(one, x), x);
    let r = g.mul(x, zero);
    assert_eq!(g.as_const(r), Some(0.0));
    let nx = g.neg(x);
    assert_eq!(g.mul(x, m1), nx);
    assert_eq!(g.div(x, one), x);
    // 0 / d = 0 and d / d = 1 for a divisor proven nonzero and defined (exp x > 0, 1 + y^2 > 0).
    let ex = g.unary(Func::Exp, x);
    let r = g.div(zero, ex);
    assert_eq!(g.as_const(r), Some(0.0));
    let r = g.div(ex, ex);
    assert_eq!(g.as_const(r), Some(1.0));
    let y2 = g.powi(y, 2);
    let d = g.add(one, y2);
    let r = g.div(d, d);
    assert_eq!(g.as_const(r), Some(1.0));
    // c1 (c2 x) = (c1 c2) x
    let (two, three) = (g.constant(2.0), g.constant(3.0));
    let tx = g.mul(three, x);
    let r = g.mul(two, tx);
    let six = g.constant(6.0);
    let want = g.mul(six, x);
    assert_eq!(r, want);
    // (-x) y = -(x y)
    let nxy = g.mul(nx, y);
    let xy = g.mul(x, y);
    let want = g.neg(xy);
    assert_eq!(nxy, want);
    // (-x) / y = -(x / y)
    let q = g.div(nx, y);
    let xq = g.div(x, y);
    let want = g.neg(xq);
    assert_eq!(q, want);
}

/// `x - x = 0`, `0 x = 0`, `0 / x = 0` and `x / x = 1` only where the condition is proven:
/// `x` defined (and nonzero for a divisor). A literal NaN such as `0.0 / 0.0` stays.
#[test]
fn rewrites_that_would_hide_a_nan_wait_for_a_proof() {
    let (mut g, x, y) = setup();
    let zero = g.constant(0.0);
    let at = |x: f64, y: f64| Point {
        x: vec![x, y],
        u: vec![],
        p: vec![],
    };
    let ln = g.unary(Func::Ln, y);
    let r = g.sub(ln, ln);
    assert!(g.as_const(r).is_none());
    assert!(evaluate(&g, &[r], &at(1.0, -1.0))[0].is_nan());
    let r = g.mul(zero, ln);
    assert!(g.as_const(r).is_none());
    let s = g.add(ln, x);
    let r = g.sub(s, ln);
    assert!(evaluate(&g, &[r], &at(1.0, -1.0))[0].is_nan());
    let r = g.div(x, x);
    assert!(g.as_const(r).is_none());
    let r = g.div(zero, y);
    assert!(g.as_const(r).is_none());
    let nan = g.div(zero, zero);
    assert!(evaluate(&g, &[nan], &at(1.0, 1.0))[0].is_nan());
    let inf = {
        let one = g.constant(1.0);
        g.div(one, zero)
    };
    let r = g.mul(zero, inf);
    assert!(evaluate(&g, &[r], &at(1.0, 1.0))[0].is_nan());
    // Proven: polynomials and functions defined everywhere.
    let sx = g.unary(Func::Sin, x);
    let p = g.mul(sx, y);
    let r = g.sub(p, p);
    assert_eq!(g.as_const(r), Some(0.0));
    let r = g.mul(zero, p);
    assert_eq!(g.as_const(r), Some(0.0));
    let x2 = g.powi(x, 2);
    let sq = g.unary(Func::Sqrt, x2);
    let r = g.mul(zero, sq);
    assert_eq!(g.as_const(r), Some(0.0));
    let sy = g.unary(Func::Sqrt, y);
    let r = g.mul(zero, sy);
    assert!(g.as_const(r).is_none());
    // A derivative drops a term whose tangent is zero: d(y ln x)/dy = ln x.
    let lx = g.unary(Func::Ln, x);
    let f = g.mul(y, lx);
    let d = derivative(&mut g, f, Var::State(1));
    assert_eq!(d, lx);
}

#[test]
fn negation_rules() {
    let (mut g, x, y) = setup();
    let nx = g.neg(x);
    assert_eq!(g.neg(nx), x);
    let xmy = g.sub(x, y);
    let ymx = g.sub(y, x);
    assert_eq!(g.neg(xmy), ymx);
}

#[test]
fn power_rules() {
    let (mut g, x, _) = setup();
    let r = g.powi(x, 0);
    assert_eq!(g.as_const(r), Some(1.0));
    assert_eq!(g.powi(x, 1), x);
    let x2 = g.powi(x, 2);
    assert_eq!(g.mul(x, x), x2);
    let x3 = g.powi(x, 3);
    assert_eq!(g.mul(x2, x), x3);
    let x6 = g.powi(x, 6);
    assert_eq!(g.powi(x2, 3), x6);
    let nx = g.neg(x);
    assert_eq!(g.powi(nx, 2), x2);
    let odd = g.powi(nx, 3);
    assert!(
        matches!(g.node(odd), Node::Powi(..)),
        "(-x)^3 keeps its sign"
    );
}

#[test]
fn piecewise_rules() {
    let (mut g, x, y) = setup();
    let one = g.constant(1.0);
    assert_eq!(g.select(Cmp::Lt, x, one, y, y), y);
    let (two, three) = (g.constant(2.0), g.constant(3.0));
    assert_eq!(g.select(Cmp::Lt, two, three, x, y), x);
    assert_eq!(g.select(Cmp::Ge, two, three, x, y), y);
    assert_eq!(g.binary(Func2::Min, x, x), x);
}

// ---- differentiation -------------------------------------------------------------------

/// The derivative in x at (x0, y0) against a central difference of the interpreter.
#[track_caller]
fn check_rule(build: impl Fn(&mut Graph, NodeId, NodeId) -> NodeId, x0: f64, y0: f64) {
    let (mut g, x, y) = setup();
    let e = build(&mut g, x, y);
    let d = derivative(&mut g, e, Var::State(0));
    let at = |x: f64| Point {
        x: vec![x, y0, 0.0],
        u: vec![],
        p: vec![],
    };
    let exact = evaluate(&g, &[d], &at(x0))[0];
    let h = 1e-5 * x0.abs().max(1.0);
    let f = |x: f64| evaluate(&g, &[e], &at(x))[0];
    // Five-point stencil: truncation O(h^4), about 1e-20 here; rounding about 1e-16 / h.
    let fd = (-f(x0 + 2.0 * h) + 8.0 * f(x0 + h) - 8.0 * f(x0 - h) + f(x0 - 2.0 * h)) / (12.0 * h);
    let scale = exact.abs().max(1.0);
    assert!(
        (exact - fd).abs() < 1e-9 * scale,
        "exact {exact} vs finite difference {fd}"
    );
}

#[test]
fn sum_difference_product_quotient() {
    check_rule(|g, x, y| g.add(x, y), 0.7, 1.3);
    check_rule(|g, x, y| g.sub(y, x), 0.7, 1.3);
    check_rule(
        |g, x, y| {
            let s = g.unary(Func::Sin, x);
            let sy = g.mul(s, y);
            g.mul(sy, x)
        },
        0.7,
        1.3,
    );
    check_rule(
        |g, x, y| {
            let s = g.unary(Func::Exp, x);
            let d = g.add(x, y);
            g.div(s, d)
        },
        0.7,
        1.3,
    );
    check_rule(|g, x, _| g.neg(x), 0.7, 1.3);
}

#[test]
fn integer_powers() {
    check_rule(|g, x, _| g.powi(x, 3), 0.7, 0.0);
    check_rule(|g, x, _| g.powi(x, -2), 0.7, 0.0);
}

#[test]
fn functions_of_one_argument() {
    for f in [
        Func::Sqrt,
        Func::Exp,
        Func::Ln,
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Tanh,
        Func::Abs,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Sinh,
        Func::Cosh,
        Func::Cbrt,
    ] {
        check_rule(
            |g, x, y| {
                let xy = g.mul(x, y);
                g.unary(f, xy)
            },
            0.7,
            1.3,
        );
    }
    check_rule(|g, x, _| g.unary(Func::Abs, x), -0.7, 0.0);
    check_rule(|g, x, _| g.unary(Func::Cbrt, x), -0.7, 0.0);
    check_rule(|g, x, y| g.binary(Func2::Hypot, x, y), -0.7, -1.3);
}

#[test]
fn functions_of_two_arguments() {
    for f in [
        Func2::Powf,
        Func2::Atan2,
        Func2::Min,
        Func2::Max,
        Func2::Hypot,
    ] {
        check_rule(|g, x, y| g.binary(f, x, y), 0.7, 1.3);
        check_rule(|g, x, y| g.binary(f, y, x), 0.7, 1.3);
    }
    check_rule(
        |g, x, _| {
            let k = g.constant(2.5);
            g.binary(Func2::Powf, x, k)
        },
        0.7,
        0.0,
    );
}

#[test]
fn piecewise_takes_the_branch_in_force() {
    let build = |g: &mut Graph, x: NodeId, _y: NodeId| {
        let one = g.constant(1.0);
        let a = g.powi(x, 2);
        let b = g.unary(Func::Sin, x);
        g.select(Cmp::Lt, x, one, a, b)
    };
    check_rule(build, 0.5, 0.0);
    check_rule(build, 1.5, 0.0);
    // At the boundary x = 1 the `else` branch is in force: the derivative is cos(1), the
    // right-hand one, not 2 (the left) nor an average.
    let (mut g, x, y) = setup();
    let e = build(&mut g, x, y);
    let d = derivative(&mut g, e, Var::State(0));
    let at = Point {
        x: vec![1.0, 0.0, 0.0],
        u: vec![],
        p: vec![],
    };
    assert_eq!(evaluate(&g, &[d], &at)[0], 1f64.cos());
}

#[test]
fn hessian_is_symmetric_by_construction() {
    let (mut g, x, y) = setup();
    let xy = g.mul(x, y);
    let s = g.unary(Func::Sin, xy);
    let h = hessian(&mut g, s, &[Var::State(0), Var::State(1)]);
    assert_eq!(h[0][1], h[1][0], "one node for both triangles");
    let at = Point {
        x: vec![0.3, 0.9, 0.0],
        u: vec![],
        p: vec![],
    };
    let v = evaluate(&g, &[h[0][0], h[0][1], h[1][1]], &at);
    let (a, b) = (0.3f64, 0.9f64);
    let t = a * b;
    assert!((v[0] - (-b * b * t.sin())).abs() < 1e-15);
    assert!((v[1] - (t.cos() - a * b * t.sin())).abs() < 1e-15);
    assert!((v[2] - (-a * a * t.sin())).abs() < 1e-15);
}

#[test]
fn lie_derivative_is_the_gradient_along_the_field() {
    let (mut g, x, y) = setup();
    // h = x y, F = [y, -sin x]: L_F h = y * y + x * (-sin x)
    let h = g.mul(x, y);
    let s = g.unary(Func::Sin, x);
    let ns = g.neg(s);
    let lf = lie_derivative(&mut g, h, &[y, ns]);
    let at = Point {
        x: vec![0.4, -1.1],
        u: vec![],
        p: vec![],
    };
    let v = evaluate(&g, &[lf], &at)[0];
    let want = (-1.1f64) * (-1.1) + 0.4 * -(0.4f64.sin());
    assert!((v - want).abs() < 1e-15, "{v} vs {want}");
}

#[test]
fn derivatives_stay_right_when_many_variables_share_a_dependence_bit() {
    // The differentiator skips subtrees that hold no seeded variable, by a 64-bit mask in
    // which states 0 and 32 (and inputs, parameters beyond 16) share bits.
    let mut g = Graph::default();
    let x0 = g.var(Var::State(0));
    let x32 = g.var(Var::State(32));
    let p0 = g.var(Var::Param(0));
    let p16 = g.var(Var::Param(16));
    let a = g.mul(x32, p16);
    let b = g.mul(x0, p0);
    let s = g.add(a, b);
    let sin = g.unary(Func::Sin, s);
    let zero = g.constant(0.0);
    // d/dx0 sin(x32 p16 + x0 p0) = cos(..) p0; d/dx1 of it = 0 (no shared bit: no walk).
    let d0 = derivative(&mut g, sin, Var::State(0));
    let d32 = derivative(&mut g, sin, Var::State(32));
    let d1 = derivative(&mut g, sin, Var::State(1));
    let dp16 = derivative(&mut g, sin, Var::Param(16));
    assert_eq!(d1, zero);
    let mut at = Point {
        x: vec![0.0; 33],
        u: vec![],
        p: vec![0.0; 17],
    };
    at.x[0] = 0.3;
    at.x[32] = -0.7;
    at.p[0] = 1.1;
    at.p[16] = 0.4;
    let c = (-0.7f64 * 0.4 + 0.3 * 1.1).cos();
    let got = evaluate(&g, &[d0, d32, dp16], &at);
    let want = [c * 1.1, c * 0.4, c * -0.7];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-15, "{got:?} vs {want:?}");
    }
}
