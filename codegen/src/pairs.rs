//! Sharing of repeated factor pairs across the products of a program.
//!
//! After lowering, a product written out inline is a chain of factors (`a * b * c`, however
//! it is associated). Two chains that both hold the factors `a` and `b` can share their
//! product: `let t = a * b;` and each chain multiplies by `t` instead, saving one
//! multiplication per chain but the first. The pass greedily takes the pair found in the
//! most chains (ties: the pair seen first), until no pair is in two chains. Likewise a
//! factor common to several terms of a sum comes out: `a x + a y = a (x + y)`. Factors are
//! compared as temporaries, leaves and constants; anything else is one factor of its own.
//! Products inside the branches of a piecewise expression are left alone (only one branch
//! runs, and a shared factor would be computed for either).
//!
//! Reassociating a product changes its rounding, by a few ulps at most; the derivatives
//! are exact symbolically and the verifier checks the numbers.

use crate::balance;
use crate::expr::{Cmp, Func, Func2, Var};
use crate::program::{Ex, Program, Stmt};
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};

/// A factor that can be compared: a temporary, a leaf or a constant (by its bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Atom {
    Tmp(usize),
    Var(Var),
    Const(u64),
}

impl Atom {
    fn of(e: &Ex) -> Option<Atom> {
        match e {
            Ex::Tmp(t) => Some(Atom::Tmp(*t)),
            Ex::Var(v) => Some(Atom::Var(*v)),
            Ex::Const(c) => Some(Atom::Const(c.to_bits())),
            _ => None,
        }
    }

    fn ex(self) -> Ex {
        match self {
            Atom::Tmp(t) => Ex::Tmp(t),
            Atom::Var(v) => Ex::Var(v),
            Atom::Const(c) => Ex::Const(f64::from_bits(c)),
        }
    }
}

/// Shares repeated factor pairs between the products of `p` and common factors between
/// the terms of its sums, then numbers the temporaries in the order they are defined.
pub fn share_pairs(p: &mut Program, next_tmp: usize) {
    let mut pass = Pass::new(p, next_tmp);
    loop {
        let factored = pass.factor_all();
        let shared = pass.share_all();
        if factored == 0 && shared == 0 {
            break;
        }
        p.ops.mul -= factored + shared;
    }
    pass.write_back(p);
    renumber(p);
}

/// An expression of the pass: products and sums are n-ary and live in the pass's arenas.
enum Nx {
    Atom(Atom),
    Prod(usize),
    Sum(usize),
    Div(Box<Nx>, Box<Nx>),
    Neg(Box<Nx>),
    Call(Func, Box<Nx>),
    Call2(Func2, Box<Nx>, Box<Nx>),
    /// The comparison's operands, then the branches (left alone).
    Select(Cmp, Box<[Nx; 2]>, Box<[Ex; 2]>),
}

enum NStmt {
    Let(usize, Nx),
    SinCos(usize, usize, Nx),
}

/// Sums of more terms are not factored, products of more atoms not paired: the greedy
/// searches grow with the square of the length, and a hostile model must not stall the
/// build. Real models stay far below both.
const MAX_TERMS_FACTORED: usize = 256;
const MAX_FACTORS_PAIRED: usize = 32;

/// Where the program's outputs sit, as a statement id.
const OUTPUTS: usize = usize::MAX;

type Pair = (Atom, Atom);

struct Pass {
    /// Products by id: their factors (at least one).
    prods: Vec<Vec<Nx>>,
    /// The statement each product sits in.
    prod_site: Vec<usize>,
    /// Sums by id: signed terms, at least one positive.
    sums: Vec<Vec<(bool, Nx)>>,
    /// The statement each sum sits in.
    sum_site: Vec<usize>,
    /// Statements by id, and their order.
    stmts: Vec<Option<NStmt>>,
    order: Vec<usize>,
    outputs: Vec<Nx>,
    /// How many products hold each pair of atoms, and when it was first seen.
    count: FxHashMap<Pair, (usize, usize)>,
    /// Pairs by count, then first seen; entries whose count changed since are skipped.
    heap: BinaryHeap<(usize, Reverse<usize>, Pair)>,
    seen: usize,
    site: usize,
    next_tmp: usize,
    /// When each temporary is ready, as statements are written back.
    ready: Vec<u32>,
    /// Buffers of `pairs_of`.
    scratch: (Vec<Atom>, Vec<Pair>),
}

impl Pass {
    fn new(p: &mut Program, next_tmp: usize) -> Pass {
        let mut pass = Pass {
            prods: Vec::new(),
            prod_site: Vec::new(),
            sums: Vec::new(),
            sum_site: Vec::new(),
            stmts: Vec::new(),
            order: Vec::new(),
            outputs: Vec::new(),
            count: FxHashMap::with_capacity_and_hasher(4 * p.stmts.len(), Default::default()),
            heap: BinaryHeap::new(),
            seen: 0,
            site: 0,
            next_tmp,
            ready: Vec::new(),
            scratch: Default::default(),
        };
        for (id, s) in std::mem::take(&mut p.stmts).into_iter().enumerate() {
            pass.site = id;
            let s = match s {
                Stmt::Let(t, e) => NStmt::Let(t, pass.nx_of(e)),
                Stmt::SinCos(ts, tc, e) => NStmt::SinCos(ts, tc, pass.nx_of(e)),
            };
            pass.stmts.push(Some(s));
            pass.order.push(id);
        }
        pass.site = OUTPUTS;
        for e in std::mem::take(&mut p.outputs) {
            let n = pass.nx_of(e);
            pass.outputs.push(n);
        }
        for id in 0..pass.prods.len() {
            pass.count_prod(id, true);
        }
        pass
    }

    fn nx_of(&mut self, e: Ex) -> Nx {
        let b = Box::new;
        if let Some(a) = Atom::of(&e) {
            return Nx::Atom(a);
        }
        match e {
            Ex::Mul(..) => {
                let mut fs = Vec::new();
                e.into_factors(&mut fs);
                let fs = fs.into_iter().map(|f| self.nx_of(f)).collect();
                self.prods.push(fs);
                self.prod_site.push(self.site);
                Nx::Prod(self.prods.len() - 1)
            }
            Ex::Add(..) | Ex::Sub(..) => {
                let mut ts = Vec::new();
                e.into_terms(true, &mut ts);
                let ts = ts.into_iter().map(|(s, t)| (s, self.nx_of(t))).collect();
                self.sums.push(ts);
                self.sum_site.push(self.site);
                Nx::Sum(self.sums.len() - 1)
            }
            Ex::Div(x, y) => Nx::Div(b(self.nx_of(*x)), b(self.nx_of(*y))),
            Ex::Neg(x) => Nx::Neg(b(self.nx_of(*x))),
            Ex::Call(f, x) => Nx::Call(f, b(self.nx_of(*x))),
            Ex::Call2(f, x, y) => Nx::Call2(f, b(self.nx_of(*x)), b(self.nx_of(*y))),
            Ex::Select(c, parts) => {
                let [x, y, th, el] = *parts;
                let ops = [self.nx_of(x), self.nx_of(y)];
                Nx::Select(c, Box::new(ops), Box::new([th, el]))
            }
            Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => Nx::Atom(Atom::Const(0)),
        }
    }

    /// The expression of `n`, its sums and products associated for the earliest finish
    /// (see [`crate::balance`]), and when its value is ready.
    fn ex_of(&mut self, n: Nx) -> (Ex, u32) {
        let b = Box::new;
        match n {
            Nx::Atom(a) => {
                let at = match a {
                    Atom::Tmp(t) => self.ready.get(t).copied().unwrap_or(0),
                    _ => 0,
                };
                (a.ex(), at)
            }
            Nx::Prod(id) => {
                let fs = std::mem::take(&mut self.prods[id]);
                balance::product(fs.into_iter().map(|f| self.ex_of(f)).collect())
            }
            Nx::Sum(id) => {
                let ts = std::mem::take(&mut self.sums[id]);
                let ts = ts.into_iter().map(|(s, t)| {
                    let (x, at) = self.ex_of(t);
                    (s, x, at)
                });
                balance::sum(ts.collect())
            }
            Nx::Div(x, y) => {
                let ((x, tx), (y, ty)) = (self.ex_of(*x), self.ex_of(*y));
                (Ex::Div(b(x), b(y)), tx.max(ty) + balance::DIV)
            }
            Nx::Neg(x) => {
                let (x, t) = self.ex_of(*x);
                (Ex::Neg(b(x)), t + balance::NEG)
            }
            Nx::Call(f, x) => {
                let (x, t) = self.ex_of(*x);
                (Ex::Call(f, b(x)), t + balance::CALL)
            }
            Nx::Call2(f, x, y) => {
                let ((x, tx), (y, ty)) = (self.ex_of(*x), self.ex_of(*y));
                (Ex::Call2(f, b(x), b(y)), tx.max(ty) + balance::CALL)
            }
            Nx::Select(c, ops, branches) => {
                let [x, y] = *ops;
                let [th, el] = *branches;
                let (x, y) = (self.ex_of(x).0, self.ex_of(y).0);
                balance::rebuild(Ex::Select(c, Box::new([x, y, th, el])), &self.ready)
            }
        }
    }

    fn set_ready(&mut self, t: usize, at: u32) {
        if self.ready.len() <= t {
            self.ready.resize(t + 1, 0);
        }
        self.ready[t] = at;
    }

    fn write_back(mut self, p: &mut Program) {
        for id in std::mem::take(&mut self.order) {
            let s = match self.stmts[id].take() {
                Some(NStmt::Let(t, n)) => {
                    let (e, at) = self.ex_of(n);
                    self.set_ready(t, at);
                    Stmt::Let(t, e)
                }
                Some(NStmt::SinCos(ts, tc, n)) => {
                    let (e, at) = self.ex_of(n);
                    self.set_ready(ts, at + balance::CALL);
                    self.set_ready(tc, at + balance::CALL);
                    Stmt::SinCos(ts, tc, e)
                }
                None => continue,
            };
            p.stmts.push(s);
        }
        for n in std::mem::take(&mut self.outputs) {
            let (e, _) = self.ex_of(n);
            p.outputs.push(e);
        }
    }

    /// The distinct pairs of atoms among the factors of a product (none for a product of
    /// more than [`MAX_FACTORS_PAIRED`] atoms).
    fn pairs_of(&self, id: usize, atoms: &mut Vec<Atom>, out: &mut Vec<Pair>) {
        atoms.clear();
        out.clear();
        atoms.extend(self.prods[id].iter().filter_map(|f| match f {
            Nx::Atom(a) => Some(*a),
            _ => None,
        }));
        if atoms.len() > MAX_FACTORS_PAIRED {
            return;
        }
        atoms.sort();
        for i in 0..atoms.len() {
            for j in i + 1..atoms.len() {
                out.push((atoms[i], atoms[j]));
            }
        }
        out.dedup();
    }

    /// Adds (or removes) the pairs of a product to the counts.
    fn count_prod(&mut self, id: usize, add: bool) {
        let (mut atoms, mut pairs) = std::mem::take(&mut self.scratch);
        self.pairs_of(id, &mut atoms, &mut pairs);
        for &pair in &pairs {
            let seen = &mut self.seen;
            let entry = self.count.entry(pair).or_insert_with(|| {
                *seen += 1;
                (0, *seen)
            });
            if add {
                entry.0 += 1;
            } else {
                entry.0 -= 1;
            }
            if entry.0 >= 2 {
                self.heap.push((entry.0, Reverse(entry.1), pair));
            }
        }
        self.scratch = (atoms, pairs);
    }

    /// Changes a product, keeping the pair counts current.
    fn edit_prod(&mut self, id: usize, edit: impl FnOnce(&mut Vec<Nx>)) {
        self.count_prod(id, false);
        edit(&mut self.prods[id]);
        self.count_prod(id, true);
    }

    fn holds(&self, id: usize, (a, b): Pair) -> bool {
        let n = |x: Atom| {
            self.prods[id]
                .iter()
                .filter(|f| matches!(f, Nx::Atom(y) if *y == x))
                .count()
        };
        if a == b {
            n(a) >= 2
        } else {
            n(a) >= 1 && n(b) >= 1
        }
    }

    fn position(&self, site: usize) -> usize {
        if site == OUTPUTS {
            return self.order.len();
        }
        self.order
            .iter()
            .position(|&s| s == site)
            .unwrap_or(self.order.len())
    }

    /// Shares pairs, the one in the most products first, until none is in two; returns
    /// the multiplications saved.
    fn share_all(&mut self) -> usize {
        let mut saved = 0;
        while let Some((n, _, pair)) = self.heap.pop() {
            if self.count.get(&pair).map(|c| c.0) != Some(n) || n < 2 {
                continue;
            }
            saved += self.share(pair);
        }
        saved
    }

    fn share(&mut self, pair: Pair) -> usize {
        let (a, b) = pair;
        let ids: Vec<usize> = (0..self.prods.len())
            .filter(|&id| self.holds(id, pair))
            .collect();
        // A statement that is this very product already serves as the shared one.
        let existing = ids.iter().copied().find(|&id| {
            self.prods[id].len() == 2
                && matches!(self.stmts.get(self.prod_site[id]), Some(Some(NStmt::Let(_, Nx::Prod(p)))) if *p == id)
        });
        let t = match existing.map(|id| &self.stmts[self.prod_site[id]]) {
            Some(Some(NStmt::Let(t, _))) => *t,
            _ => {
                self.next_tmp += 1;
                self.next_tmp - 1
            }
        };
        let mut first = self.order.len();
        let mut rewritten = 0;
        for &id in &ids {
            if Some(id) == existing {
                continue;
            }
            first = first.min(self.position(self.prod_site[id]));
            self.edit_prod(id, |fs| {
                let ia = fs.iter().position(|f| matches!(f, Nx::Atom(x) if *x == a));
                if let Some(ia) = ia {
                    fs[ia] = Nx::Atom(Atom::Tmp(t));
                }
                let ib = fs.iter().position(|f| matches!(f, Nx::Atom(x) if *x == b));
                if let Some(ib) = ib {
                    fs.remove(ib);
                }
            });
            rewritten += 1;
        }
        match existing {
            Some(id) => {
                let site = self.prod_site[id];
                let at = self.position(site);
                if first < at {
                    self.order.remove(at);
                    self.order.insert(first, site);
                }
                rewritten
            }
            None => {
                let site = self.stmts.len();
                self.prods.push(vec![Nx::Atom(a), Nx::Atom(b)]);
                self.prod_site.push(site);
                let id = self.prods.len() - 1;
                self.count_prod(id, true);
                self.stmts.push(Some(NStmt::Let(t, Nx::Prod(id))));
                self.order.insert(first, site);
                rewritten.saturating_sub(1)
            }
        }
    }

    /// Takes common factors out of the terms of every sum; returns the multiplications
    /// saved.
    fn factor_all(&mut self) -> usize {
        let mut saved = 0;
        let mut id = 0;
        while id < self.sums.len() {
            saved += self.factor_sum(id);
            id += 1;
        }
        saved
    }

    /// Whether a term is a product of two factors or more (taking a factor out of one
    /// saves a multiplication; out of a lone factor it would leave nothing).
    fn is_product(&self, t: &Nx) -> bool {
        matches!(t, Nx::Prod(id) if self.prods[*id].len() >= 2)
    }

    /// The distinct atoms of a term that is a product of two factors or more.
    fn term_atoms(&self, t: &Nx) -> Vec<Atom> {
        let Nx::Prod(id) = t else {
            return Vec::new();
        };
        if self.prods[*id].len() < 2 {
            return Vec::new();
        }
        let mut atoms: Vec<Atom> = self.prods[*id]
            .iter()
            .filter_map(|f| match f {
                Nx::Atom(a) => Some(*a),
                _ => None,
            })
            .collect();
        atoms.sort();
        atoms.dedup();
        atoms
    }

    /// The first negative constant factor of a product term.
    fn negative_constant(&self, t: &Nx) -> Option<usize> {
        let Nx::Prod(id) = t else {
            return None;
        };
        self.prods[*id]
            .iter()
            .position(|f| matches!(f, Nx::Atom(Atom::Const(c)) if f64::from_bits(*c) < 0.0))
    }

    /// `-c x` becomes the term `-(c x)`, so that `2 x` and `-2 y` share the factor 2; one
    /// term stays positive, so the sum needs no negation.
    fn normalise_signs(&mut self, sid: usize) {
        let mut terms = std::mem::take(&mut self.sums[sid]);
        let flips: Vec<Option<usize>> = terms
            .iter()
            .map(|(_, t)| self.negative_constant(t))
            .collect();
        let positive = terms
            .iter()
            .zip(&flips)
            .any(|((s, _), f)| *s != f.is_some());
        let keep = if positive {
            None
        } else {
            flips.iter().position(Option::is_some)
        };
        for (k, ((sign, t), f)) in terms.iter_mut().zip(flips).enumerate() {
            if let (Some(i), Nx::Prod(id)) = (f, &*t)
                && keep != Some(k)
            {
                self.edit_prod(*id, |fs| {
                    if let Nx::Atom(Atom::Const(c)) = &mut fs[i] {
                        *c = (-f64::from_bits(*c)).to_bits();
                    }
                });
                *sign = !*sign;
            }
        }
        self.sums[sid] = terms;
    }

    fn factor_sum(&mut self, sid: usize) -> usize {
        if self.sums[sid].len() > MAX_TERMS_FACTORED {
            return 0;
        }
        self.normalise_signs(sid);
        // The atom in the most product terms (ties: first seen), if two hold it.
        let mut count: FxHashMap<Atom, (usize, usize)> = FxHashMap::default();
        for (_, t) in &self.sums[sid] {
            for a in self.term_atoms(t) {
                let first = count.len();
                count.entry(a).or_insert((0, first)).0 += 1;
            }
        }
        let best = count
            .iter()
            .filter(|(_, (n, _))| *n >= 2)
            .max_by(|x, y| x.1.0.cmp(&y.1.0).then(y.1.1.cmp(&x.1.1)));
        let Some((&atom, _)) = best else {
            return 0;
        };
        let is_atom = |f: &Nx| matches!(f, Nx::Atom(x) if *x == atom);
        let terms = std::mem::take(&mut self.sums[sid]);
        let (mut group, mut rest) = (Vec::new(), Vec::new());
        let mut at = None;
        for (sign, t) in terms {
            let product = self.is_product(&t);
            match t {
                Nx::Prod(id) if product && self.prods[id].iter().any(is_atom) => {
                    self.edit_prod(id, |fs| {
                        if let Some(i) = fs.iter().position(is_atom) {
                            fs.remove(i);
                        }
                    });
                    at.get_or_insert(rest.len());
                    group.push((sign, Nx::Prod(id)));
                }
                t => rest.push((sign, t)),
            }
        }
        let saved = group.len() - 1;
        // The group keeps a positive term; if it has none, it is negated as a whole (and
        // the positive term of the sum is among the rest).
        let positive = group.iter().any(|(s, _)| *s);
        if !positive {
            group.iter_mut().for_each(|(s, _)| *s = !*s);
        }
        let site = self.sum_site[sid];
        self.sums.push(group);
        self.sum_site.push(site);
        let inner = self.sums.len() - 1;
        self.prods.push(vec![Nx::Atom(atom), Nx::Sum(inner)]);
        self.prod_site.push(site);
        let pid = self.prods.len() - 1;
        rest.insert(at.unwrap_or(0), (positive, Nx::Prod(pid)));
        self.sums[sid] = rest;
        // More factors may be common to what is left, or inside the group.
        saved + self.factor_sum(inner) + self.factor_sum(sid)
    }
}

/// Numbers the temporaries `0, 1, ...` in the order the statements define them.
fn renumber(p: &mut Program) {
    let mut map = BTreeMap::new();
    for s in &p.stmts {
        match s {
            Stmt::Let(t, _) => {
                let n = map.len();
                map.insert(*t, n);
            }
            Stmt::SinCos(ts, tc, _) => {
                let n = map.len();
                map.insert(*ts, n);
                map.insert(*tc, n + 1);
            }
        }
    }
    let new = |t: &mut usize| *t = map.get(&*t).copied().unwrap_or(*t);
    for s in &mut p.stmts {
        match s {
            Stmt::Let(t, e) => {
                new(t);
                rename(e, &map);
            }
            Stmt::SinCos(ts, tc, e) => {
                new(ts);
                new(tc);
                rename(e, &map);
            }
        }
    }
    for e in &mut p.outputs {
        rename(e, &map);
    }
}

fn rename(e: &mut Ex, map: &BTreeMap<usize, usize>) {
    match e {
        Ex::Tmp(t) => *t = map.get(&*t).copied().unwrap_or(*t),
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            rename(a, map);
            rename(b, map);
        }
        Ex::Neg(a) | Ex::Call(_, a) => rename(a, map),
        Ex::Select(_, parts) => parts.iter_mut().for_each(|x| rename(x, map)),
        Ex::Const(_) | Ex::Var(_) => {}
    }
}
