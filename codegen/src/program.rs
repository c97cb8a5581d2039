//! Straight-line programs: the nodes of one generated function, scheduled once each.
//!
//! The DAG already shares structurally equal subexpressions across every output of a
//! function (hash-consing is the CSE). Lowering a function to a [`Program`] adds what the DAG
//! cannot express:
//! - a node used more than once is computed once into a temporary; a node used once is
//!   written inline where it is used;
//! - integer powers become multiplications that share a table of powers of their base
//!   (`x^2`, then `x^3 = x^2 x`), and `x^-n` is `1 / x^n`;
//! - a denominator shared by several divisions is inverted once and multiplied; when its
//!   numerators carry a power-of-two coefficient `c` (`c x / d`), the hoisted value is
//!   `c / d`, so the coefficient costs nothing where it is used (a second scale of the same
//!   denominator is an exact multiple of the first);
//! - `sin` and `cos` of one argument come from one `sin_cos` call, and calls into the float
//!   library come first;
//! - a product `a (y z)` reuses `a y` when the function computes it elsewhere;
//! - then `pairs.rs` shares factor pairs and common factors of sums, and associates every
//!   sum and product for a short critical path (`balance.rs`).
//!
//! [`OpCount`] counts what the program executes: every `+ - * /`, negation, comparison and
//! function call (a `sin_cos` pair is one call); of the two branches of a piecewise
//! expression, the dearer one.

use crate::expr::{Cmp, Func, Func2, Graph, Node, NodeId, Var};
use rustc_hash::FxHashMap;
use std::collections::BTreeMap;

/// An expression over leaves and earlier temporaries.
#[derive(Clone, Debug, PartialEq)]
pub enum Ex {
    /// A finite constant.
    Const(f64),
    /// A state, input or parameter.
    Var(Var),
    /// A temporary computed earlier.
    Tmp(usize),
    /// `a + b`
    Add(Box<Ex>, Box<Ex>),
    /// `a - b`
    Sub(Box<Ex>, Box<Ex>),
    /// `a * b`
    Mul(Box<Ex>, Box<Ex>),
    /// `a / b`
    Div(Box<Ex>, Box<Ex>),
    /// `-a`
    Neg(Box<Ex>),
    /// `f(a)`
    Call(Func, Box<Ex>),
    /// `f(a, b)`
    Call2(Func2, Box<Ex>, Box<Ex>),
    /// `if a cmp b { t } else { e }`
    Select(Cmp, Box<[Ex; 4]>),
}

impl Ex {
    /// The factors of the product chain rooted here (itself, if no product), in order.
    pub(crate) fn into_factors(self, out: &mut Vec<Ex>) {
        match self {
            Ex::Mul(a, b) => {
                a.into_factors(out);
                b.into_factors(out);
            }
            e => out.push(e),
        }
    }

    /// The signed terms of the sum chain rooted here (`true`: added), in order.
    pub(crate) fn into_terms(self, sign: bool, out: &mut Vec<(bool, Ex)>) {
        match self {
            Ex::Add(a, b) => {
                a.into_terms(sign, out);
                b.into_terms(sign, out);
            }
            Ex::Sub(a, b) => {
                a.into_terms(sign, out);
                b.into_terms(!sign, out);
            }
            e => out.push((sign, e)),
        }
    }
}

/// One statement of a program.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `let t = e;`
    Let(usize, Ex),
    /// `let (ts, tc) = e.sin_cos();`
    SinCos(usize, usize, Ex),
}

/// Operation counts of a program.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
    /// Function calls (`sin_cos` counts once).
    pub call: usize,
    /// Comparisons of piecewise expressions.
    pub cmp: usize,
}

impl OpCount {
    fn minus(&self, o: &OpCount) -> OpCount {
        OpCount {
            add: self.add - o.add,
            mul: self.mul - o.mul,
            div: self.div - o.div,
            neg: self.neg - o.neg,
            call: self.call - o.call,
            cmp: self.cmp - o.cmp,
        }
    }

    /// All operations.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.neg + self.call + self.cmp
    }
}

/// `19 add/sub, 43 mul, 7 div, 1 neg, 3 calls, 1 comparisons`: the counts by kind, as the
/// emitted files' headers print them (the total is [`OpCount::total`]).
impl std::fmt::Display for OpCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} add/sub, {} mul, {} div, {} neg, {} calls, {} comparisons",
            self.add, self.mul, self.div, self.neg, self.call, self.cmp
        )
    }
}

/// A function body: statements, then one expression per output entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// The statements, in order.
    pub stmts: Vec<Stmt>,
    /// One expression per output entry, in block order.
    pub outputs: Vec<Ex>,
    /// Operations executed.
    pub ops: OpCount,
}

struct Lowering<'g> {
    g: &'g Graph,
    /// Uses of each node by the reached nodes and the roots, by node index.
    uses: Vec<u32>,
    bound: FxHashMap<NodeId, usize>,
    /// `powers[base][n]` = temporary holding `base^n`.
    powers: FxHashMap<NodeId, BTreeMap<i32, usize>>,
    /// Hoisted reciprocals by denominator and scale: `recip[(d, s)]` holds `s / d`.
    recip: FxHashMap<(NodeId, u64), usize>,
    /// The first reciprocal hoisted for each denominator: its scale and temporary.
    first_recip: FxHashMap<NodeId, (f64, usize)>,
    shared_den: FxHashMap<NodeId, usize>,
    /// The scale `s` of the reciprocal `s / d` that a division by a shared denominator
    /// multiplies by, by division node (1 where none is listed).
    div_scale: FxHashMap<NodeId, f64>,
    sincos: FxHashMap<NodeId, (Option<NodeId>, Option<NodeId>)>,
    stmts: Vec<Stmt>,
    ops: OpCount,
    next: usize,
}

/// Lowers the given roots of `g` to a straight-line program.
pub fn lower(g: &Graph, roots: &[NodeId]) -> Program {
    let mut reach: Vec<NodeId> = Vec::new();
    let mut seen = vec![false; g.len()];
    let mut stack: Vec<NodeId> = roots.to_vec();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.index()], true) {
            continue;
        }
        reach.push(id);
        stack.extend(g.node(id).children());
    }
    reach.sort_unstable();
    let mut l = Lowering {
        g,
        uses: vec![0; g.len()],
        bound: FxHashMap::with_capacity_and_hasher(reach.len(), Default::default()),
        powers: FxHashMap::default(),
        recip: FxHashMap::default(),
        first_recip: FxHashMap::default(),
        shared_den: FxHashMap::default(),
        div_scale: FxHashMap::default(),
        sincos: FxHashMap::default(),
        stmts: Vec::new(),
        ops: OpCount::default(),
        next: 0,
    };
    for &r in roots {
        l.uses[r.index()] += 1;
    }
    for &id in &reach {
        let node = g.node(id);
        for c in node.children() {
            l.uses[c.index()] += 1;
        }
        match node {
            Node::Div(_, d) => *l.shared_den.entry(d).or_default() += 1,
            Node::Unary(Func::Sin, a) => l.sincos.entry(a).or_default().0 = Some(id),
            Node::Unary(Func::Cos, a) => l.sincos.entry(a).or_default().1 = Some(id),
            _ => {}
        }
    }
    l.choose_scales(&reach);
    // Calls into the float library come first: every register is caller-saved across a
    // call, so a value computed before one is spilled to the stack and loaded back.
    for &id in &reach {
        if l.is_library_call(id) {
            l.bind_operands(id);
            l.bind(id);
        }
    }
    // Then each temporary just before the first output that needs it, so that a value
    // lives in a register for as short a stretch as the outputs allow.
    for &r in roots {
        l.bind_operands(r);
    }
    let outputs = roots.iter().map(|&r| l.reference(r)).collect();
    let mut program = Program {
        stmts: l.stmts,
        outputs,
        ops: l.ops,
    };
    crate::pairs::share_pairs(&mut program, l.next);
    program
}

impl Lowering<'_> {
    fn tmp(&mut self) -> usize {
        self.next += 1;
        self.next - 1
    }

    fn is_leaf(&self, id: NodeId) -> bool {
        matches!(self.g.node(id), Node::Const(_) | Node::Var(_))
    }

    fn must_bind(&self, id: NodeId) -> bool {
        if self.is_leaf(id) {
            return false;
        }
        let many = self.uses[id.index()] >= 2;
        let node = self.g.node(id);
        let pair = match node {
            Node::Unary(Func::Sin | Func::Cos, a) => {
                matches!(self.sincos.get(&a), Some((Some(_), Some(_))))
            }
            _ => false,
        };
        many || pair || matches!(node, Node::Powi(..) | Node::Select(..))
    }

    /// The expression that stands for a node where it is used.
    fn reference(&mut self, id: NodeId) -> Ex {
        if let Some(&t) = self.bound.get(&id) {
            return Ex::Tmp(t);
        }
        self.expr(id)
    }

    fn bind(&mut self, id: NodeId) {
        if self.bound.contains_key(&id) {
            return;
        }
        if let Node::Unary(Func::Sin | Func::Cos, a) = self.g.node(id)
            && let Some((Some(s), Some(c))) = self.sincos.get(&a).copied()
        {
            let arg = self.reference(a);
            let (ts, tc) = (self.tmp(), self.tmp());
            self.ops.call += 1;
            self.stmts.push(Stmt::SinCos(ts, tc, arg));
            self.bound.insert(s, ts);
            self.bound.insert(c, tc);
            return;
        }
        if let Node::Powi(base, n) = self.g.node(id) {
            let t = self.power(base, n);
            self.bound.insert(id, t);
            return;
        }
        match self.expr(id) {
            Ex::Tmp(t) => {
                self.bound.insert(id, t);
            }
            e => {
                let t = self.tmp();
                self.stmts.push(Stmt::Let(t, e));
                self.bound.insert(id, t);
            }
        }
    }

    /// Whether a node is a call into the float library (not a single instruction).
    fn is_library_call(&self, id: NodeId) -> bool {
        match self.g.node(id) {
            Node::Unary(f, _) => !matches!(f, Func::Sqrt | Func::Abs),
            Node::Binary(f, ..) => matches!(f, Func2::Powf | Func2::Atan2 | Func2::Hypot),
            _ => false,
        }
    }

    /// Binds the nodes below `id` (and `id` itself) that must be temporaries, operands
    /// before the nodes that use them.
    fn bind_operands(&mut self, id: NodeId) {
        let mut stack = vec![(id, false)];
        while let Some((n, expanded)) = stack.pop() {
            if expanded {
                if self.must_bind(n) {
                    self.bind(n);
                }
                continue;
            }
            if self.is_leaf(n) || self.bound.contains_key(&n) {
                continue;
            }
            stack.push((n, true));
            stack.extend(self.g.node(n).children().map(|c| (c, false)));
        }
    }

    /// A temporary holding `base^n`, built from the powers of `base` already computed.
    fn power(&mut self, base: NodeId, n: i32) -> usize {
        if let Some(&t) = self.powers.get(&base).and_then(|m| m.get(&n)) {
            return t;
        }
        let e = if n < 0 {
            let p = self.power_ex(base, -n);
            self.ops.div += 1;
            Ex::Div(Box::new(Ex::Const(1.0)), Box::new(p))
        } else {
            // Split n = k + (n - k) with k the largest power already at hand, if it covers at
            // least half (else x^2 at hand made x^n a recursion n/2 deep), or halves.
            let have = self
                .powers
                .get(&base)
                .and_then(|m| m.range(2..n).next_back().map(|(&k, _)| k));
            let k = have.filter(|&k| k >= n - k).unwrap_or(n / 2).max(1);
            let a = self.power_ex(base, k);
            let b = self.power_ex(base, n - k);
            self.ops.mul += 1;
            Ex::Mul(Box::new(a), Box::new(b))
        };
        let t = self.tmp();
        self.stmts.push(Stmt::Let(t, e));
        self.powers.entry(base).or_default().insert(n, t);
        t
    }

    fn power_ex(&mut self, base: NodeId, n: i32) -> Ex {
        if n == 1 {
            if !self.is_leaf(base) {
                self.bind(base);
            }
            return self.reference(base);
        }
        Ex::Tmp(self.power(base, n))
    }

    fn expr(&mut self, id: NodeId) -> Ex {
        let b = Box::new;
        match self.g.node(id) {
            Node::Const(bits) => Ex::Const(f64::from_bits(bits)),
            Node::Var(v) => Ex::Var(v),
            Node::Add(x, y) => {
                self.ops.add += 1;
                Ex::Add(b(self.reference(x)), b(self.reference(y)))
            }
            Node::Sub(x, y) => {
                self.ops.add += 1;
                Ex::Sub(b(self.reference(x)), b(self.reference(y)))
            }
            Node::Mul(x, y) => {
                self.ops.mul += 1;
                if let Some((xy, z)) = self.shared_pair(x, y) {
                    self.bind(xy);
                    return Ex::Mul(b(self.reference(xy)), b(self.reference(z)));
                }
                Ex::Mul(b(self.reference(x)), b(self.reference(y)))
            }
            Node::Div(x, d) => {
                if self.shares_reciprocal(d) {
                    // x / d = (x / s) (s / d).
                    let s = self.div_scale.get(&id).copied().unwrap_or(1.0);
                    let r = self.reciprocal(d, s);
                    let num = self.scaled(x, 1.0 / s);
                    if num == Ex::Const(1.0) {
                        return Ex::Tmp(r);
                    }
                    self.ops.mul += 1;
                    Ex::Mul(b(num), b(Ex::Tmp(r)))
                } else {
                    self.ops.div += 1;
                    Ex::Div(b(self.reference(x)), b(self.reference(d)))
                }
            }
            Node::Neg(x) => {
                self.ops.neg += 1;
                Ex::Neg(b(self.reference(x)))
            }
            Node::Powi(base, n) => Ex::Tmp(self.power(base, n)),
            Node::Unary(f, x) => {
                self.ops.call += 1;
                Ex::Call(f, b(self.reference(x)))
            }
            Node::Binary(f, x, y) => {
                self.ops.call += 1;
                Ex::Call2(f, b(self.reference(x)), b(self.reference(y)))
            }
            Node::Select(c, [x, y, t, e]) => {
                self.ops.cmp += 1;
                let (a, b) = (self.reference(x), self.reference(y));
                // Only one branch runs: count the dearer one.
                let before = self.ops;
                let then = self.reference(t);
                let after_then = self.ops;
                let otherwise = self.reference(e);
                let then_ops = after_then.minus(&before);
                let else_ops = self.ops.minus(&after_then);
                let cheaper = if then_ops.total() <= else_ops.total() {
                    then_ops
                } else {
                    else_ops
                };
                self.ops = self.ops.minus(&cheaper);
                let parts = [a, b, then, otherwise];
                Ex::Select(c, Box::new(parts))
            }
        }
    }

    /// A temporary holding `s / d`.
    /// A second scale of one denominator is a multiple of the first: scales are powers of
    /// two, so `s2 / d = (s2 / s1) (s1 / d)` exactly (scaling by a power of two commutes
    /// with rounding), for a multiplication in place of a division.
    fn reciprocal(&mut self, d: NodeId, s: f64) -> usize {
        if let Some(&t) = self.recip.get(&(d, s.to_bits())) {
            return t;
        }
        let e = match self.first_recip.get(&d) {
            Some(&(s1, t1)) => {
                self.ops.mul += 1;
                Ex::Mul(Box::new(Ex::Const(s / s1)), Box::new(Ex::Tmp(t1)))
            }
            None => {
                self.ops.div += 1;
                Ex::Div(Box::new(Ex::Const(s)), Box::new(self.reference(d)))
            }
        };
        let t = self.tmp();
        self.stmts.push(Stmt::Let(t, e));
        self.recip.insert((d, s.to_bits()), t);
        self.first_recip.entry(d).or_insert((s, t));
        t
    }

    /// For `a (y z)` written out inline, `(a y, z)` when this program also computes the
    /// product `a y` elsewhere (so `(a y) z` reuses it), and likewise for `(y z) b`.
    fn shared_pair(&self, a: NodeId, b: NodeId) -> Option<(NodeId, NodeId)> {
        for (x, yz) in [(a, b), (b, a)] {
            if !self.inline(yz) {
                continue;
            }
            let Node::Mul(y, z) = self.g.node(yz) else {
                continue;
            };
            for (y, z) in [(y, z), (z, y)] {
                if let Some(xy) = self.g.find_mul(x, y)
                    && self.uses[xy.index()] > 0
                {
                    return Some((xy, z));
                }
            }
        }
        None
    }

    /// Whether divisions by `d` multiply by a hoisted reciprocal.
    fn shares_reciprocal(&self, d: NodeId) -> bool {
        self.shared_den.get(&d).copied().unwrap_or(0) >= 2 && self.g.as_const(d).is_none()
    }

    /// Whether `id` is written out where it is used (neither a leaf nor a temporary).
    fn inline(&self, id: NodeId) -> bool {
        !self.is_leaf(id) && !self.must_bind(id) && !self.bound.contains_key(&id)
    }

    /// Operations added (negative: saved) by writing `k x` in place of `x`, for `k` a
    /// power of two or its negative (so that `k c` is exact for every constant `c`): the
    /// factor moves into a constant coefficient where one is at hand.
    fn scale_cost(&self, id: NodeId, k: f64) -> i64 {
        if k == 1.0 {
            return 0;
        }
        if let Some(c) = self.g.as_const(id) {
            return if (c * k).is_finite() { 0 } else { 1 };
        }
        if !self.inline(id) {
            return 1;
        }
        match self.g.node(id) {
            Node::Mul(c, _) if self.g.as_const(c).is_some() => {
                let kc = self.g.as_const(c).map_or(0.0, |c| c * k);
                if kc == 1.0 {
                    -1
                } else if kc.is_finite() {
                    0
                } else {
                    1
                }
            }
            Node::Mul(a, b) => self.scale_cost(a, k).min(self.scale_cost(b, k)),
            Node::Add(a, b) | Node::Sub(a, b) => self.scale_cost(a, k) + self.scale_cost(b, k),
            Node::Neg(a) => self.scale_cost(a, -k) - 1,
            Node::Div(a, d) if !self.shares_reciprocal(d) => self.scale_cost(a, k),
            _ => 1,
        }
    }

    /// `k x` as an expression, the factor moved where [`Self::scale_cost`] found it cheapest.
    fn scaled(&mut self, id: NodeId, k: f64) -> Ex {
        let b = Box::new;
        if k == 1.0 {
            return self.reference(id);
        }
        if let Some(c) = self.g.as_const(id)
            && (c * k).is_finite()
        {
            return Ex::Const(c * k);
        }
        let node = self.g.node(id);
        if self.inline(id) {
            match node {
                Node::Mul(c, rest) if self.g.as_const(c).is_some_and(|c| (c * k).is_finite()) => {
                    let kc = self.g.as_const(c).map_or(0.0, |c| c * k);
                    return self.times_const(kc, rest);
                }
                Node::Mul(x, y) if self.g.as_const(x).is_none() => {
                    self.ops.mul += 1;
                    return if self.scale_cost(x, k) <= self.scale_cost(y, k) {
                        Ex::Mul(b(self.scaled(x, k)), b(self.reference(y)))
                    } else {
                        Ex::Mul(b(self.reference(x)), b(self.scaled(y, k)))
                    };
                }
                Node::Add(x, y) => {
                    self.ops.add += 1;
                    return Ex::Add(b(self.scaled(x, k)), b(self.scaled(y, k)));
                }
                Node::Sub(x, y) => {
                    self.ops.add += 1;
                    return Ex::Sub(b(self.scaled(x, k)), b(self.scaled(y, k)));
                }
                Node::Neg(x) => return self.scaled(x, -k),
                Node::Div(x, d) if !self.shares_reciprocal(d) => {
                    self.ops.div += 1;
                    return Ex::Div(b(self.scaled(x, k)), b(self.reference(d)));
                }
                _ => {}
            }
        }
        self.times_const(k, id)
    }

    /// `k x` for a constant `k`: `x`, `-x` or a multiplication.
    fn times_const(&mut self, k: f64, id: NodeId) -> Ex {
        let x = self.reference(id);
        if k == 1.0 {
            x
        } else if k == -1.0 {
            self.ops.neg += 1;
            Ex::Neg(Box::new(x))
        } else {
            self.ops.mul += 1;
            Ex::Mul(Box::new(Ex::Const(k)), Box::new(x))
        }
    }

    /// Picks, for the divisions by each shared denominator `d`, the scale `s` of the
    /// hoisted reciprocal `s / d` they multiply by: a power of two among the numerators'
    /// constant coefficients where that saves multiplications in them. All divisions by `d`
    /// use one scale, or those that gain use `s` and the others 1 when the saved
    /// multiplications pay for the second reciprocal.
    fn choose_scales(&mut self, reach: &[NodeId]) {
        let mut divisions: BTreeMap<NodeId, Vec<(NodeId, NodeId)>> = BTreeMap::new();
        for &id in reach {
            if let Node::Div(x, d) = self.g.node(id)
                && self.shares_reciprocal(d)
            {
                divisions.entry(d).or_default().push((id, x));
            }
        }
        for divs in divisions.into_values() {
            let mut candidates = Vec::new();
            for &(_, x) in &divs {
                self.coefficients(x, &mut candidates);
            }
            candidates.sort_by(f64::total_cmp);
            candidates.dedup();
            // (ops saved, scale, whether divisions that gain nothing keep scale 1)
            let mut best = (0, 1.0, false);
            for s in candidates {
                let costs: Vec<i64> = divs
                    .iter()
                    .map(|&(_, x)| self.scale_cost(x, 1.0 / s))
                    .collect();
                let one: i64 = costs.iter().sum();
                let gainers = costs.iter().filter(|&&c| c < 0).count();
                let mixed: i64 =
                    costs.iter().map(|&c| c.min(0)).sum::<i64>() + i64::from(gainers < costs.len());
                if one < best.0 && one <= mixed {
                    best = (one, s, false);
                } else if mixed < best.0 {
                    best = (mixed, s, true);
                }
            }
            let (_, s, mixed) = best;
            if s == 1.0 {
                continue;
            }
            for &(id, x) in &divs {
                if !mixed || self.scale_cost(x, 1.0 / s) < 0 {
                    self.div_scale.insert(id, s);
                }
            }
        }
    }

    /// The magnitudes of the constant coefficients of `x` that are powers of two, through
    /// the sums and products written out inline.
    fn coefficients(&self, x: NodeId, out: &mut Vec<f64>) {
        if !self.inline(x) {
            return;
        }
        match self.g.node(x) {
            Node::Mul(c, rest) => match self.g.as_const(c) {
                Some(k) => {
                    let k = k.abs();
                    if k.is_normal() && k.to_bits() & ((1 << 52) - 1) == 0 && k != 1.0 {
                        out.push(k);
                    }
                }
                None => {
                    self.coefficients(c, out);
                    self.coefficients(rest, out);
                }
            },
            Node::Add(a, b) | Node::Sub(a, b) => {
                self.coefficients(a, out);
                self.coefficients(b, out);
            }
            Node::Neg(a) => self.coefficients(a, out),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{Point, evaluate};
    use crate::expr::{eval_binary, eval_unary};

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
        let p = lower(g, roots);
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
        crate::pairs::share_pairs(&mut p, 1);
        let after = run(&p, &at);
        assert!(
            (after[0] - before[0]).abs() <= 1e-15 * before[0].abs(),
            "{p:?}"
        );
        // x0 (x1 + x1 x2), beside the statement t0.
        assert_eq!(p.ops.mul, 3, "{p:?}");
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
            let p = lower(&g, &roots);
            let x: Vec<f64> = xs.iter().map(|&v| f64::from(v)).collect();
            let at = Point { x: x.clone(), u: vec![], p: vec![] };
            let want = evaluate(&g, &roots, &at);
            let got = run(&p, &x);
            proptest::prop_assert_eq!(want, got, "{:?}", p);
        }
    }
}
