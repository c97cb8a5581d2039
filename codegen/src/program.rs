//! Straight-line programs: the nodes of one generated function, scheduled once each.
//!
//! The DAG already shares structurally equal subexpressions across every output of a
//! function (hash-consing is the CSE). Lowering a function to a [`Program`] adds what the DAG
//! cannot express:
//! - a node used more than once is computed once into a temporary; a node used once is
//!   written inline where it is used;
//! - integer powers become multiplications that share a table of powers of their base
//!   (`x^2`, then `x^3 = x^2 x`), and `x^-n` is `1 / x^n`;
//! - a denominator shared by several divisions is inverted once and multiplied;
//! - `sin` and `cos` of one argument come from one `sin_cos` call.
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
    uses: FxHashMap<NodeId, usize>,
    bound: FxHashMap<NodeId, usize>,
    /// `powers[base][n]` = temporary holding `base^n`.
    powers: FxHashMap<NodeId, BTreeMap<i32, usize>>,
    recip: FxHashMap<NodeId, usize>,
    shared_den: FxHashMap<NodeId, usize>,
    sincos: FxHashMap<NodeId, (Option<NodeId>, Option<NodeId>)>,
    stmts: Vec<Stmt>,
    ops: OpCount,
    next: usize,
}

/// Lowers the given roots of `g` to a straight-line program.
pub fn lower(g: &Graph, roots: &[NodeId]) -> Program {
    let mut reach: Vec<NodeId> = Vec::new();
    let mut seen: FxHashMap<NodeId, ()> = FxHashMap::default();
    let mut stack: Vec<NodeId> = roots.to_vec();
    while let Some(id) = stack.pop() {
        if seen.insert(id, ()).is_some() {
            continue;
        }
        reach.push(id);
        stack.extend(g.node(id).children());
    }
    reach.sort_unstable();
    let mut l = Lowering {
        g,
        uses: FxHashMap::default(),
        bound: FxHashMap::default(),
        powers: FxHashMap::default(),
        recip: FxHashMap::default(),
        shared_den: FxHashMap::default(),
        sincos: FxHashMap::default(),
        stmts: Vec::new(),
        ops: OpCount::default(),
        next: 0,
    };
    for &r in roots {
        *l.uses.entry(r).or_default() += 1;
    }
    for &id in &reach {
        let node = g.node(id);
        for c in node.children() {
            *l.uses.entry(c).or_default() += 1;
        }
        match node {
            Node::Div(_, d) => *l.shared_den.entry(d).or_default() += 1,
            Node::Unary(Func::Sin, a) => l.sincos.entry(a).or_default().0 = Some(id),
            Node::Unary(Func::Cos, a) => l.sincos.entry(a).or_default().1 = Some(id),
            _ => {}
        }
    }
    for &id in &reach {
        if l.must_bind(id) {
            l.bind(id);
        }
    }
    let outputs = roots.iter().map(|&r| l.reference(r)).collect();
    Program {
        stmts: l.stmts,
        outputs,
        ops: l.ops,
    }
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
        let many = self.uses.get(&id).copied().unwrap_or(0) >= 2;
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
                Ex::Mul(b(self.reference(x)), b(self.reference(y)))
            }
            Node::Div(x, d) => {
                let shared = self.shared_den.get(&d).copied().unwrap_or(0) >= 2;
                if shared && !matches!(self.g.node(d), Node::Const(_)) {
                    let r = self.reciprocal(d);
                    if self.g.as_const(x) == Some(1.0) {
                        return Ex::Tmp(r);
                    }
                    self.ops.mul += 1;
                    Ex::Mul(b(self.reference(x)), b(Ex::Tmp(r)))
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

    fn reciprocal(&mut self, d: NodeId) -> usize {
        if let Some(&t) = self.recip.get(&d) {
            return t;
        }
        let e = self.reference(d);
        self.ops.div += 1;
        let t = self.tmp();
        self.stmts
            .push(Stmt::Let(t, Ex::Div(Box::new(Ex::Const(1.0)), Box::new(e))));
        self.recip.insert(d, t);
        t
    }
}
