//! The expression DAG: hash-consed nodes with constant folding and safe local simplification.
//!
//! Every node lives once in a [`Graph`]: building a node that is structurally equal to an
//! existing one returns the existing [`NodeId`], so common subexpressions are shared by
//! construction. Children are always created before their parents, so node ids are a
//! topological order: evaluating nodes by increasing id is always valid.
//!
//! # Simplifications
//! The constructors apply only local rewrites whose condition is proven for every finite
//! value of the variables, with the facts of [`crate::domain`] (whether a node is defined,
//! its possible signs; overflow is not modelled):
//! - constant folding, when the folded value is finite (otherwise the node is kept, so a
//!   literal `0.0 / 0.0` stays NaN);
//! - `x + 0 = x`, `x - 0 = x`, `0 - x = -x`, `x + (-y) = x - y`, `x - (-y) = x + y`, and
//!   `x - x = 0` for a defined `x` (not `ln(b) - ln(b)`, NaN for b < 0);
//! - `x * 1 = x`, `x * -1 = -x`, `x * 0 = 0` for a defined `x`, `c1 * (c2 * x) = (c1 c2) * x`,
//!   `(-x) * y = -(x y)`, `x * x = x^2`, `x^m * x^n = x^(m+n)` for `m, n > 0`;
//! - `x / 1 = x`, `(-x) / y = -(x / y)`, and `0 / x = 0`, `x / x = 1` for a defined `x` that
//!   cannot be 0 (`exp(a)`, `1 + a^2`, a nonzero constant);
//! - `-(-x) = x`, `-(x - y) = y - x`;
//! - `x^0 = 1`, `x^1 = x`, `(x^m)^n = x^(m n)`, `(-x)^n = x^n` for even `n`;
//! - collecting like terms, `k1 r + k2 r = (k1 + k2) r`, except to 0 for an undefined `r`;
//! - `if c { a } else { a } = a`, and a constant condition picks its branch.
//!
//! Commutative operands (`+`, `*`, `min`, `max`) are ordered by id, so `a + b` and `b + a`
//! are one node. Products are one node per multiset of factors (up to eight, flattened
//! through nested products, powers of one base added): the first product built of those
//! factors keeps its association and every later one with the same factors is that node,
//! so `k cos(x) cos(y)` and `cos(y) (k cos(x))` are shared (products with a sum among their
//! factors are left as they come).

use crate::domain::{self, Facts};
use rustc_hash::FxHashMap;

/// Index of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub(crate) u32);

impl NodeId {
    /// The position of the node in its graph.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A leaf variable: a state, an input or a parameter, by its position in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// `x[i]`.
    State(usize),
    /// `u[i]`.
    Input(usize),
    /// The i-th parameter.
    Param(usize),
}

/// Functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// Square root.
    Sqrt,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Hyperbolic tangent.
    Tanh,
    /// Absolute value.
    Abs,
    /// Arcsine.
    Asin,
    /// Arccosine.
    Acos,
    /// Arctangent.
    Atan,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
    /// Cube root.
    Cbrt,
}

/// Functions of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func2 {
    /// `a.powf(b)`.
    Powf,
    /// `a.atan2(b)`: the angle of the point (b, a).
    Atan2,
    /// `a.min(b)`.
    Min,
    /// `a.max(b)`.
    Max,
    /// `a.hypot(b)`: `sqrt(a^2 + b^2)` without overflow.
    Hypot,
}

/// Comparison in a piecewise expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl Cmp {
    /// Applies the comparison.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
        }
    }
}

/// One node of the DAG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A finite constant, stored by its bits (`-0.0` is normalised to `0.0`).
    Const(u64),
    /// A state, input or parameter.
    Var(Var),
    /// `a + b`
    Add(NodeId, NodeId),
    /// `a - b`
    Sub(NodeId, NodeId),
    /// `a * b`
    Mul(NodeId, NodeId),
    /// `a / b`
    Div(NodeId, NodeId),
    /// `-a`
    Neg(NodeId),
    /// `a.powi(n)`
    Powi(NodeId, i32),
    /// `f(a)`
    Unary(Func, NodeId),
    /// `f(a, b)`
    Binary(Func2, NodeId, NodeId),
    /// `if a cmp b { then } else { otherwise }`: `[a, b, then, otherwise]`.
    Select(Cmp, [NodeId; 4]),
}

impl Node {
    /// The node's operands, in order.
    pub fn children(&self) -> impl Iterator<Item = NodeId> {
        let (arr, n): ([NodeId; 4], usize) = match *self {
            Node::Const(_) | Node::Var(_) => ([NodeId(0); 4], 0),
            Node::Neg(a) | Node::Powi(a, _) | Node::Unary(_, a) => ([a, a, a, a], 1),
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Binary(_, a, b) => ([a, b, a, b], 2),
            Node::Select(_, c) => (c, 4),
        };
        arr.into_iter().take(n)
    }
}

/// The node budget of a model's graph before its functions are counted: the least budget of
/// every generation whose limit is not set ([`crate::Options::node_limit`]).
pub const DEFAULT_NODE_LIMIT: usize = 1 << 20;

/// Nodes the default budget adds for each entry of the functions a model asks for (see
/// [`crate::Options::node_limit`]).
pub const NODES_PER_ENTRY: usize = 8;

/// A hash-consed expression DAG.
///
/// The graph has a node budget: once it is exceeded, constructors stop allocating and return
/// a placeholder, and [`Graph::over_budget`] reports it, so a blow-up costs bounded memory and
/// is turned into an error by the caller at its next check.
#[derive(Clone, Debug)]
pub struct Graph {
    nodes: Vec<Node>,
    /// `inputs[i]`: bit j set when node i depends on input j (inputs 64 and up share bit 63).
    inputs: Vec<u64>,
    /// `vars[i]`: the bits (see [`var_bit`]) of the variables node i depends on.
    vars: Vec<u64>,
    /// `facts[i]`: whether node i is defined and its possible signs (see [`crate::domain`]).
    facts: Vec<Facts>,

    index: FxHashMap<Node, NodeId>,
    /// Products of two or more non-constant factors by the hash of their multiset of
    /// factors (see [`Graph::product`]).
    products: FxHashMap<u64, NodeId>,
    limit: usize,
    over_budget: bool,
}

/// A point in a graph's growth ([`Graph::mark`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mark {
    len: usize,
    over_budget: bool,
}

impl Default for Graph {
    fn default() -> Self {
        Graph::with_limit(DEFAULT_NODE_LIMIT)
    }
}

/// One bit per variable, shared by several when there are many (states take bits 0-31,
/// inputs 32-47, parameters 48-63), so that a clear bit proves independence.
pub(crate) fn var_bit(v: Var) -> u64 {
    match v {
        Var::State(i) => 1 << (i % 32),
        Var::Input(j) => 1 << (32 + j % 16),
        Var::Param(k) => 1 << (48 + k % 16),
    }
}

/// The node of the constant 0 in every graph.
const ZERO: NodeId = NodeId(0);
/// The node of the constant 1 in every graph.
const ONE: NodeId = NodeId(1);

fn canonical_bits(v: f64) -> u64 {
    if v == 0.0 { 0 } else { v.to_bits() }
}

impl Graph {
    /// An empty graph holding at most `limit` nodes.
    pub fn with_limit(limit: usize) -> Self {
        let mut g = Graph {
            nodes: Vec::new(),
            inputs: Vec::new(),
            vars: Vec::new(),
            facts: Vec::new(),

            index: FxHashMap::default(),
            products: FxHashMap::default(),
            limit,
            over_budget: false,
        };
        g.constant(0.0);
        g.constant(1.0);
        g
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the graph holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node budget.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// Sets the node budget (a graph already past it stays as it is, and its next node is
    /// refused).
    pub(crate) fn set_limit(&mut self, limit: usize) {
        self.limit = limit;
    }

    /// True once a constructor was refused for lack of budget.
    pub fn over_budget(&self) -> bool {
        self.over_budget
    }

    /// Every node the `roots` reach (themselves included), each once, in id order: children
    /// before the nodes that use them.
    pub fn reachable(&self, roots: &[NodeId]) -> Vec<NodeId> {
        let Some(top) = roots.iter().max() else {
            return Vec::new();
        };
        let mut seen = vec![false; top.index() + 1];
        let mut reached = Vec::new();
        let mut stack = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            reached.push(id);
            stack.extend(self.node(id).children());
        }
        reached.sort_unstable();
        reached
    }

    /// The node behind an id.
    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id.index()]
    }

    /// The value of a constant node.
    pub fn as_const(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn is_const(&self, id: NodeId, v: f64) -> bool {
        self.as_const(id) == Some(v)
    }

    fn intern(&mut self, node: Node) -> NodeId {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        if self.nodes.len() >= self.limit {
            self.over_budget = true;
            return self.constant(0.0);
        }
        let mask = match node {
            Node::Var(Var::Input(j)) => 1u64 << j.min(63),
            _ => node.children().fold(0, |m, c| m | self.inputs[c.index()]),
        };
        let vars = match node {
            Node::Var(v) => var_bit(v),
            _ => node.children().fold(0, |m, c| m | self.vars[c.index()]),
        };
        let facts = domain::facts(&node, |c| self.facts[c]);
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.inputs.push(mask);
        self.vars.push(vars);
        self.facts.push(facts);
        self.index.insert(node, id);
        id
    }

    /// Where the graph stands, for [`Graph::truncate`].
    pub(crate) fn mark(&self) -> Mark {
        Mark {
            len: self.nodes.len(),
            over_budget: self.over_budget,
        }
    }

    /// Forgets every node made since `mark` (and a budget refused since), as if they had
    /// never been asked for.
    pub(crate) fn truncate(&mut self, mark: Mark) {
        if mark.len < self.nodes.len() {
            for node in self.nodes.drain(mark.len..) {
                self.index.remove(&node);
            }
            self.inputs.truncate(mark.len);
            self.vars.truncate(mark.len);
            self.facts.truncate(mark.len);
        }
        self.over_budget = mark.over_budget;
    }

    /// The bits of the variables a node depends on: where a bit of [`var_bit`] is clear,
    /// the node does not depend on any variable with that bit.
    pub(crate) fn var_mask(&self, id: NodeId) -> u64 {
        self.vars[id.index()]
    }

    /// The node `a * b` if the graph holds it (operands in either order).
    pub(crate) fn find_mul(&self, a: NodeId, b: NodeId) -> Option<NodeId> {
        let (a, b) = Self::ordered(a, b);
        self.index.get(&Node::Mul(a, b)).copied()
    }

    /// Whether a node is defined and which signs it can take.
    pub(crate) fn facts(&self, id: NodeId) -> Facts {
        self.facts[id.index()]
    }

    fn defined(&self, id: NodeId) -> bool {
        self.facts(id).defined
    }

    /// True when the node depends on any input.
    pub fn depends_on_inputs(&self, id: NodeId) -> bool {
        self.inputs[id.index()] != 0
    }

    /// A constant. Non-finite values are allowed only through folding-free paths; callers
    /// fold only finite results.
    pub fn constant(&mut self, v: f64) -> NodeId {
        // 0 and 1 are the first two nodes of every graph: the differentiator asks for them
        // constantly.
        if v == 0.0 && self.nodes.len() > ZERO.index() {
            return ZERO;
        }
        if v == 1.0 && self.nodes.len() > ONE.index() {
            return ONE;
        }
        let node = Node::Const(canonical_bits(v));
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let facts = domain::facts(&node, |c| self.facts[c]);
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.inputs.push(0);
        self.vars.push(0);
        self.facts.push(facts);
        self.index.insert(node, id);
        id
    }

    /// A variable leaf.
    pub fn var(&mut self, v: Var) -> NodeId {
        self.intern(Node::Var(v))
    }

    fn fold(&mut self, v: f64) -> Option<NodeId> {
        v.is_finite().then(|| self.constant(v))
    }

    fn ordered(a: NodeId, b: NodeId) -> (NodeId, NodeId) {
        if a <= b { (a, b) } else { (b, a) }
    }

    /// `a + b`
    pub fn add(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.sum(a, 1.0, b)
    }

    /// `a - b`
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if a == b && self.defined(a) {
            return self.constant(0.0);
        }
        self.sum(a, -1.0, b)
    }

    /// `a + sign b` for `sign = ±1`, collecting like terms one level deep.
    fn sum(&mut self, a: NodeId, sign: f64, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b))
            && let Some(c) = self.fold(x + sign * y)
        {
            return c;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return if sign > 0.0 { b } else { self.neg(b) };
        }
        if let Some(id) = self.collect_like_terms(a, sign, b) {
            return id;
        }
        // Signs move into the operator: a + (-y) = a - y, a - (-y) = a + y, (-x) + b = b - x.
        if let Node::Neg(y) = self.node(b) {
            return self.sum(a, -sign, y);
        }
        if sign > 0.0
            && let Node::Neg(x) = self.node(a)
        {
            return self.sub(b, x);
        }
        // A common constant factor comes out: c x ± c y = c (x ± y).
        let (ca, ra) = self.split_coefficient(a);
        let (cb, rb) = self.split_coefficient(b);
        // So does a common factor: ka (f x) ± kb (f y) = f (ka x ± kb y), and
        // ka (f x) ± kb f = f (ka x ± kb).
        if let Some((f, x, y)) = self.common_factor(ra, rb) {
            let (kx, ky) = (self.constant(ca), self.constant(cb));
            let x = self.mul(kx, x);
            let y = self.mul(ky, y);
            let inner = self.sum(x, sign, y);
            return self.mul(f, inner);
        }
        if ca != 1.0 && ca.abs() == cb.abs() {
            let s = if ca == cb { sign } else { -sign };
            let inner = self.sum(ra, s, rb);
            let c = self.constant(ca);
            return self.mul(c, inner);
        }
        if sign > 0.0 {
            let (a, b) = Self::ordered(a, b);
            self.intern(Node::Add(a, b))
        } else {
            self.intern(Node::Sub(a, b))
        }
    }

    /// `(f, x, y)` with `a = f x` and `b = f y` (`x` or `y` may be the constant 1), when `a`
    /// and `b` are distinct and share a non-constant factor.
    fn common_factor(&mut self, a: NodeId, b: NodeId) -> Option<(NodeId, NodeId, NodeId)> {
        let factors = |g: &Self, id: NodeId| match g.node(id) {
            Node::Mul(p, q) => [(p, Some(q)), (q, Some(p))],
            _ => [(id, None), (id, None)],
        };
        if a == b {
            return None;
        }
        for (fa, xa) in factors(self, a) {
            for (fb, xb) in factors(self, b) {
                if fa == fb && self.as_const(fa).is_none() && (xa.is_some() || xb.is_some()) {
                    let one = self.constant(1.0);
                    return Some((fa, xa.unwrap_or(one), xb.unwrap_or(one)));
                }
            }
        }
        None
    }

    /// `(c, rest)` for a node `Mul(Const c, rest)` or `Neg(rest)` (c = -1), else `(1, id)`.
    fn split_coefficient(&self, id: NodeId) -> (f64, NodeId) {
        match self.node(id) {
            Node::Mul(c, rest) => match self.as_const(c) {
                Some(k) => (k, rest),
                None => (1.0, id),
            },
            Node::Neg(rest) => (-1.0, rest),
            _ => (1.0, id),
        }
    }

    /// The weighted terms of a sum, flattened through `+`, `-` and constant multiples of
    /// sums (`c (x + y)`) up to `MAX_TERMS` terms.
    fn terms(&self, id: NodeId, weight: f64, out: &mut Vec<(f64, NodeId)>) {
        const MAX_TERMS: usize = 6;
        if out.len() < MAX_TERMS {
            match self.node(id) {
                Node::Add(x, y) => {
                    self.terms(x, weight, out);
                    self.terms(y, weight, out);
                    return;
                }
                Node::Sub(x, y) => {
                    self.terms(x, weight, out);
                    self.terms(y, -weight, out);
                    return;
                }
                Node::Mul(c, rest) if matches!(self.node(rest), Node::Add(..) | Node::Sub(..)) => {
                    if let Some(k) = self.as_const(c) {
                        self.terms(rest, weight * k, out);
                        return;
                    }
                }
                _ => {}
            }
        }
        out.push((weight, id));
    }

    /// `acc + k t` for a constant weight `k`.
    fn add_weighted(&mut self, acc: NodeId, k: f64, t: NodeId) -> NodeId {
        if k == 1.0 || k == -1.0 {
            return self.sum(acc, k, t);
        }
        let kc = self.constant(k.abs());
        let kt = self.mul(kc, t);
        self.sum(acc, k.signum(), kt)
    }

    /// `k1 r ± k2 r = (k1 ± k2) r` between a term of `a` and a term of `b` (sums flattened a
    /// few levels deep), if such a pair exists; the other terms are added back in order.
    fn collect_like_terms(&mut self, a: NodeId, sign: f64, b: NodeId) -> Option<NodeId> {
        let mut terms = Vec::new();
        self.terms(a, 1.0, &mut terms);
        let na = terms.len();
        self.terms(b, sign, &mut terms);
        // Weights multiply through `c (x + y)` and may overflow: then no rewrite.
        if terms.iter().any(|(w, _)| !w.is_finite()) {
            return None;
        }
        let split = |g: &Self, (s, t): (f64, NodeId)| {
            let (c, r) = g.split_coefficient(t);
            (s * c, r)
        };
        for i in 0..na {
            let (ki, ri) = split(self, terms[i]);
            if self.as_const(ri).is_some() {
                continue;
            }
            for j in na..terms.len() {
                let (kj, rj) = split(self, terms[j]);
                if ri != rj {
                    continue;
                }
                // MAX r + MAX r stays as it is: an infinite coefficient is no constant.
                let Some(k) = self.fold(ki + kj) else {
                    continue;
                };
                // r - r = 0 only where r is defined (`ln(b) - ln(b)` is NaN for b < 0).
                if self.is_const(k, 0.0) && !self.defined(ri) {
                    continue;
                }
                let mut acc = self.mul(k, ri);
                for (m, &(w, t)) in terms.iter().enumerate() {
                    if m != i && m != j {
                        acc = self.add_weighted(acc, w, t);
                    }
                }
                return Some(acc);
            }
        }
        None
    }

    /// `a * b`
    pub fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        // Constants go first, so the constant checks below look at `a` only.
        let (a, b) = if self.as_const(b).is_some() && self.as_const(a).is_none() {
            (b, a)
        } else {
            (a, b)
        };
        if let Some(x) = self.as_const(a) {
            if let Some(y) = self.as_const(b)
                && let Some(c) = self.fold(x * y)
            {
                return c;
            }
            if x == 0.0 && self.defined(b) {
                return a;
            }
            if x == 1.0 {
                return b;
            }
            if x == -1.0 {
                return self.neg(b);
            }
            if let Node::Mul(c, rest) = self.node(b)
                && let Some(y) = self.as_const(c)
                && let Some(k) = self.fold(x * y)
            {
                return self.mul(k, rest);
            }
            if let Node::Neg(rest) = self.node(b)
                && let Some(k) = self.fold(-x)
            {
                return self.mul(k, rest);
            }
            return self.intern(Node::Mul(a, b));
        }
        if let Node::Neg(x) = self.node(a) {
            let m = self.mul(x, b);
            return self.neg(m);
        }
        if let Node::Neg(y) = self.node(b) {
            let m = self.mul(a, y);
            return self.neg(m);
        }
        // Constant factors float to the front: x * (c y) = c (x y).
        if let Node::Mul(c, rest) = self.node(b)
            && self.as_const(c).is_some()
        {
            let m = self.mul(a, rest);
            return self.mul(c, m);
        }
        if let Node::Mul(c, rest) = self.node(a)
            && self.as_const(c).is_some()
        {
            let m = self.mul(rest, b);
            return self.mul(c, m);
        }
        let (pa, ea) = self.as_power(a);
        let (pb, eb) = self.as_power(b);
        if pa == pb
            && ea > 0
            && eb > 0
            && let Some(e) = ea.checked_add(eb)
        {
            return self.powi(pa, e);
        }
        self.product(a, b)
    }

    /// The factors of a product without constant factor, flattened through its `Mul`
    /// nodes, appended to `out`; false (and `out` unspecified) past `MAX_FACTORS`.
    fn factors(&self, id: NodeId, out: &mut Vec<NodeId>) -> bool {
        const MAX_FACTORS: usize = 8;
        match self.node(id) {
            Node::Mul(x, y) if self.as_const(x).is_none() => {
                self.factors(x, out) && self.factors(y, out)
            }
            _ => {
                out.push(id);
                out.len() <= MAX_FACTORS
            }
        }
    }

    /// The factors of `a b` (neither constant) as a multiset: bases sorted by node id with
    /// their exponents, positive powers of one base added. `None` past `MAX_FACTORS`.
    fn factor_key(&self, a: NodeId, b: NodeId) -> Option<Vec<(NodeId, i32)>> {
        let mut fs = Vec::new();
        if !(self.factors(a, &mut fs) && self.factors(b, &mut fs)) {
            return None;
        }
        let mut powers: Vec<(NodeId, i32)> = fs.iter().map(|&f| self.as_power(f)).collect();
        powers.sort_unstable();
        let mut key: Vec<(NodeId, i32)> = Vec::with_capacity(powers.len());
        for (base, e) in powers {
            if let Some(last) = key.last_mut()
                && last.0 == base
                && last.1 > 0
                && e > 0
                && let Some(sum) = last.1.checked_add(e)
            {
                last.1 = sum;
                continue;
            }
            key.push((base, e));
        }
        Some(key)
    }

    /// The product node `a b` (`a`, `b` not constant, one a product or a power), one node for every order and
    /// association of the same factors: the first product built of a multiset of factors
    /// is kept (with its association), and any later product of the same factors, such as
    /// `cos(y) (k cos(x))` after `cos(x) (k cos(y))`, is that node.
    fn product(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let is_prod = |g: &Self, id: NodeId| match g.node(id) {
            Node::Mul(x, _) => g.as_const(x).is_none(),
            Node::Powi(_, n) => n > 0,
            _ => false,
        };
        let (a, b) = Self::ordered(a, b);
        if self.index.contains_key(&Node::Mul(a, b)) || !(is_prod(self, a) || is_prod(self, b)) {
            return self.intern(Node::Mul(a, b));
        }
        let Some(key) = self.factor_key(a, b) else {
            return self.intern(Node::Mul(a, b));
        };
        let hash = {
            use std::hash::{Hash, Hasher};
            let mut h = rustc_hash::FxHasher::default();
            key.hash(&mut h);
            h.finish()
        };
        // A hit is checked (a hash may collide, and truncation may have reused the id).
        // Products with a sum among their factors keep the association they come in: the
        // only such merge on the winged cone (x0 sin(gamma) and a sum, in two associations)
        // made f_g four operations longer.
        if !key
            .iter()
            .any(|&(f, _)| matches!(self.node(f), Node::Add(..) | Node::Sub(..)))
            && let Some(&id) = self.products.get(&hash)
            && id.index() < self.nodes.len()
            && let Node::Mul(x, y) = self.node(id)
            && self.as_const(x).is_none()
            && self.factor_key(x, y).as_ref() == Some(&key)
        {
            return id;
        }
        let id = self.intern(Node::Mul(a, b));
        if matches!(self.node(id), Node::Mul(..)) {
            self.products.insert(hash, id);
        }
        id
    }

    fn as_power(&self, id: NodeId) -> (NodeId, i32) {
        match self.node(id) {
            Node::Powi(base, n) => (base, n),
            _ => (id, 1),
        }
    }

    /// `a / b`
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b))
            && let Some(c) = self.fold(x / y)
        {
            return c;
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        if self.is_const(a, 0.0) && self.facts(b).nonzero() {
            return a;
        }
        if a == b && self.facts(a).nonzero() {
            return self.constant(1.0);
        }
        if let Node::Neg(x) = self.node(a) {
            let q = self.div(x, b);
            return self.neg(q);
        }
        if let Node::Neg(y) = self.node(b) {
            let q = self.div(a, y);
            return self.neg(q);
        }
        self.intern(Node::Div(a, b))
    }

    /// `-a`
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        if let Some(x) = self.as_const(a) {
            return self.constant(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            Node::Mul(c, rest) if self.as_const(c).is_some() => {
                let k = self.as_const(c).map_or(0.0, |v| -v);
                let k = self.constant(k);
                self.mul(k, rest)
            }
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a.powi(n)`. No node has the exponent `i32::MIN` (whose negation and predecessor
    /// overflow): `a^MIN` is built as `a^-MAX / a`.
    pub fn powi(&mut self, a: NodeId, n: i32) -> NodeId {
        if n == 0 {
            return self.constant(1.0);
        }
        if n == i32::MIN {
            let p = self.powi(a, -i32::MAX);
            return self.div(p, a);
        }
        if n == 1 {
            return a;
        }
        if let Some(x) = self.as_const(a)
            && let Some(c) = self.fold(x.powi(n))
        {
            return c;
        }
        match self.node(a) {
            Node::Powi(base, m) => match m.checked_mul(n) {
                Some(k) => self.powi(base, k),
                None => self.intern(Node::Powi(a, n)),
            },
            Node::Neg(x) if n % 2 == 0 => self.powi(x, n),
            _ => self.intern(Node::Powi(a, n)),
        }
    }

    /// `f(a)`
    pub fn unary(&mut self, f: Func, a: NodeId) -> NodeId {
        if let Some(x) = self.as_const(a)
            && let Some(c) = self.fold(eval_unary(f, x))
        {
            return c;
        }
        self.intern(Node::Unary(f, a))
    }

    /// `f(a, b)`
    pub fn binary(&mut self, f: Func2, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b))
            && let Some(c) = self.fold(eval_binary(f, x, y))
        {
            return c;
        }
        match f {
            Func2::Min | Func2::Max if a == b => a,
            Func2::Min | Func2::Max | Func2::Hypot => {
                let (a, b) = Self::ordered(a, b);
                self.intern(Node::Binary(f, a, b))
            }
            Func2::Powf | Func2::Atan2 => self.intern(Node::Binary(f, a, b)),
        }
    }

    /// `if a cmp b { then } else { otherwise }`
    pub fn select(
        &mut self,
        cmp: Cmp,
        a: NodeId,
        b: NodeId,
        then: NodeId,
        otherwise: NodeId,
    ) -> NodeId {
        if then == otherwise {
            return then;
        }
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return if cmp.holds(x, y) { then } else { otherwise };
        }
        // A factor common to both branches comes out: if c { k1 y } else { k2 y } = (if c
        // { k1 } else { k2 }) y, so derivatives of one piecewise node share one selection.
        if let (Node::Mul(t1, t2), Node::Mul(e1, e2)) = (self.node(then), self.node(otherwise)) {
            let common = if t2 == e2 {
                Some((t2, t1, e1))
            } else if t1 == e1 {
                Some((t1, t2, e2))
            } else if t1 == e2 {
                Some((t1, t2, e1))
            } else if t2 == e1 {
                Some((t2, t1, e2))
            } else {
                None
            };
            if let Some((y, k1, k2)) = common {
                let inner = self.select(cmp, a, b, k1, k2);
                return self.mul(inner, y);
            }
        }
        self.intern(Node::Select(cmp, [a, b, then, otherwise]))
    }

    /// Rebuilds a node from new children through the simplifying constructors.
    pub(crate) fn rebuild(&mut self, node: Node, kids: &[NodeId]) -> NodeId {
        match node {
            Node::Const(_) | Node::Var(_) => self.intern(node),
            Node::Add(..) => self.add(kids[0], kids[1]),
            Node::Sub(..) => self.sub(kids[0], kids[1]),
            Node::Mul(..) => self.mul(kids[0], kids[1]),
            Node::Div(..) => self.div(kids[0], kids[1]),
            Node::Neg(_) => self.neg(kids[0]),
            Node::Powi(_, n) => self.powi(kids[0], n),
            Node::Unary(f, _) => self.unary(f, kids[0]),
            Node::Binary(f, ..) => self.binary(f, kids[0], kids[1]),
            Node::Select(c, _) => self.select(c, kids[0], kids[1], kids[2], kids[3]),
        }
    }

    /// Replaces variables by nodes everywhere below `root` and simplifies the result.
    pub fn substitute(&mut self, root: NodeId, with: &FxHashMap<Var, NodeId>) -> NodeId {
        let mut memo = FxHashMap::default();
        let bits = with.keys().fold(0, |m, &v| m | var_bit(v));
        self.substitute_memo(root, with, bits, &mut memo)
    }

    fn substitute_memo(
        &mut self,
        id: NodeId,
        with: &FxHashMap<Var, NodeId>,
        bits: u64,
        memo: &mut FxHashMap<NodeId, NodeId>,
    ) -> NodeId {
        // A node that holds none of the substituted variables stays as it is.
        if self.var_mask(id) & bits == 0 {
            return id;
        }
        if let Some(&done) = memo.get(&id) {
            return done;
        }
        let node = self.node(id);
        let out = match node {
            Node::Var(v) => with.get(&v).copied().unwrap_or(id),
            Node::Const(_) => id,
            _ => {
                let mut kids = [NodeId(0); 4];
                let mut n = 0;
                for child in node.children() {
                    kids[n] = self.substitute_memo(child, with, bits, memo);
                    n += 1;
                }
                self.rebuild(node, &kids[..n])
            }
        };
        memo.insert(id, out);
        out
    }

    /// True when `var` occurs below `root`.
    pub fn depends_on(&self, root: NodeId, var: Var) -> bool {
        self.reachable(&[root])
            .into_iter()
            .any(|id| self.node(id) == Node::Var(var))
    }
}

/// Evaluates a function of one argument.
pub fn eval_unary(f: Func, x: f64) -> f64 {
    (crate::math::unary(f).value)(x, 0.0)
}

/// Evaluates a function of two arguments.
pub fn eval_binary(f: Func2, x: f64, y: f64) -> f64 {
    (crate::math::binary(f).value)(x, y)
}
