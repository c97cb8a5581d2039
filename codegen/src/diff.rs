//! Symbolic differentiation on the DAG, memoised per node. A subtree that holds none of the
//! seeded variables (by the graph's dependence bits) has derivative 0 and is not walked.
//!
//! Rules (`a'` is the derivative of operand `a`):
//! - `(a ± b)' = a' ± b'`, `(a b)' = a' b + a b'`, `(a / b)' = (a' - (a / b) b') / b`
//!   (reusing the quotient node), `(-a)' = -a'`, `(a^n)' = n a^(n-1) a'`;
//! - `sqrt(a)' = a' / (2 sqrt(a))`, `exp(a)' = exp(a) a'`, `ln(a)' = a' / a`,
//!   `sin(a)' = cos(a) a'`, `cos(a)' = -sin(a) a'`, `tan(a)' = (1 + tan(a)^2) a'`,
//!   `tanh(a)' = (1 - tanh(a)^2) a'`, `asin(a)' = a' / sqrt(1 - a^2)`, `acos(a)' = -a' /
//!   sqrt(1 - a^2)`, `atan(a)' = a' / (1 + a^2)`, `sinh(a)' = cosh(a) a'`, `cosh(a)' =
//!   sinh(a) a'`, `cbrt(a)' = a' / (3 cbrt(a)^2)`, `hypot(a, b)' = (a a' + b b') / hypot(a, b)`;
//! - `powf(a, b)' = powf(a, b) (b' ln(a) + b a' / a)`, or `b powf(a, b - 1) a'` when `b` is
//!   constant; `atan2(a, b)' = (b a' - a b') / (a^2 + b^2)`.
//!
//! A term whose tangent is the constant 0 is dropped, even where the factor it multiplies is
//! undefined: `d(y ln x)/dy = ln x`, not `ln x + y 0 / x`. A derivative holds where the
//! differentiated expression is defined.
//!
//! Piecewise nodes take the derivative of the branch in force, so at a boundary the
//! derivative is one-sided, from the side the condition selects: for `if beta < 1 {..} else {..}`
//! at `beta = 1` the `else` branch is in force and the derivative is the right-hand one.
//! Likewise `abs(a)' = if a < 0 { -a' } else { a' }` (right-hand at 0), `min(a, b)' =
//! if a <= b { a' } else { b' }` and `max(a, b)' = if a >= b { a' } else { b' }`.

use crate::expr::{Cmp, Func, Func2, Graph, Node, NodeId, Var, var_bit};
use rustc_hash::FxHashMap;

/// Memoised directional derivatives: `d node = sum_v (d node / d v) seed_v`.
///
/// With the seed `{v: 1}` this is the partial derivative in `v`; with the seed
/// `{x_i: F_i}` it is the Lie derivative along `F` in one forward pass, which shares far more
/// than summing separate partials.
pub struct Differentiator {
    seeds: FxHashMap<Var, NodeId>,
    /// The variable bits of the seeds: a node none of whose bits is among them does not
    /// depend on a seeded variable, and its derivative is 0 without a walk.
    seed_bits: u64,
    memo: FxHashMap<NodeId, NodeId>,
}

impl Differentiator {
    /// A differentiator with respect to `var`.
    pub fn new(g: &mut Graph, var: Var) -> Self {
        Differentiator {
            seeds: FxHashMap::from_iter([(var, g.constant(1.0))]),
            seed_bits: var_bit(var),
            memo: FxHashMap::default(),
        }
    }

    /// A differentiator along the tangent `seeds` (variables not listed have tangent 0).
    pub fn along(seeds: FxHashMap<Var, NodeId>) -> Self {
        let seed_bits = seeds.keys().fold(0, |m, &v| m | var_bit(v));
        Differentiator {
            seeds,
            seed_bits,
            memo: FxHashMap::default(),
        }
    }

    /// The derivative of `id` with respect to the variable.
    pub fn diff(&mut self, g: &mut Graph, id: NodeId) -> NodeId {
        if g.var_mask(id) & self.seed_bits == 0 {
            return g.constant(0.0);
        }
        if let Some(&d) = self.memo.get(&id) {
            return d;
        }
        let d = self.rule(g, id);
        self.memo.insert(id, d);
        d
    }

    fn rule(&mut self, g: &mut Graph, id: NodeId) -> NodeId {
        match g.node(id) {
            Node::Const(_) => g.constant(0.0),
            Node::Var(v) => match self.seeds.get(&v) {
                Some(&t) => t,
                None => g.constant(0.0),
            },
            Node::Add(a, b) => {
                let (da, db) = (self.diff(g, a), self.diff(g, b));
                g.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (self.diff(g, a), self.diff(g, b));
                g.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.diff(g, a), self.diff(g, b));
                let l = scale(g, da, b);
                let r = scale(g, db, a);
                g.add(l, r)
            }
            Node::Div(a, b) => {
                let (da, db) = (self.diff(g, a), self.diff(g, b));
                let qdb = scale(g, db, id);
                let num = g.sub(da, qdb);
                over(g, num, b)
            }
            Node::Neg(a) => {
                let da = self.diff(g, a);
                g.neg(da)
            }
            Node::Powi(a, n) => {
                let da = self.diff(g, a);
                let p = g.powi(a, n - 1);
                let k = g.constant(f64::from(n));
                let kp = g.mul(k, p);
                scale(g, da, kp)
            }
            Node::Unary(f, a) => {
                let da = self.diff(g, a);
                if g.as_const(da) == Some(0.0) {
                    return da;
                }
                let outer = match f {
                    Func::Sqrt => {
                        let two = g.constant(2.0);
                        let den = g.mul(two, id);
                        return over(g, da, den);
                    }
                    Func::Exp => id,
                    Func::Ln => return over(g, da, a),
                    Func::Sin => g.unary(Func::Cos, a),
                    Func::Cos => {
                        let s = g.unary(Func::Sin, a);
                        g.neg(s)
                    }
                    Func::Tan => {
                        let one = g.constant(1.0);
                        let sq = g.powi(id, 2);
                        g.add(one, sq)
                    }
                    Func::Tanh => {
                        let one = g.constant(1.0);
                        let sq = g.powi(id, 2);
                        g.sub(one, sq)
                    }
                    Func::Abs => {
                        let zero = g.constant(0.0);
                        let nda = g.neg(da);
                        return g.select(Cmp::Lt, a, zero, nda, da);
                    }
                    Func::Asin | Func::Acos => {
                        // +-1 / sqrt(1 - a^2)
                        let one = g.constant(1.0);
                        let a2 = g.powi(a, 2);
                        let d = g.sub(one, a2);
                        let root = g.unary(Func::Sqrt, d);
                        let q = over(g, da, root);
                        return if f == Func::Asin { q } else { g.neg(q) };
                    }
                    Func::Atan => {
                        let one = g.constant(1.0);
                        let a2 = g.powi(a, 2);
                        let d = g.add(one, a2);
                        return over(g, da, d);
                    }
                    Func::Sinh => g.unary(Func::Cosh, a),
                    Func::Cosh => g.unary(Func::Sinh, a),
                    Func::Cbrt => {
                        // 1 / (3 cbrt(a)^2)
                        let three = g.constant(3.0);
                        let sq = g.powi(id, 2);
                        let d = g.mul(three, sq);
                        return over(g, da, d);
                    }
                };
                scale(g, da, outer)
            }
            Node::Binary(f, a, b) => {
                let (da, db) = (self.diff(g, a), self.diff(g, b));
                match f {
                    Func2::Powf => {
                        if let Some(k) = g.as_const(b) {
                            let km1 = g.constant(k - 1.0);
                            let p = g.binary(Func2::Powf, a, km1);
                            let kc = g.constant(k);
                            let kp = g.mul(kc, p);
                            return scale(g, da, kp);
                        }
                        let ln = g.unary(Func::Ln, a);
                        let t1 = scale(g, db, ln);
                        let ba = scale(g, da, b);
                        let t2 = over(g, ba, a);
                        let s = g.add(t1, t2);
                        scale(g, s, id)
                    }
                    Func2::Atan2 => {
                        let bda = scale(g, da, b);
                        let adb = scale(g, db, a);
                        let num = g.sub(bda, adb);
                        let a2 = g.powi(a, 2);
                        let b2 = g.powi(b, 2);
                        let den = g.add(a2, b2);
                        over(g, num, den)
                    }
                    Func2::Hypot => {
                        // (a a' + b b') / hypot(a, b)
                        let ada = scale(g, da, a);
                        let bdb = scale(g, db, b);
                        let num = g.add(ada, bdb);
                        over(g, num, id)
                    }
                    Func2::Min => g.select(Cmp::Le, a, b, da, db),
                    Func2::Max => g.select(Cmp::Ge, a, b, da, db),
                }
            }
            Node::Select(c, [a, b, t, e]) => {
                let (dt, de) = (self.diff(g, t), self.diff(g, e));
                g.select(c, a, b, dt, de)
            }
        }
    }
}

/// `t x` for a tangent `t`: 0 when the tangent is 0, even where `x` is undefined (as forward
/// differentiation drops a term whose tangent is structurally zero).
fn scale(g: &mut Graph, t: NodeId, x: NodeId) -> NodeId {
    if g.as_const(t) == Some(0.0) {
        return t;
    }
    g.mul(t, x)
}

/// `t / x` for a tangent `t`: 0 when the tangent is 0 (see [`scale`]).
fn over(g: &mut Graph, t: NodeId, x: NodeId) -> NodeId {
    if g.as_const(t) == Some(0.0) {
        return t;
    }
    g.div(t, x)
}

/// `d root / d var`.
pub fn derivative(g: &mut Graph, root: NodeId, var: Var) -> NodeId {
    Differentiator::new(g, var).diff(g, root)
}

/// The gradient of `root` over `vars`.
pub fn gradient(g: &mut Graph, root: NodeId, vars: &[Var]) -> Vec<NodeId> {
    vars.iter().map(|&v| derivative(g, root, v)).collect()
}

/// The symmetric Hessian of `root` over `vars`: the upper triangle is derived and mirrored,
/// so `H[i][j]` and `H[j][i]` are the same node.
pub fn hessian(g: &mut Graph, root: NodeId, vars: &[Var]) -> Vec<Vec<NodeId>> {
    let n = vars.len();
    let grad = gradient(g, root, vars);
    let zero = g.constant(0.0);
    let mut h = vec![vec![zero; n]; n];
    for i in 0..n {
        let mut d = Differentiator::new(g, vars[i]);
        for j in i..n {
            let hij = d.diff(g, grad[j]);
            h[i][j] = hij;
            h[j][i] = hij;
        }
    }
    h
}

/// The Jacobian `J[i][j] = d roots[i] / d vars[j]`.
pub fn jacobian(g: &mut Graph, roots: &[NodeId], vars: &[Var]) -> Vec<Vec<NodeId>> {
    let mut columns: Vec<Differentiator> =
        vars.iter().map(|&v| Differentiator::new(g, v)).collect();
    roots
        .iter()
        .map(|&r| columns.iter_mut().map(|d| d.diff(g, r)).collect())
        .collect()
}

/// The Lie derivative `L_F h = sum_i dh/dx_i F_i` of `h` along the vector field `field`
/// (`field[i]` is `x_i'`), as one directional derivative.
pub fn lie_derivative(g: &mut Graph, h: NodeId, field: &[NodeId]) -> NodeId {
    let seeds = field
        .iter()
        .enumerate()
        .filter(|&(_, &fi)| g.as_const(fi) != Some(0.0))
        .map(|(i, &fi)| (Var::State(i), fi))
        .collect();
    Differentiator::along(seeds).diff(g, h)
}
