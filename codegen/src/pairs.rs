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

/// Shares repeated factor pairs between the products of `p` and common factors between
/// the terms of its sums, then numbers the temporaries in the order they are defined.
pub fn share_pairs(p: &mut Program, mut next_tmp: usize) {
    loop {
        let factored = factor_sums(p);
        let shared = share_one_pair(p, &mut next_tmp);
        if factored == 0 && !shared {
            break;
        }
    }
    renumber(p);
}

/// Shares the factor pair found in the most products, if one is in two; returns whether
/// one was.
fn share_one_pair(p: &mut Program, next_tmp: &mut usize) -> bool {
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
        return false;
    };
    // A temporary that is this very product already serves, moved up if need be.
    let is_pair = |e: &Ex| match e {
        Ex::Mul(x, y) => {
            let (x, y) = (Atom::of(x), Atom::of(y));
            (x, y) == (Some(a), Some(b)) || (x, y) == (Some(b), Some(a))
        }
        _ => false,
    };
    let existing = p
        .stmts
        .iter()
        .position(|s| matches!(s, Stmt::Let(_, e) if is_pair(e)));
    let (def, t) = match existing {
        Some(k) => {
            let def = p.stmts.remove(k);
            let t = match def {
                Stmt::Let(t, _) | Stmt::SinCos(t, ..) => t,
            };
            (Some((k, def)), t)
        }
        None => {
            *next_tmp += 1;
            (None, *next_tmp - 1)
        }
    };
    let mut first_stmt = p.stmts.len();
    let mut rewritten = 0;
    for (site, e) in sites_mut(p) {
        let n = rewrite_chains(e, a, b, t);
        if n > 0
            && let Site::Stmt(i) = site
        {
            first_stmt = first_stmt.min(i);
        }
        rewritten += n;
    }
    match def {
        Some((k, def)) => {
            p.ops.mul -= rewritten;
            p.stmts.insert(first_stmt.min(k), def);
        }
        None => {
            p.ops.mul -= rewritten - 1;
            let def = Stmt::Let(t, Ex::Mul(Box::new(a.ex()), Box::new(b.ex())));
            p.stmts.insert(first_stmt, def);
        }
    }
    true
}

/// Takes common factors out of the terms of every sum: `a x + a y = a (x + y)`, the factor
/// in the most terms first. Returns the multiplications saved.
fn factor_sums(p: &mut Program) -> usize {
    let mut saved = 0;
    for (_, e) in sites_mut(p) {
        saved += factor_in(e);
    }
    p.ops.mul -= saved;
    saved
}

fn factor_in(e: &mut Ex) -> usize {
    match e {
        Ex::Add(..) | Ex::Sub(..) if !has_common_factor(e) => {
            let mut terms = Vec::new();
            terms_mut(e, &mut terms);
            terms.into_iter().map(factor_in).sum()
        }
        Ex::Add(..) | Ex::Sub(..) => {
            let mut terms = Vec::new();
            take_terms(std::mem::replace(e, Ex::Const(0.0)), true, &mut terms);
            let mut saved = 0;
            for (_, t) in &mut terms {
                saved += factor_in(t);
            }
            // -c x is the term -(c x): signs go to the sum, so that 2 x and -2 y share 2;
            // one term stays positive, so the sum needs no negation.
            let flips: Vec<bool> = terms.iter().map(|(_, t)| negative_constant(t)).collect();
            let keeps_positive = terms.iter().zip(&flips).any(|((s, _), f)| s != f);
            let keep = if keeps_positive {
                None
            } else {
                flips.iter().position(|f| *f)
            };
            for (k, ((sign, t), f)) in terms.iter_mut().zip(flips).enumerate() {
                if f && keep != Some(k) {
                    flip_negative_constant(t);
                    *sign = !*sign;
                }
            }
            while let Some(atom) = most_common_factor(&terms) {
                let mut group = Vec::new();
                let mut at = None;
                let mut k = 0;
                while k < terms.len() {
                    if holds_factor(&terms[k].1, atom) {
                        let (sign, t) = terms.remove(k);
                        group.push((sign, without_factor(t, atom)));
                        at.get_or_insert(k);
                    } else {
                        k += 1;
                    }
                }
                saved += group.len() - 1;
                // The group's sum, kept with a positive first term.
                let sign = group.iter().any(|(s, _)| *s);
                if !sign {
                    group.iter_mut().for_each(|(s, _)| *s = true);
                }
                let mut inner = sum(group);
                saved += factor_in(&mut inner);
                let term = Ex::Mul(Box::new(atom.ex()), Box::new(inner));
                terms.insert(at.unwrap_or(0), (sign, term));
            }
            *e = sum(terms);
            saved
        }
        Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => factor_in(a) + factor_in(b),
        Ex::Neg(a) | Ex::Call(_, a) => factor_in(a),
        Ex::Select(_, parts) => {
            let [a, b, ..] = &mut **parts;
            factor_in(a) + factor_in(b)
        }
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => 0,
    }
}

/// Whether two product terms of the sum rooted at `e` share a factor.
fn has_common_factor(e: &Ex) -> bool {
    fn terms<'e>(e: &'e Ex, out: &mut Vec<&'e Ex>) {
        match e {
            Ex::Add(a, b) | Ex::Sub(a, b) => {
                terms(a, out);
                terms(b, out);
            }
            _ => out.push(e),
        }
    }
    let mut ts = Vec::new();
    terms(e, &mut ts);
    let mut seen: Vec<Atom> = Vec::new();
    let mut mine: Vec<Atom> = Vec::new();
    for t in ts {
        if !matches!(t, Ex::Mul(..)) {
            continue;
        }
        let mut fs = Vec::new();
        factors(t, &mut fs);
        mine.clear();
        mine.extend(fs.iter().filter_map(|f| Atom::of(f)).map(|a| match a {
            Atom::Const(c) => Atom::Const(f64::from_bits(c).abs().to_bits()),
            a => a,
        }));
        mine.sort();
        mine.dedup();
        if mine.iter().any(|a| seen.contains(a)) {
            return true;
        }
        seen.extend_from_slice(&mine);
    }
    false
}

/// The terms of the sum rooted at `e`, to change in place.
fn terms_mut<'e>(e: &'e mut Ex, out: &mut Vec<&'e mut Ex>) {
    match e {
        Ex::Add(a, b) | Ex::Sub(a, b) => {
            terms_mut(a, out);
            terms_mut(b, out);
        }
        _ => out.push(e),
    }
}

/// The factor found in the most product terms, if two hold it (ties: the first seen).
fn most_common_factor(terms: &[(bool, Ex)]) -> Option<Atom> {
    let mut count: Vec<(Atom, usize)> = Vec::new();
    for (_, t) in terms {
        if !matches!(t, Ex::Mul(..)) {
            continue;
        }
        let mut fs = Vec::new();
        factors(t, &mut fs);
        let mut atoms: Vec<Atom> = fs.iter().filter_map(|f| Atom::of(f)).collect();
        atoms.sort();
        atoms.dedup();
        for a in atoms {
            match count.iter_mut().find(|(x, _)| *x == a) {
                Some((_, n)) => *n += 1,
                None => count.push((a, 1)),
            }
        }
    }
    let best = count.iter().map(|(_, n)| *n).max().filter(|&n| n >= 2)?;
    count.iter().find(|(_, n)| *n == best).map(|(a, _)| *a)
}

/// Whether a product has a negative constant factor.
fn negative_constant(t: &Ex) -> bool {
    match t {
        Ex::Mul(a, b) => negative_constant(a) || negative_constant(b),
        Ex::Const(c) => *c < 0.0,
        _ => false,
    }
}

/// Makes the first negative constant factor of a product positive; returns whether there
/// was one.
fn flip_negative_constant(t: &mut Ex) -> bool {
    match t {
        Ex::Mul(a, b) => flip_negative_constant(a) || flip_negative_constant(b),
        Ex::Const(c) if *c < 0.0 => {
            *c = -*c;
            true
        }
        _ => false,
    }
}

fn holds_factor(t: &Ex, atom: Atom) -> bool {
    if !matches!(t, Ex::Mul(..)) {
        return false;
    }
    let mut fs = Vec::new();
    factors(t, &mut fs);
    fs.iter().any(|f| Atom::of(f) == Some(atom))
}

/// A product with one factor `atom` taken out.
fn without_factor(t: Ex, atom: Atom) -> Ex {
    let mut fs = Vec::new();
    take_factors(t, &mut fs);
    if let Some(i) = fs.iter().position(|f| Atom::of(f) == Some(atom)) {
        fs.remove(i);
    }
    product(fs)
}

fn take_terms(e: Ex, sign: bool, out: &mut Vec<(bool, Ex)>) {
    match e {
        Ex::Add(a, b) => {
            take_terms(*a, sign, out);
            take_terms(*b, sign, out);
        }
        Ex::Sub(a, b) => {
            take_terms(*a, sign, out);
            take_terms(*b, !sign, out);
        }
        e => out.push((sign, e)),
    }
}

/// Signed terms added left to right, starting from a positive one (there is one).
fn sum(mut terms: Vec<(bool, Ex)>) -> Ex {
    let first = terms.iter().position(|(s, _)| *s).unwrap_or(0);
    let (_, mut acc) = terms.remove(first);
    for (sign, t) in terms {
        acc = if sign {
            Ex::Add(Box::new(acc), Box::new(t))
        } else {
            Ex::Sub(Box::new(acc), Box::new(t))
        };
    }
    acc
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
            let mut changed = 0;
            let mut fs = Vec::new();
            factors_mut(e, &mut fs);
            let (mut has_a, mut has_b) = (0, 0);
            for x in fs {
                match Atom::of(x) {
                    Some(y) if y == a => has_a += 1,
                    Some(y) if y == b => has_b += 1,
                    Some(_) => {}
                    None => changed += rewrite_chains(x, a, b, t),
                }
            }
            let holds = if a == b { has_a >= 2 } else { has_a >= 1 && has_b >= 1 };
            if holds {
                let mut fs = Vec::new();
                take_factors(std::mem::replace(e, Ex::Const(0.0)), &mut fs);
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
            }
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

/// The factors of the product chain rooted at `e`, to change in place.
fn factors_mut<'e>(e: &'e mut Ex, out: &mut Vec<&'e mut Ex>) {
    match e {
        Ex::Mul(a, b) => {
            factors_mut(a, out);
            factors_mut(b, out);
        }
        _ => out.push(e),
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
