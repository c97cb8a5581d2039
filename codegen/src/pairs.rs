//! Sharing of repeated factor pairs across the products of a program.
//!
//! After lowering, a product written out inline is a chain of factors (`a * b * c`, however
//! it is associated). Two chains that both hold the factors `a` and `b` can share their
//! product: `let t = a * b;` and each chain multiplies by `t` instead, saving one
//! multiplication per chain but the first. The pass greedily takes the pair found in the
//! most chains (ties: the pair seen first), until no pair is in two chains. Factors are
//! compared as temporaries, leaves and constants; anything else is one factor of its own.
//! Products inside the branches of a piecewise expression are left alone (only one branch
//! runs, and a shared factor would be computed for either).
//!
//! Reassociating a product changes its rounding, by a few ulps at most; the derivatives
//! are exact symbolically and the verifier checks the numbers.

use crate::expr::Var;
use crate::program::{Ex, Program, Stmt};
use std::collections::BTreeMap;

/// A factor that can be compared: a temporary, a leaf or a constant (by its bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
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

/// Shares repeated factor pairs between the products of `p`, then numbers the
/// temporaries in the order they are defined.
pub fn share_pairs(p: &mut Program, mut next_tmp: usize) {
    loop {
        let mut count: BTreeMap<(Atom, Atom), (usize, usize)> = BTreeMap::new();
        let mut order = 0;
        for (_, e) in sites(p) {
            each_chain(e, &mut |factors| {
                let atoms = chain_atoms(factors);
                for pair in pairs(&atoms) {
                    let entry = count.entry(pair).or_insert((0, order));
                    entry.0 += 1;
                    order += 1;
                }
            });
        }
        // The pair in the most chains; among equals, the one seen first.
        let Some((&(a, b), _)) = count
            .iter()
            .filter(|(_, (n, _))| *n >= 2)
            .max_by(|x, y| x.1.0.cmp(&y.1.0).then(y.1.1.cmp(&x.1.1)))
        else {
            break;
        };
        let t = next_tmp;
        next_tmp += 1;
        let mut first_stmt = None;
        let mut rewritten = 0;
        for (site, e) in sites_mut(p) {
            let n = rewrite_chains(e, a, b, t);
            if n > 0 && first_stmt.is_none() {
                first_stmt = Some(site);
            }
            rewritten += n;
        }
        debug_assert!(rewritten >= 2);
        p.ops.mul -= rewritten - 1;
        let def = Stmt::Let(t, Ex::Mul(Box::new(a.ex()), Box::new(b.ex())));
        match first_stmt {
            Some(Site::Stmt(i)) => p.stmts.insert(i, def),
            _ => p.stmts.push(def),
        }
    }
    renumber(p);
}

/// Where an expression of the program sits.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Site {
    Stmt(usize),
    Output,
}

fn sites(p: &Program) -> impl Iterator<Item = (Site, &Ex)> {
    let stmts = p.stmts.iter().enumerate().map(|(i, s)| match s {
        Stmt::Let(_, e) | Stmt::SinCos(_, _, e) => (Site::Stmt(i), e),
    });
    stmts.chain(p.outputs.iter().map(|e| (Site::Output, e)))
}

fn sites_mut(p: &mut Program) -> impl Iterator<Item = (Site, &mut Ex)> {
    let stmts = p.stmts.iter_mut().enumerate().map(|(i, s)| match s {
        Stmt::Let(_, e) | Stmt::SinCos(_, _, e) => (Site::Stmt(i), e),
    });
    stmts.chain(p.outputs.iter_mut().map(|e| (Site::Output, e)))
}

/// The factors of the product chain rooted at `e` (a `Mul`).
fn factors<'e>(e: &'e Ex, out: &mut Vec<&'e Ex>) {
    match e {
        Ex::Mul(a, b) => {
            factors(a, out);
            factors(b, out);
        }
        _ => out.push(e),
    }
}

/// Calls `f` with the factors of every maximal product chain in `e`, outside piecewise
/// branches.
fn each_chain<'e>(e: &'e Ex, f: &mut impl FnMut(&[&'e Ex])) {
    match e {
        Ex::Mul(..) => {
            let mut fs = Vec::new();
            factors(e, &mut fs);
            f(&fs);
            for x in fs {
                each_chain(x, f);
            }
        }
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            each_chain(a, f);
            each_chain(b, f);
        }
        Ex::Neg(a) | Ex::Call(_, a) => each_chain(a, f),
        Ex::Select(_, parts) => {
            each_chain(&parts[0], f);
            each_chain(&parts[1], f);
        }
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
    }
}

fn chain_atoms(factors: &[&Ex]) -> Vec<Atom> {
    let mut atoms: Vec<Atom> = factors.iter().filter_map(|e| Atom::of(e)).collect();
    atoms.sort();
    atoms
}

/// The distinct unordered pairs of a sorted multiset (a repeated atom pairs with itself).
fn pairs(atoms: &[Atom]) -> Vec<(Atom, Atom)> {
    let mut out = Vec::new();
    for i in 0..atoms.len() {
        for j in i + 1..atoms.len() {
            out.push((atoms[i], atoms[j]));
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Replaces one `a` and one `b` by `Tmp(t)` in every chain of `e` holding both; returns how
/// many chains changed.
fn rewrite_chains(e: &mut Ex, a: Atom, b: Atom, t: usize) -> usize {
    match e {
        Ex::Mul(..) => {
            let mut fs = Vec::new();
            take_factors(std::mem::replace(e, Ex::Const(0.0)), &mut fs);
            let mut changed = 0;
            for x in &mut fs {
                changed += rewrite_chains(x, a, b, t);
            }
            let ia = fs.iter().position(|x| Atom::of(x) == Some(a));
            let ib = fs
                .iter()
                .enumerate()
                .position(|(k, x)| Some(k) != ia && Atom::of(x) == Some(b));
            if let (Some(ia), Some(ib)) = (ia, ib) {
                fs[ia] = Ex::Tmp(t);
                fs.remove(ib);
                changed += 1;
            }
            *e = product(fs);
            changed
        }
        Ex::Add(x, y) | Ex::Sub(x, y) | Ex::Div(x, y) | Ex::Call2(_, x, y) => {
            rewrite_chains(x, a, b, t) + rewrite_chains(y, a, b, t)
        }
        Ex::Neg(x) | Ex::Call(_, x) => rewrite_chains(x, a, b, t),
        Ex::Select(_, parts) => {
            let [x, y, ..] = &mut **parts;
            rewrite_chains(x, a, b, t) + rewrite_chains(y, a, b, t)
        }
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => 0,
    }
}

fn take_factors(e: Ex, out: &mut Vec<Ex>) {
    match e {
        Ex::Mul(a, b) => {
            take_factors(*a, out);
            take_factors(*b, out);
        }
        e => out.push(e),
    }
}

/// The factors multiplied left to right.
fn product(fs: Vec<Ex>) -> Ex {
    let mut it = fs.into_iter();
    let first = it.next().unwrap_or(Ex::Const(1.0));
    it.fold(first, |acc, x| Ex::Mul(Box::new(acc), Box::new(x)))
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
