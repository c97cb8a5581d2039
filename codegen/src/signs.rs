//! Sign folding: negations moved to where they cost nothing.
//!
//! Each expression is read with a pending sign: `-a` passes its sign up, a product's sign
//! is that of its factors, a sum whose terms are all negative is the negated sum of
//! positive terms. A pending sign is absorbed free by a term of a sum (`b - a` for
//! `b + -a`), by an outer negation, or by a constant factor (`-2 a` for `-(2 a)`); only
//! where none of these is at hand is it written as a negation.
//!
//! A temporary may hold its value negated: when its definition ends with a pending sign
//! (so storing it positive saves that negation), or when most of its uses negate it (the
//! Jacobian entries `-(k cos qi cos qj)` use `k cos qj` negated only). Its uses then read
//! it with a pending sign, which they absorb as above. After that first choice, a
//! temporary is toggled together with the products that take its sign where that leaves
//! fewer negations (`t = 0.5 + 1.3 x` stored as `-0.5 - 1.3 x` and `c = t y` negated,
//! so that `-(u (t w + v))` is `u (t w - v)`).
//!
//! A variable may be negated once into a temporary (`let t = -p.kt;`) that every product
//! of two factors needing a sign takes as its factor: the Jacobian entries
//! `-(kt cos qi cos qj)` of a chain take `-kt` instead of a negation each. Longer products
//! do not (the factor pairs their `kt` belongs to are shared by the later passes).
//!
//! Negating is exact, so the values are the same bits.

use crate::expr::Var;
use crate::program::{Ex, OpCount, Program, Stmt};
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::BTreeMap;

/// How one use of a temporary would take its negation.
#[derive(Default, Clone, Copy)]
struct Uses {
    /// Uses as a factor of a product under a negation: storing the temporary negated saves
    /// that negation.
    negated: i64,
    /// Uses where a negation would have to be written (a call's argument, an output). A
    /// definition's right-hand side counts as neither: its own temporary can take the sign.
    bare: i64,
}

/// Folds the negations of `p`; the counts are recounted.
///
/// A variable may be negated once into a temporary of its own (`let t = -p.kt;`) that
/// products of two factors use as a factor where they need a sign (`t cos(q)` for
/// `-(kt cos(q))`): a trial fold with every variable so available counts the signs each
/// could take, and those that could take two or more are available to the fold that
/// counts, the most wanted first.
pub(crate) fn fold_signs(p: Program) -> Program {
    let next = first_free_tmp(&p);
    let mut vars = BTreeMap::new();
    p.stmts.iter().for_each(|s| match s {
        Stmt::Let(_, e) | Stmt::SinCos(_, _, e) => var_factors(e, &mut vars),
    });
    p.outputs.iter().for_each(|e| var_factors(e, &mut vars));
    let all = Negated {
        tmps: vars.keys().copied().zip(next..).collect(),
        rank: BTreeMap::new(),
    };
    let wanted = trial(&p, &all);
    let negated = Negated {
        tmps: wanted
            .iter()
            .filter(|&(_, &n)| n >= 2)
            .map(|(v, _)| *v)
            .zip(next..)
            .collect(),
        rank: wanted,
    };
    let mut p = p;
    fold_with(&mut p, &negated);
    if !negated.tmps.is_empty() {
        let uses = tmp_uses(&p);
        let defs: Vec<Stmt> = negated
            .tmps
            .iter()
            .filter(|(_, t)| uses.contains_key(t))
            .map(|(v, t)| Stmt::Let(*t, Ex::Neg(Box::new(Ex::Var(*v)))))
            .collect();
        p.stmts.splice(0..0, defs);
    }
    p.ops = count_program(&p);
    p
}

/// The variables available negated: the temporary of each (defined by the caller), and
/// how much each is wanted (the most wanted takes a sign first).
struct Negated {
    tmps: BTreeMap<Var, usize>,
    rank: BTreeMap<Var, usize>,
}

/// Folds the signs of `p` in place with the variables of `negated` available negated
/// (their temporaries not defined yet), then refines the choice.
fn fold_with(p: &mut Program, negated: &Negated) {
    let mut uses: FxHashMap<usize, Uses> = FxHashMap::default();
    for s in &p.stmts {
        match s {
            // A definition can take a sign by storing its temporary negated.
            Stmt::Let(_, e) => survey(e, Ctx::Term, &mut uses),
            Stmt::SinCos(_, _, e) => survey(e, Ctx::Bare, &mut uses),
        }
    }
    for e in &p.outputs {
        survey(e, Ctx::Bare, &mut uses);
    }
    let mut f = Folder {
        flipped: FxHashMap::default(),
        negated,
    };
    for s in &mut p.stmts {
        match s {
            Stmt::Let(t, e) => {
                let sign = f.fold_mut(e);
                let u = uses.get(t).copied().unwrap_or_default();
                let absorbs = f.absorbs(e, true);
                // Cost of the definition and the uses, stored as is or negated.
                let keep = i64::from(sign && !absorbs) + u.negated;
                let flip = i64::from(!sign && !absorbs) + u.bare;
                if flip < keep {
                    f.flipped.insert(*t, ());
                    f.materialize_mut(e, !sign);
                } else {
                    f.materialize_mut(e, sign);
                }
            }
            Stmt::SinCos(_, _, e) => {
                let sign = f.fold_mut(e);
                f.materialize_mut(e, sign);
            }
        }
    }
    for e in &mut p.outputs {
        let sign = f.fold_mut(e);
        f.materialize_mut(e, sign);
    }
    refine(p, negated);
}

/// The signs each variable of `negated` could take where nothing else could, in a fold of
/// `p` with all of them available: the fold's choices made on `p` as it is, without
/// writing the folded program.
fn trial(p: &Program, negated: &Negated) -> BTreeMap<Var, usize> {
    let mut uses: FxHashMap<usize, Uses> = FxHashMap::default();
    for s in &p.stmts {
        match s {
            Stmt::Let(_, e) => survey(e, Ctx::Term, &mut uses),
            Stmt::SinCos(_, _, e) => survey(e, Ctx::Bare, &mut uses),
        }
    }
    p.outputs
        .iter()
        .for_each(|e| survey(e, Ctx::Bare, &mut uses));
    let mut t = Trial {
        flipped: FxHashMap::default(),
        negated,
        wanted: BTreeMap::new(),
    };
    for s in &p.stmts {
        match s {
            Stmt::Let(tmp, e) => {
                let sign = t.sign(e);
                let u = uses.get(tmp).copied().unwrap_or_default();
                let absorbs = t.absorbs(e, true);
                let keep = i64::from(sign && !absorbs) + u.negated;
                let flip = i64::from(!sign && !absorbs) + u.bare;
                if flip < keep {
                    t.flipped.insert(*tmp, ());
                    t.materialize(e, !sign);
                } else {
                    t.materialize(e, sign);
                }
            }
            Stmt::SinCos(_, _, e) => {
                let sign = t.sign(e);
                t.materialize(e, sign);
            }
        }
    }
    for e in &p.outputs {
        let sign = t.sign(e);
        t.materialize(e, sign);
    }
    t.wanted
}

/// The fold of [`trial`], read off the expressions as they are (what [`Folder`] does,
/// without writing).
struct Trial<'a> {
    flipped: FxHashMap<usize, ()>,
    negated: &'a Negated,
    wanted: BTreeMap<Var, usize>,
}

impl Trial<'_> {
    /// The pending sign of `e` once folded; the arguments of calls inside are materialized.
    fn sign(&mut self, e: &Ex) -> bool {
        match e {
            Ex::Tmp(t) => self.flipped.contains_key(t),
            Ex::Const(c) => *c < 0.0,
            Ex::Var(_) => false,
            Ex::Neg(a) => !self.sign(a),
            Ex::Mul(a, b) | Ex::Div(a, b) => self.sign(a) != self.sign(b),
            Ex::Add(..) | Ex::Sub(..) => {
                let (plus, minus) = self.term_signs(e, true);
                minus && !plus
            }
            Ex::Call(_, a) => {
                let s = self.sign(a);
                self.materialize(a, s);
                false
            }
            Ex::Call2(_, a, b) => {
                for x in [a, b] {
                    let s = self.sign(x);
                    self.materialize(x, s);
                }
                false
            }
            Ex::Select(_, parts) => {
                for x in parts.iter() {
                    let s = self.sign(x);
                    self.materialize(x, s);
                }
                false
            }
        }
    }

    /// Whether the folded sum chain `e` has an added term, and a subtracted one.
    fn term_signs(&mut self, e: &Ex, plus: bool) -> (bool, bool) {
        match e {
            Ex::Add(x, y) | Ex::Sub(x, y) => {
                let (p1, m1) = self.term_signs(x, plus);
                let (p2, m2) = self.term_signs(y, plus == matches!(e, Ex::Add(..)));
                (p1 || p2, m1 || m2)
            }
            _ => {
                let added = plus != self.sign(e);
                (added, !added)
            }
        }
    }

    /// The folded form of `e` with its negations taken off.
    fn strip(e: &Ex) -> &Ex {
        match e {
            Ex::Neg(a) => Self::strip(a),
            _ => e,
        }
    }

    /// [`Folder::absorbs`] of the folded `e` (signs of sums read off its terms).
    fn absorbs(&mut self, e: &Ex, vars: bool) -> bool {
        match e {
            Ex::Const(_) => true,
            Ex::Var(v) => vars && self.negated.tmps.contains_key(v),
            Ex::Neg(a) => self.absorbs(a, vars),
            Ex::Mul(a, b) => {
                self.absorbs(a, false)
                    || self.absorbs(b, false)
                    || (vars && !self.two_factor_vars(a, b).is_empty())
            }
            Ex::Div(a, _) => self.absorbs(a, vars),
            Ex::Add(..) | Ex::Sub(..) => {
                let (plus, minus) = self.term_signs(e, true);
                (plus && minus) || self.any_term_absorbs(e, vars)
            }
            _ => false,
        }
    }

    fn any_term_absorbs(&mut self, e: &Ex, vars: bool) -> bool {
        match e {
            Ex::Add(x, y) | Ex::Sub(x, y) => {
                self.any_term_absorbs(x, vars) || self.any_term_absorbs(y, vars)
            }
            _ => self.absorbs(e, vars),
        }
    }

    /// The variables available negated that are a factor of the two-factor product `a b`.
    fn two_factor_vars(&self, a: &Ex, b: &Ex) -> Vec<Var> {
        let (a, b) = (Self::strip(a), Self::strip(b));
        let mut out = Vec::new();
        for (x, other) in [(a, b), (b, a)] {
            if let Ex::Var(v) = x
                && self.negated.tmps.contains_key(v)
                && !matches!(other, Ex::Mul(..))
            {
                out.push(*v);
            }
        }
        out
    }

    /// The variables that could take a sign on the folded `e` (the variables of a product of two factors, or of its terms).
    fn candidates(&mut self, e: &Ex, out: &mut Vec<Var>) {
        match e {
            Ex::Var(v) if self.negated.tmps.contains_key(v) => out.push(*v),
            Ex::Neg(a) | Ex::Div(a, _) => self.candidates(a, out),
            Ex::Mul(a, b) => out.extend(self.two_factor_vars(a, b)),
            Ex::Add(x, y) | Ex::Sub(x, y) => {
                self.candidates(x, out);
                self.candidates(y, out);
            }
            _ => {}
        }
    }

    /// Counts the variables that could take a sign on `e` where nothing free can.
    fn materialize(&mut self, e: &Ex, sign: bool) {
        if !sign || self.absorbs(e, false) {
            return;
        }
        let mut candidates = Vec::new();
        self.candidates(e, &mut candidates);
        candidates.sort_unstable();
        candidates.dedup();
        for v in candidates {
            *self.wanted.entry(v).or_default() += 1;
        }
    }
}

/// The most temporaries toggled together, and the most statements whose cost is compared.
const MAX_TOGGLED: usize = 16;
const MAX_COMPARED: usize = 256;

/// Improves the choice of the temporaries stored negated, by the negations it leaves: a
/// temporary is toggled together with the products that take its sign (definitions whose
/// value is a product or quotient with it as a factor, and so on), where that leaves fewer
/// negations in their definitions and their uses (`-(t c)` loses its negation when `t`,
/// `0.5 + 1.3 x`, is stored as `-0.5 - 1.3 x` and `c = t y` as `t y` negated). The
/// program is folded already; a toggle folds the statements it touches again, reading the
/// toggled temporaries with a sign.
fn refine(p: &mut Program, negated: &Negated) {
    let n_stmts = p.stmts.len();
    let sites = n_stmts + p.outputs.len();
    // The negations of each site now: only a group read where one is left can gain.
    let mut now: Vec<usize> = (0..sites)
        .map(|site| negations(site_expr(p, site)))
        .collect();
    if now.iter().all(|&n| n == 0) {
        return;
    }
    let temps = first_free_tmp(p);
    let mut def: Vec<Option<usize>> = vec![None; temps];
    for (site, s) in p.stmts.iter().enumerate() {
        if let Stmt::Let(t, _) = s {
            def[*t] = Some(site);
        }
    }
    // The sites reading each temporary, and the definitions taking its sign.
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); temps];
    let mut takers: Vec<Vec<usize>> = vec![Vec::new(); temps];
    let mut read = Vec::new();
    for site in 0..sites {
        read.clear();
        tmps_of(site_expr(p, site), &mut read);
        read.sort_unstable();
        read.dedup();
        for &t in read.iter().filter(|&&t| t < temps) {
            users[t].push(site);
        }
        if let Some(Stmt::Let(u, e)) = p.stmts.get(site) {
            read.clear();
            sign_factors(e, &mut read);
            for &t in read.iter().filter(|&&t| t < temps) {
                takers[t].push(*u);
            }
        }
    }
    // The candidates: the temporaries read or defined where a negation is left.
    let mut candidates = Vec::new();
    for (site, _) in now.iter().enumerate().filter(|&(_, &n)| n > 0) {
        tmps_of(site_expr(p, site), &mut candidates);
        if let Some(Stmt::Let(t, _)) = p.stmts.get(site) {
            candidates.push(*t);
        }
    }
    candidates.sort_unstable();
    candidates.dedup();
    candidates.retain(|&t| t < temps && def[t].is_some());
    let mut f = Folder {
        flipped: FxHashMap::default(),
        negated,
    };
    for _sweep in 0..2 {
        let mut improved = false;
        for &t in &candidates {
            // The temporary and the definitions its sign would pass into.
            let mut group = vec![t];
            let mut k = 0;
            while k < group.len() && group.len() <= MAX_TOGGLED {
                for &u in &takers[group[k]] {
                    if !group.contains(&u) {
                        group.push(u);
                    }
                }
                k += 1;
            }
            if group.len() > MAX_TOGGLED {
                continue;
            }
            let mut compared: Vec<usize> = group
                .iter()
                .flat_map(|&g| def[g].into_iter().chain(users[g].iter().copied()))
                .collect();
            compared.sort_unstable();
            compared.dedup();
            if compared.len() > MAX_COMPARED || compared.iter().all(|&c| now[c] == 0) {
                continue;
            }
            let before: usize = compared.iter().map(|&c| now[c]).sum();
            f.flipped = group.iter().map(|&g| (g, ())).collect();
            let after: Vec<Ex> = compared
                .iter()
                .map(|&c| {
                    let mut e = site_expr(p, c).clone();
                    let sign = f.fold_mut(&mut e);
                    let own = match p.stmts.get(c) {
                        Some(Stmt::Let(t, _)) => f.flipped.contains_key(t),
                        _ => false,
                    };
                    f.materialize_mut(&mut e, sign != own);
                    e
                })
                .collect();
            let counts: Vec<usize> = after.iter().map(negations).collect();
            if counts.iter().sum::<usize>() < before {
                improved = true;
                for ((&c, e), n) in compared.iter().zip(after).zip(counts) {
                    now[c] = n;
                    match p.stmts.get_mut(c) {
                        Some(Stmt::Let(_, x) | Stmt::SinCos(_, _, x)) => *x = e,
                        None => p.outputs[c - n_stmts] = e,
                    }
                }
            }
        }
        if !improved {
            break;
        }
    }
}

/// The expression of a statement (by position) or, past them, of an output.
fn site_expr(p: &Program, site: usize) -> &Ex {
    match p.stmts.get(site) {
        Some(Stmt::Let(_, e) | Stmt::SinCos(_, _, e)) => e,
        None => &p.outputs[site - p.stmts.len()],
    }
}

/// The temporaries `e` reads.
fn tmps_of(e: &Ex, out: &mut Vec<usize>) {
    match e {
        Ex::Tmp(t) => out.push(*t),
        Ex::Const(_) | Ex::Var(_) => {}
        Ex::Neg(a) | Ex::Call(_, a) => tmps_of(a, out),
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            tmps_of(a, out);
            tmps_of(b, out);
        }
        Ex::Select(_, parts) => parts.iter().for_each(|x| tmps_of(x, out)),
    }
}

/// The temporaries whose sign is the sign of `e`'s value: factors of its product or
/// quotient chain, through negations.
fn sign_factors(e: &Ex, out: &mut Vec<usize>) {
    match e {
        Ex::Tmp(t) => out.push(*t),
        Ex::Neg(a) => sign_factors(a, out),
        Ex::Mul(a, b) | Ex::Div(a, b) => {
            sign_factors(a, out);
            sign_factors(b, out);
        }
        _ => {}
    }
}

/// The negations written in `e`.
fn negations(e: &Ex) -> usize {
    match e {
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => 0,
        Ex::Neg(a) => 1 + negations(a),
        Ex::Call(_, a) => negations(a),
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            negations(a) + negations(b)
        }
        Ex::Select(_, parts) => parts.iter().map(negations).sum(),
    }
}

/// The first temporary `p` does not define.
fn first_free_tmp(p: &Program) -> usize {
    p.stmts
        .iter()
        .map(|s| match s {
            Stmt::Let(t, _) => t + 1,
            Stmt::SinCos(ts, tc, _) => ts.max(tc) + 1,
        })
        .max()
        .unwrap_or(0)
}

/// Each variable of `e` with the number of products it is a factor of.
fn var_factors(e: &Ex, out: &mut BTreeMap<Var, usize>) {
    match e {
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
        Ex::Mul(a, b) => {
            for x in [a, b] {
                if let Ex::Var(v) = &**x {
                    *out.entry(*v).or_default() += 1;
                }
                var_factors(x, out);
            }
        }
        Ex::Neg(a) | Ex::Call(_, a) => var_factors(a, out),
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            var_factors(a, out);
            var_factors(b, out);
        }
        Ex::Select(_, parts) => parts.iter().for_each(|x| var_factors(x, out)),
    }
}

/// How many times each temporary is read.
fn tmp_uses(p: &Program) -> FxHashMap<usize, usize> {
    fn walk(e: &Ex, out: &mut FxHashMap<usize, usize>) {
        match e {
            Ex::Tmp(t) => *out.entry(*t).or_default() += 1,
            Ex::Const(_) | Ex::Var(_) => {}
            Ex::Neg(a) | Ex::Call(_, a) => walk(a, out),
            Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
                walk(a, out);
                walk(b, out);
            }
            Ex::Select(_, parts) => parts.iter().for_each(|x| walk(x, out)),
        }
    }
    let mut out = FxHashMap::default();
    p.stmts.iter().for_each(|s| match s {
        Stmt::Let(_, e) | Stmt::SinCos(_, _, e) => walk(e, &mut out),
    });
    p.outputs.iter().for_each(|e| walk(e, &mut out));
    out
}

#[derive(Clone, Copy, PartialEq)]
enum Ctx {
    /// Under a negation (a product's factor there too).
    Negated,
    /// A term of a sum (a sign is free there).
    Term,
    /// Anywhere else.
    Bare,
}

/// Counts how each temporary is used (see [`Uses`]).
fn survey(e: &Ex, ctx: Ctx, uses: &mut FxHashMap<usize, Uses>) {
    match e {
        Ex::Tmp(t) => {
            let u = uses.entry(*t).or_default();
            match ctx {
                Ctx::Negated => u.negated += 1,
                Ctx::Term => {}
                Ctx::Bare => u.bare += 1,
            }
        }
        Ex::Const(_) | Ex::Var(_) => {}
        Ex::Neg(a) => survey(
            a,
            if ctx == Ctx::Negated {
                Ctx::Bare
            } else {
                Ctx::Negated
            },
            uses,
        ),
        Ex::Mul(a, b) | Ex::Div(a, b) => {
            // A factor's sign is the product's; a divisor's too.
            survey(a, ctx, uses);
            survey(b, ctx, uses);
        }
        Ex::Add(a, b) | Ex::Sub(a, b) => {
            survey(a, Ctx::Term, uses);
            survey(b, Ctx::Term, uses);
        }
        Ex::Call(_, a) => survey(a, Ctx::Bare, uses),
        Ex::Call2(_, a, b) => {
            survey(a, Ctx::Bare, uses);
            survey(b, Ctx::Bare, uses);
        }
        Ex::Select(_, parts) => parts.iter().for_each(|x| survey(x, Ctx::Bare, uses)),
    }
}

/// The fold of one program: the temporaries stored negated, and the variables available
/// negated.
struct Folder<'a> {
    flipped: FxHashMap<usize, ()>,
    negated: &'a Negated,
}

impl Folder<'_> {
    /// Folds `e` in place to a value and a pending sign (`true`: the value of `e` was minus
    /// the value it is now).
    fn fold_mut(&self, e: &mut Ex) -> bool {
        match e {
            Ex::Tmp(t) => self.flipped.contains_key(t),
            Ex::Const(c) if *c < 0.0 => {
                *c = -*c;
                true
            }
            Ex::Const(_) | Ex::Var(_) => false,
            Ex::Neg(a) => {
                let s = self.fold_mut(a);
                *e = take(a);
                !s
            }
            Ex::Mul(a, b) | Ex::Div(a, b) => self.fold_mut(a) != self.fold_mut(b),
            Ex::Add(..) | Ex::Sub(..) => {
                let mut signed = Vec::new();
                take(e).into_terms(true, &mut signed);
                for (plus, t) in &mut signed {
                    *plus = *plus != self.fold_mut(t);
                }
                let negated = signed.iter().all(|(plus, _)| !plus);
                if negated {
                    signed.iter_mut().for_each(|(plus, _)| *plus = true);
                }
                *e = rebuild(signed);
                negated
            }
            Ex::Call(_, a) => {
                let s = self.fold_mut(a);
                self.materialize_mut(a, s);
                false
            }
            Ex::Call2(_, a, b) => {
                for x in [a, b] {
                    let s = self.fold_mut(x);
                    self.materialize_mut(x, s);
                }
                false
            }
            Ex::Select(_, parts) => {
                for x in parts.iter_mut() {
                    let s = self.fold_mut(x);
                    self.materialize_mut(x, s);
                }
                false
            }
        }
    }

    /// True when a sign on `e` is free: a constant, a product or quotient with a factor that
    /// takes it, or a sum with a negative term or a term that takes it (`-(a - b)` is `b - a`);
    /// with `vars`, also a variable available negated, alone or in a product of two factors
    /// (in a longer product it would split pairs of factors the later passes share).
    fn absorbs(&self, e: &Ex, vars: bool) -> bool {
        match e {
            Ex::Const(_) | Ex::Sub(..) => true,
            Ex::Var(v) => vars && self.negated.tmps.contains_key(v),
            Ex::Mul(a, b) => {
                self.absorbs(a, false)
                    || self.absorbs(b, false)
                    || (vars && self.best_factor(e).is_some())
            }
            Ex::Add(a, b) => self.absorbs(a, vars) || self.absorbs(b, vars),
            Ex::Div(a, _) => self.absorbs(a, vars),
            _ => false,
        }
    }

    /// Negates `e` in place where that costs nothing (see [`Folder::absorbs`]), a constant,
    /// a difference or a sum's term before a variable available negated; false, and `e` as
    /// it was, where it would cost a negation.
    fn absorb(&self, e: &mut Ex) -> bool {
        if self.absorbs(e, false) {
            return self.absorb_at(e, false);
        }
        self.absorbs(e, true) && self.absorb_at(e, true)
    }

    /// Of a product of two factors, the more wanted variable available negated (the first of
    /// equals in the order of the variables); of a quotient, that of its numerator.
    fn best_factor(&self, e: &Ex) -> Option<(usize, Reverse<Var>)> {
        let rank = |x: &Ex, other: &Ex| match x {
            Ex::Var(v) if self.negated.tmps.contains_key(v) && !matches!(other, Ex::Mul(..)) => {
                Some((self.negated.rank.get(v).copied().unwrap_or(0), Reverse(*v)))
            }
            _ => None,
        };
        match e {
            Ex::Mul(a, b) => rank(a, b).max(rank(b, a)),
            Ex::Div(a, _) => self.best_factor(a),
            _ => None,
        }
    }

    /// Replaces the first `v` of a product chain by its negated temporary.
    fn negate_factor(&self, e: &mut Ex, v: Var) -> bool {
        match e {
            Ex::Var(w) if *w == v => match self.negated.tmps.get(&v) {
                Some(&t) => {
                    *e = Ex::Tmp(t);
                    true
                }
                None => false,
            },
            Ex::Mul(a, b) => self.negate_factor(a, v) || self.negate_factor(b, v),
            Ex::Div(a, _) => self.negate_factor(a, v),
            _ => false,
        }
    }

    fn absorb_at(&self, e: &mut Ex, vars: bool) -> bool {
        match e {
            Ex::Const(c) => {
                *c = -*c;
                true
            }
            Ex::Var(v) => match self.negated.tmps.get(v) {
                Some(&t) if vars => {
                    *e = Ex::Tmp(t);
                    true
                }
                _ => false,
            },
            Ex::Mul(..) | Ex::Div(..) if vars && !self.absorbs(e, false) => {
                match self.best_factor(e) {
                    Some((_, Reverse(v))) => self.negate_factor(e, v),
                    None => self.absorb_chain(e, vars),
                }
            }
            Ex::Mul(..) | Ex::Div(..) => self.absorb_chain(e, vars),
            Ex::Add(..) | Ex::Sub(..) => {
                if !self.absorbs(e, vars) {
                    return false;
                }
                let mut terms = Vec::new();
                std::mem::replace(e, Ex::Const(0.0)).into_terms(true, &mut terms);
                // Every term changes sign; where none is negative, one takes its sign itself.
                let mut taken = terms.iter().any(|(plus, _)| !plus);
                for (plus, t) in &mut terms {
                    if !taken && self.absorbs(t, vars) && self.absorb_at(t, vars) {
                        taken = true;
                    } else {
                        *plus = !*plus;
                    }
                }
                *e = rebuild(terms);
                true
            }
            _ => false,
        }
    }

    /// A product's or quotient's sign taken by the first factor that can.
    fn absorb_chain(&self, e: &mut Ex, vars: bool) -> bool {
        match e {
            Ex::Mul(a, b) => {
                if self.absorbs(a, vars) {
                    self.absorb_at(a, vars)
                } else {
                    self.absorb_at(b, vars)
                }
            }
            Ex::Div(a, _) => self.absorb_at(a, vars),
            _ => false,
        }
    }

    /// `e`, negated if `sign`: where that is free (see [`Folder::absorb`]), else as `-e`.
    fn materialize_mut(&self, e: &mut Ex, sign: bool) {
        if sign && !self.absorb(e) {
            *e = Ex::Neg(Box::new(take(e)));
        }
    }
}

/// `e`, leaving a placeholder.
fn take(e: &mut Ex) -> Ex {
    std::mem::replace(e, Ex::Const(0.0))
}

/// The sum of signed terms, a positive one first (there is one).
fn rebuild(mut signed: Vec<(bool, Ex)>) -> Ex {
    let first = signed.iter().position(|(plus, _)| *plus).unwrap_or(0);
    let (_, lead) = signed.remove(first);
    signed.into_iter().fold(lead, |acc, (plus, t)| {
        if plus {
            Ex::Add(Box::new(acc), Box::new(t))
        } else {
            Ex::Sub(Box::new(acc), Box::new(t))
        }
    })
}

/// The operations `p` executes (of a piecewise expression's branches, the dearer).
pub(crate) fn count_program(p: &Program) -> OpCount {
    let mut n = OpCount::default();
    for s in &p.stmts {
        match s {
            Stmt::Let(_, e) => count(e, &mut n),
            Stmt::SinCos(_, _, e) => {
                n.call += 1;
                count(e, &mut n);
            }
        }
    }
    p.outputs.iter().for_each(|e| count(e, &mut n));
    n
}

fn count(e: &Ex, n: &mut OpCount) {
    match e {
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
        Ex::Add(a, b) | Ex::Sub(a, b) => {
            n.add += 1;
            count(a, n);
            count(b, n);
        }
        Ex::Mul(a, b) => {
            n.mul += 1;
            count(a, n);
            count(b, n);
        }
        Ex::Div(a, b) => {
            n.div += 1;
            count(a, n);
            count(b, n);
        }
        Ex::Call2(_, a, b) => {
            n.call += 1;
            count(a, n);
            count(b, n);
        }
        Ex::Neg(a) => {
            n.neg += 1;
            count(a, n);
        }
        Ex::Call(_, a) => {
            n.call += 1;
            count(a, n);
        }
        Ex::Select(_, parts) => {
            n.cmp += 1;
            count(&parts[0], n);
            count(&parts[1], n);
            let (mut t, mut o) = (OpCount::default(), OpCount::default());
            count(&parts[2], &mut t);
            count(&parts[3], &mut o);
            let dearer = if t.total() >= o.total() { t } else { o };
            n.add += dearer.add;
            n.mul += dearer.mul;
            n.div += dearer.div;
            n.neg += dearer.neg;
            n.call += dearer.call;
            n.cmp += dearer.cmp;
        }
    }
}
