//! The compiler of one generated function: its nodes in the DAG to a [`Program`], pass by
//! pass, each in a file of its own:
//!
//! 1. `lower.rs`: every node scheduled once, shared ones in temporaries, integer powers
//!    and shared denominators multiplied out, `sin`/`cos` pairs, library calls first;
//! 2. `signs.rs`: negations folded into the sums, products, constants and temporaries that
//!    consume them (a subtraction instead of a negation and an addition);
//! 3. `nary.rs`: the program read in sum-of-products form (n-ary products and sums);
//! 4. `pairs.rs`: factor pairs shared between products, common factors out of sums;
//! 5. `balance.rs`: every sum and product associated for a short critical path, written
//!    back as a program, temporaries numbered in order.
//!
//! Both emitters print the same compiled programs.

use crate::derive::GeneratedFunction;
use crate::expr::{Graph, NodeId};
use crate::nary::Nary;
use crate::program::Program;
use crate::{balance, lower, pairs, signs};

/// A function ready to print: its derivation and its program.
pub struct Compiled<'a> {
    /// What it computes.
    pub function: &'a GeneratedFunction,
    /// How.
    pub program: Program,
}

/// The program computing `roots` of `g`, in order.
pub fn compile(g: &Graph, roots: &[NodeId]) -> Program {
    optimize(lower::lower(g, roots))
}

/// The program of `roots` after each stage, named: `lower`, then `optimize` (folding signs,
/// sharing pairs, factoring sums, balancing), which is [`compile`]'s. For tests and reviews of a pass.
pub fn stages(g: &Graph, roots: &[NodeId]) -> Vec<(&'static str, Program)> {
    let lowered = lower::lower(g, roots);
    let optimized = optimize(lowered.clone());
    vec![("lower", lowered), ("optimize", optimized)]
}

/// The passes after lowering, in order.
pub(crate) fn optimize(program: Program) -> Program {
    let mut nary = Nary::of(signs::fold_signs(program));
    pairs::share_pairs(&mut nary);
    balance::balance(nary)
}

/// The program of one derived function: its blocks' entries, in order.
pub fn compile_function(g: &Graph, f: &GeneratedFunction) -> Program {
    let roots: Vec<NodeId> = f
        .blocks
        .iter()
        .flat_map(|b| b.nodes.iter().copied())
        .collect();
    compile(g, &roots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{Point, evaluate};
    use crate::expr::Var;
    use crate::expr::{eval_binary, eval_unary};
    use crate::program::{Ex, OpCount, Stmt};
    use rustc_hash::FxHashMap;

    /// The value of a program's outputs at states `x` (no inputs, no parameters).
    fn run(p: &Program, x: &[f64]) -> Vec<f64> {
        fn ex(e: &Ex, x: &[f64], t: &FxHashMap<usize, f64>) -> f64 {
            let v = |e: &Ex| ex(e, x, t);
            match e {
                Ex::Const(c) => *c,
                Ex::Var(Var::State(i)) => x[*i],
                Ex::Var(_) => f64::NAN,
                Ex::Tmp(k) => t[k],
                Ex::Add(a, b) => v(a) + v(b),
                Ex::Sub(a, b) => v(a) - v(b),
                Ex::Mul(a, b) => v(a) * v(b),
                Ex::Div(a, b) => v(a) / v(b),
                Ex::Neg(a) => -v(a),
                Ex::Call(f, a) => eval_unary(*f, v(a)),
                Ex::Call2(f, a, b) => eval_binary(*f, v(a), v(b)),
                Ex::Select(c, parts) => {
                    let [a, b, th, el] = &**parts;
                    if c.holds(v(a), v(b)) { v(th) } else { v(el) }
                }
            }
        }
        let mut t = FxHashMap::default();
        for s in &p.stmts {
            match s {
                Stmt::Let(k, e) => {
                    let value = ex(e, x, &t);
                    t.insert(*k, value);
                }
                Stmt::SinCos(ks, kc, e) => {
                    let a = ex(e, x, &t);
                    t.insert(*ks, a.sin());
                    t.insert(*kc, a.cos());
                }
            }
        }
        p.outputs.iter().map(|e| ex(e, x, &t)).collect()
    }

    /// Lowers `roots` and checks the program against the DAG at a point.
    fn lowered(g: &Graph, roots: &[NodeId]) -> Program {
        let p = compile(g, roots);
        let x = [0.7, -1.3, 2.1, 0.4, -0.9];
        let at = Point {
            x: x.to_vec(),
            u: vec![],
            p: vec![],
        };
        let want = evaluate(g, roots, &at);
        let got = run(&p, &x);
        for (w, v) in want.iter().zip(&got) {
            assert!(
                (w - v).abs() <= 1e-15 * w.abs().max(1.0),
                "{want:?} vs {got:?}"
            );
        }
        p
    }

    fn states(g: &mut Graph) -> [NodeId; 3] {
        [0, 1, 2].map(|i| g.var(Var::State(i)))
    }

    #[test]
    fn a_shared_denominator_is_inverted_once() {
        let mut g = Graph::default();
        let [a, b, d] = states(&mut g);
        let (p, q) = (g.div(a, d), g.div(b, d));
        let p = lowered(&g, &[p, q]);
        assert_eq!(p.ops.div, 1);
        assert_eq!(p.ops.mul, 2);
    }

    #[test]
    fn the_common_coefficient_of_the_numerators_moves_into_the_reciprocal() {
        // 0.5 a / d and 0.5 b / d: r = 0.5 / d, then a r and b r.
        let mut g = Graph::default();
        let [a, b, d] = states(&mut g);
        let half = g.constant(0.5);
        let (ha, hb) = (g.mul(half, a), g.mul(half, b));
        let (p, q) = (g.div(ha, d), g.div(hb, d));
        let p = lowered(&g, &[p, q]);
        assert_eq!(
            p.stmts,
            [Stmt::Let(
                0,
                Ex::Div(Box::new(Ex::Const(0.5)), Box::new(Ex::Var(Var::State(2))))
            )]
        );
        assert_eq!((p.ops.div, p.ops.mul), (1, 2));
        // Through a sum: (0.5 a + 0.25 b) / d and 0.5 b / d take 0.5 / d, then a + 0.5 b.
        let mut g = Graph::default();
        let [a, b, d] = states(&mut g);
        let (half, quarter) = (g.constant(0.5), g.constant(0.25));
        let (ha, qb, hb) = (g.mul(half, a), g.mul(quarter, b), g.mul(half, b));
        let s = g.add(ha, qb);
        let (p, q) = (g.div(s, d), g.div(hb, d));
        let p = lowered(&g, &[p, q]);
        assert_eq!((p.ops.div, p.ops.mul, p.ops.add), (1, 3, 1));
    }

    #[test]
    fn a_second_scale_of_a_denominator_is_a_multiple_of_the_first() {
        // 0.5 a / d, 0.5 b / d and (a + b c) / d: r = 0.5 / d serves the first two, and the
        // third multiplies by 2 r (exact), not by another division.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let d = g.var(Var::State(3));
        let half = g.constant(0.5);
        let (ha, hb, bc) = (g.mul(half, a), g.mul(half, b), g.mul(b, c));
        let abc = g.add(a, bc);
        let (p, q, r) = (g.div(ha, d), g.div(hb, d), g.div(abc, d));
        let p = lowered(&g, &[p, q, r]);
        assert_eq!(p.ops.div, 1);
        let doubled = Ex::Mul(Box::new(Ex::Const(2.0)), Box::new(Ex::Tmp(0)));
        assert!(
            p.stmts
                .iter()
                .any(|s| matches!(s, Stmt::Let(_, e) if *e == doubled)),
            "{:?}",
            p.stmts
        );
    }

    #[test]
    fn a_factor_pair_in_several_products_is_computed_once() {
        // a b c and a b (c + 1): t = a b, then t c and t (c + 1).
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let one = g.constant(1.0);
        let c1 = g.add(c, one);
        let ac = g.mul(a, c);
        let abc = g.mul(ac, b);
        let bc1 = g.mul(b, c1);
        let abc1 = g.mul(a, bc1);
        let p = lowered(&g, &[abc, abc1]);
        assert_eq!(p.ops.mul, 3);
        assert_eq!(p.stmts.len(), 1);
    }

    #[test]
    fn a_factor_common_to_terms_of_a_sum_comes_out() {
        // a (b c) + d (e c) - 2 (a e): c (a b + d e) - 2 a e, one multiplication fewer.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let (d, e) = (g.var(Var::State(3)), g.var(Var::State(4)));
        let (bc, ec, ae) = (g.mul(b, c), g.mul(e, c), g.mul(a, e));
        let (abc, dec) = (g.mul(a, bc), g.mul(d, ec));
        let two = g.constant(2.0);
        let twice = g.mul(two, ae);
        let s = g.add(abc, dec);
        let s = g.sub(s, twice);
        let p = lowered(&g, &[s]);
        assert_eq!((p.ops.mul, p.ops.add), (5, 2));
        // -2 a b + (e + 2 c d): the factor 2 is shared whatever the signs, and no negation
        // is needed: 2 (c d - a b) + e.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let (d, e) = (g.var(Var::State(3)), g.var(Var::State(4)));
        let (ab, cd) = (g.mul(a, b), g.mul(c, d));
        let (m2, two) = (g.constant(-2.0), g.constant(2.0));
        let (x, y) = (g.mul(m2, ab), g.mul(two, cd));
        let ey = g.add(e, y);
        let s = g.add(x, ey);
        let p = lowered(&g, &[s]);
        assert_eq!((p.ops.mul, p.ops.add, p.ops.neg), (3, 2, 0));
    }

    #[test]
    fn a_product_already_computed_is_reused_rather_than_copied() {
        // t = a b is a temporary (used twice); a b c reuses it and no `let u = t;` appears.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let ab = g.mul(a, b);
        let one = g.constant(1.0);
        let ab1 = g.add(ab, one);
        let ac = g.mul(a, c);
        let abc = g.mul(ac, b);
        let p = lowered(&g, &[ab, ab1, abc]);
        assert_eq!(p.ops.mul, 2);
        assert!(
            p.stmts
                .iter()
                .all(|s| !matches!(s, Stmt::Let(_, Ex::Tmp(_))))
        );
    }

    #[test]
    fn a_product_reduced_to_one_factor_keeps_its_value_when_factored() {
        // t0 = x0 x1; output x0 x1 x2 + x0 x1. Sharing makes the second term `t0` alone;
        // the sum t0 x2 + t0 must not lose that term when t0 is taken out of it.
        let x = |i| Box::new(Ex::Var(Var::State(i)));
        let x01 = || Box::new(Ex::Mul(x(0), x(1)));
        let mut p = Program {
            stmts: vec![Stmt::Let(0, Ex::Mul(x(0), x(1)))],
            outputs: vec![Ex::Add(Box::new(Ex::Mul(x01(), x(2))), x01())],
            ops: OpCount {
                add: 1,
                mul: 4,
                ..OpCount::default()
            },
        };
        let at = [0.7, -1.3, 2.1];
        let before = run(&p, &at);
        p = optimize(p);
        let after = run(&p, &at);
        assert!(
            (after[0] - before[0]).abs() <= 1e-15 * before[0].abs(),
            "{p:?}"
        );
        // x0 (x1 + x1 x2), beside the statement t0.
        assert_eq!(p.ops.mul, 3, "{p:?}");
    }

    #[test]
    fn negations_fold_into_what_consumes_them() {
        // -(a b c) and -(a b d): t = -(a b) once, then t c and t d.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let d = g.var(Var::State(3));
        let ab = g.mul(a, b);
        let (abc, abd) = (g.mul(ab, c), g.mul(ab, d));
        let (n1, n2) = (g.neg(abc), g.neg(abd));
        let p = lowered(&g, &[n1, n2]);
        assert_eq!((p.ops.neg, p.ops.mul), (1, 3), "{p}");
        // With a constant factor the sign costs nothing: -(2 a b) and -(2 a c).
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let two = g.constant(2.0);
        let a2 = g.mul(two, a);
        let (x, y) = (g.mul(a2, b), g.mul(a2, c));
        let (n1, n2) = (g.neg(x), g.neg(y));
        let p = lowered(&g, &[n1, n2]);
        assert_eq!(p.ops.neg, 0, "{p}");
        // -(a + b (c - d)) is b (d - c) - a: a subtraction, no negation.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let d = g.var(Var::State(3));
        let cd = g.sub(c, d);
        let bcd = g.mul(b, cd);
        let s = g.add(a, bcd);
        let n = g.neg(s);
        let p = lowered(&g, &[n]);
        assert_eq!((p.ops.neg, p.ops.add), (0, 2), "{p}");
    }

    #[test]
    fn a_variable_negated_once_serves_every_product_needing_its_sign() {
        // -(d a), -(d b), -(d c): t = -d once, then t a, t b, t c (three negations before).
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let d = g.var(Var::State(3));
        let (da, db, dc) = (g.mul(d, a), g.mul(d, b), g.mul(d, c));
        let (n1, n2, n3) = (g.neg(da), g.neg(db), g.neg(dc));
        let p = lowered(&g, &[n1, n2, n3]);
        assert_eq!((p.ops.neg, p.ops.mul), (1, 3), "{p}");
        // One such product keeps its negation where it is: -(d a) and d b.
        let mut g = Graph::default();
        let [a, b, _] = states(&mut g);
        let d = g.var(Var::State(3));
        let (da, db) = (g.mul(d, a), g.mul(d, b));
        let n1 = g.neg(da);
        let p = lowered(&g, &[n1, db]);
        assert_eq!((p.ops.neg, p.ops.mul), (1, 2), "{p}");
        assert!(p.stmts.is_empty(), "{p}");
    }

    #[test]
    fn sin_and_cos_of_one_argument_are_one_call() {
        let mut g = Graph::default();
        let [a, ..] = states(&mut g);
        let (s, c) = (
            g.unary(crate::expr::Func::Sin, a),
            g.unary(crate::expr::Func::Cos, a),
        );
        let p = lowered(&g, &[s, c]);
        assert_eq!(p.ops.call, 1);
        assert!(matches!(p.stmts[..], [Stmt::SinCos(..)]));
    }

    #[test]
    fn products_of_the_same_factors_are_one_node() {
        // a (k b) and b (k a); (a b) c and a (c b); a (a b) and a^2 b.
        let mut g = Graph::default();
        let [a, b, c] = states(&mut g);
        let k = g.var(Var::Param(0));
        let (ka, kb) = (g.mul(k, a), g.mul(k, b));
        let (x, y) = (g.mul(a, kb), g.mul(b, ka));
        assert_eq!(x, y);
        let (ab, cb) = (g.mul(a, b), g.mul(c, b));
        let (x, y) = (g.mul(ab, c), g.mul(a, cb));
        assert_eq!(x, y);
        let a2 = g.powi(a, 2);
        let (x, y) = (g.mul(a, ab), g.mul(a2, b));
        assert_eq!(x, y);
        // A sum among the factors: the graph leaves the two as they come, and the factor
        // pairs pass shares them: (a + c) (a b) once.
        let s = g.add(a, c);
        let (sa, sb) = (g.mul(s, a), g.mul(s, b));
        let (x, y) = (g.mul(sa, b), g.mul(sb, a));
        assert_ne!(x, y);
        let p = lowered(&g, &[x, y]);
        assert_eq!(p.ops.mul, 2, "{p}");
    }

    #[test]
    fn powers_share_multiplications() {
        // a^2, a^3, a^-3: a a, then a^2 a, then 1 / a^3.
        let mut g = Graph::default();
        let [a, ..] = states(&mut g);
        let (p2, p3, m3) = (g.powi(a, 2), g.powi(a, 3), g.powi(a, -3));
        let p = lowered(&g, &[p2, p3, m3]);
        assert_eq!((p.ops.mul, p.ops.div), (2, 1));
    }

    /// A random expression of `+ - *` over four states and a few constants, as a recipe.
    #[derive(Clone, Debug)]
    enum Recipe {
        State(usize),
        Const(f64),
        Add(Box<Recipe>, Box<Recipe>),
        Sub(Box<Recipe>, Box<Recipe>),
        Mul(Box<Recipe>, Box<Recipe>),
        Neg(Box<Recipe>),
    }

    fn recipe() -> impl proptest::strategy::Strategy<Value = Recipe> {
        use proptest::prelude::*;
        let leaf = prop_oneof![
            (0usize..3).prop_map(Recipe::State),
            prop::sample::select(vec![0.5, 1.0, -1.0, 2.0, -2.0, 3.0]).prop_map(Recipe::Const),
        ];
        leaf.prop_recursive(5, 24, 2, |inner| {
            prop_oneof![
                (inner.clone(), inner.clone())
                    .prop_map(|(a, b)| Recipe::Add(Box::new(a), Box::new(b))),
                (inner.clone(), inner.clone())
                    .prop_map(|(a, b)| Recipe::Sub(Box::new(a), Box::new(b))),
                (inner.clone(), inner.clone())
                    .prop_map(|(a, b)| Recipe::Mul(Box::new(a), Box::new(b))),
                inner.prop_map(|a| Recipe::Neg(Box::new(a))),
            ]
        })
    }

    fn build(g: &mut Graph, r: &Recipe) -> NodeId {
        match r {
            Recipe::State(i) => g.var(Var::State(*i)),
            Recipe::Const(c) => g.constant(*c),
            Recipe::Add(a, b) => {
                let (a, b) = (build(g, a), build(g, b));
                g.add(a, b)
            }
            Recipe::Sub(a, b) => {
                let (a, b) = (build(g, a), build(g, b));
                g.sub(a, b)
            }
            Recipe::Mul(a, b) => {
                let (a, b) = (build(g, a), build(g, b));
                g.mul(a, b)
            }
            Recipe::Neg(a) => {
                let a = build(g, a);
                g.neg(a)
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config { cases: 2048, ..Default::default() })]

        /// Lowering (sharing, factoring, reassociation) keeps every value: with small
        /// integer states and dyadic constants all arithmetic is exact, so any association
        /// must give the same bits as the DAG.
        #[test]
        fn lowering_keeps_the_value_of_every_output(
            rs in proptest::collection::vec(recipe(), 1..4),
            xs in proptest::collection::vec(-3i32..=3, 4),
        ) {
            let mut g = Graph::default();
            let roots: Vec<NodeId> = rs.iter().map(|r| build(&mut g, r)).collect();
            let p = compile(&g, &roots);
            let x: Vec<f64> = xs.iter().map(|&v| f64::from(v)).collect();
            let at = Point { x: x.clone(), u: vec![], p: vec![] };
            let want = evaluate(&g, &roots, &at);
            let got = run(&p, &x);
            proptest::prop_assert_eq!(want, got, "{:?}", p);
        }
    }
}
