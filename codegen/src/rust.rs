//! The Rust emitter: one flat function per spec item, a `Params` struct, metadata, and a
//! table of every function for tools; formatted with prettyplease.
//!
//! How the text is made, the same bytes in every case as prettyplease formatting the whole
//! file at once:
//! - the items are built as syn trees and formatted by prettyplease one at a time (the
//!   metadata and `Params` while the functions are derived, each function and its entry of
//!   the `FUNCTIONS` table by the thread that lowered it), then put one after another;
//! - in a function body, a statement whose one-line text fits within prettyplease's margin
//!   is written directly as that line, which is how prettyplease prints it (tested at every
//!   length around the margin, and on whole files against formatting every statement);
//!   longer statements and the returned value are built as syntax and formatted.
//!
//! Conventions of the emitted code:
//! - every function takes `x: &[f64; NX]`, then `u: &[f64; NU]` if it reads the inputs, then
//!   `p: &Params`, and returns fixed-size arrays: `f64` for a scalar, `[f64; n]` for a vector,
//!   `[[f64; cols]; rows]` for a matrix (row-major), a tuple when it has several blocks;
//! - no allocation, no panic, no `unsafe`; the float functions go through a private
//!   `mod math` of `f64` methods (`std`), or of the `libm` crate when the including crate
//!   enables its feature `libm` (`no_std`);
//! - constants are printed with the shortest representation that reads back to the same
//!   `f64` (Rust's `{:?}`), so the code is exact and byte-for-byte deterministic.

use crate::derive::GeneratedFunction;
use crate::expr::{Cmp, Func, Func2, NodeId, Var};
use crate::infix::{self, Conditional, Spelling};
use crate::model::{ModelSpec, Symbol};
use crate::program::{Ex, OpCount, Program, Stmt};
use proc_macro2::{Literal, Span};
use quote::quote;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use syntax::{
    array_expr, array_ty, attr_list, bool_expr, call_expr, deref_expr, doc, ident, ident_pat,
    let_stmt, method_call, path, path_expr, ref_expr, ref_ty, slice_ty, str_expr, ty, usize_expr,
};

mod syntax;

/// A function ready to print: its derivation and its program.
pub struct Lowered<'a> {
    /// What it computes.
    pub function: &'a GeneratedFunction,
    /// How.
    pub program: Program,
}

/// A non-negative finite value as the shortest literal that reads back to the same `f64`:
/// Rust's `{:?}`, with an exponent only where `{:?}` uses one.
///
/// The literal is kept as a token (`Lit::Verbatim`): prettyplease prints its text as it
/// prints a `Lit::Float`'s, and treats both alike, while syn's `Lit::new` would re-read
/// the digits into a structure the printer never uses.
fn float_literal(v: f64) -> syn::Lit {
    let repr = format!("{v:?}");
    if repr.contains('e') {
        syn::Lit::Float(syn::LitFloat::new(&repr, Span::call_site()))
    } else {
        syn::Lit::Verbatim(Literal::f64_unsuffixed(v))
    }
}

/// Precedence levels: 0 sums, 1 products, 2 unary minus, 3 postfix and atoms.
///
/// Function bodies are built as syn syntax trees directly (no token round trip), which keeps
/// emission linear in the size of the code.
struct Code {
    expr: syn::Expr,
    prec: u8,
}

impl Code {
    fn at_least(self, prec: u8) -> syn::Expr {
        if self.prec < prec {
            syn::Expr::Paren(syn::ExprParen {
                attrs: Vec::new(),
                paren_token: Default::default(),
                expr: Box::new(self.expr),
            })
        } else {
            self.expr
        }
    }
}

fn float_expr(v: f64) -> syn::Expr {
    let lit = syn::Expr::Lit(syn::ExprLit {
        attrs: Vec::new(),
        lit: float_literal(v.abs()),
    });
    if v.is_sign_negative() {
        neg_expr(lit)
    } else {
        lit
    }
}

fn neg_expr(e: syn::Expr) -> syn::Expr {
    syn::Expr::Unary(syn::ExprUnary {
        attrs: Vec::new(),
        op: syn::UnOp::Neg(Default::default()),
        expr: Box::new(e),
    })
}

fn index_expr(base: &str, i: usize) -> syn::Expr {
    syn::Expr::Index(syn::ExprIndex {
        attrs: Vec::new(),
        expr: Box::new(path_expr(&[base])),
        bracket_token: Default::default(),
        index: Box::new(syntax::lit_expr(syn::Lit::Verbatim(
            Literal::usize_unsuffixed(i),
        ))),
    })
}

/// `math::name(args)`: every float function goes through the emitted `mod math`.
fn math_call(name: &str, args: Vec<syn::Expr>) -> syn::Expr {
    call_expr(path_expr(&["math", name]), args)
}

/// The name of a one-argument function in the emitted `mod math` (Rust's method names).
pub(crate) fn func_name(f: Func) -> &'static str {
    match f {
        Func::Sqrt => "sqrt",
        Func::Exp => "exp",
        Func::Ln => "ln",
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Tanh => "tanh",
        Func::Abs => "abs",
        Func::Asin => "asin",
        Func::Acos => "acos",
        Func::Atan => "atan",
        Func::Sinh => "sinh",
        Func::Cosh => "cosh",
        Func::Cbrt => "cbrt",
    }
}

/// The name of a two-argument function in the emitted `mod math`.
pub(crate) fn func2_name(f: Func2) -> &'static str {
    match f {
        Func2::Powf => "powf",
        Func2::Atan2 => "atan2",
        Func2::Min => "min",
        Func2::Max => "max",
        Func2::Hypot => "hypot",
    }
}

/// The functions of `mod math`: (name, arity, the `libm` function).
const MATH: [(&str, usize, &str); 20] = [
    ("sqrt", 1, "sqrt"),
    ("exp", 1, "exp"),
    ("ln", 1, "log"),
    ("sin", 1, "sin"),
    ("cos", 1, "cos"),
    ("tan", 1, "tan"),
    ("tanh", 1, "tanh"),
    ("abs", 1, "fabs"),
    ("sin_cos", 1, "sincos"),
    ("powf", 2, "pow"),
    ("atan2", 2, "atan2"),
    ("min", 2, "fmin"),
    ("max", 2, "fmax"),
    ("asin", 1, "asin"),
    ("acos", 1, "acos"),
    ("atan", 1, "atan"),
    ("sinh", 1, "sinh"),
    ("cosh", 1, "cosh"),
    ("cbrt", 1, "cbrt"),
    ("hypot", 2, "hypot"),
];

/// The C math library's name for the function of `mod math` called `name` (`log` for
/// `ln`, `fabs` for `abs`): what the `libm` crate and `<math.h>` call it.
pub(crate) fn libm_name(name: &str) -> &'static str {
    MATH.iter().find(|m| m.0 == name).map_or("", |m| m.2)
}

/// The position of a function in [`MATH`].
fn math_index(name: &str) -> u32 {
    MATH.iter().position(|m| m.0 == name).map_or(0, |i| 1 << i)
}

/// The functions of `mod math` a program calls, as a bit set over [`MATH`].
fn math_mask(program: &Program) -> u32 {
    fn walk(e: &Ex, used: &mut u32) {
        match e {
            Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
            Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) => {
                walk(a, used);
                walk(b, used);
            }
            Ex::Neg(a) => walk(a, used),
            Ex::Call(f, a) => {
                *used |= math_index(func_name(*f));
                walk(a, used);
            }
            Ex::Call2(f, a, b) => {
                *used |= math_index(func2_name(*f));
                walk(a, used);
                walk(b, used);
            }
            Ex::Select(_, parts) => parts.iter().for_each(|p| walk(p, used)),
        }
    }
    let mut used = 0;
    for s in &program.stmts {
        match s {
            Stmt::Let(_, e) => walk(e, &mut used),
            Stmt::SinCos(_, _, e) => {
                used |= math_index("sin_cos");
                walk(e, &mut used);
            }
        }
    }
    program.outputs.iter().for_each(|e| walk(e, &mut used));
    used
}

/// `mod math`: the float functions the programs call (`used`, a bit set over [`MATH`]),
/// through `f64` methods (`std`) or, when the crate that includes the code has the feature
/// `libm`, through the `libm` crate (`no_std`). Always inlined, so the indirection costs
/// nothing.
fn math_module(used: u32) -> syn::Item {
    let mut items = Vec::new();
    for (_, &(name, arity, libm)) in MATH
        .iter()
        .enumerate()
        .filter(|(i, _)| used & (1 << i) != 0)
    {
        let f64_ty = || ty("f64");
        let mut args = vec![syntax::arg("x", f64_ty())];
        let mut operands = Vec::new();
        if arity == 2 {
            args.push(syntax::arg("y", f64_ty()));
            operands.push(path_expr(&["y"]));
        }
        let ret = if name == "sin_cos" {
            syntax::tuple_ty([f64_ty(), f64_ty()])
        } else {
            f64_ty()
        };
        let mut libm_args = vec![path_expr(&["x"])];
        libm_args.extend(operands.iter().cloned());
        let via_libm = call_expr(path_expr(&["libm", libm]), libm_args);
        let via_std = method_call(path_expr(&["x"]), name, operands);
        let feature = syntax::feature_tokens("libm");
        let not_feature: proc_macro2::TokenStream = [
            proc_macro2::TokenTree::Ident(ident("not")),
            proc_macro2::TokenTree::Group(proc_macro2::Group::new(
                proc_macro2::Delimiter::Parenthesis,
                feature.clone(),
            )),
        ]
        .into_iter()
        .collect();
        for (cfg, body) in [(feature, via_libm), (not_feature, via_std)] {
            items.push(syntax::fn_item(
                vec![attr_list("cfg", cfg), attr_list("inline", quote!(always))],
                syntax::public(),
                syntax::signature(name, args.clone(), Some(ret.clone())),
                vec![syn::Stmt::Expr(body, None)],
            ));
        }
    }
    syn::Item::Mod(syn::ItemMod {
        attrs: vec![
            doc(" The float functions of the generated code: `f64` methods (`std`), or the `libm`"),
            doc(" crate when the including crate enables its feature `libm` (for `no_std`)."),
            attr_list("allow", quote!(unexpected_cfgs)),
        ],
        vis: syn::Visibility::Inherited,
        unsafety: None,
        mod_token: Default::default(),
        ident: ident("math"),
        content: Some((Default::default(), items)),
        semi: None,
    })
}

fn block_of(e: syn::Expr) -> syn::Block {
    syn::Block {
        brace_token: Default::default(),
        stmts: vec![syn::Stmt::Expr(e, None)],
    }
}

fn tmp_name(t: usize) -> String {
    format!("t{t}")
}

struct Printer<'a> {
    spec: &'a ModelSpec,
    /// Built syntax of each constant and leaf, cloned where used: building a literal
    /// re-reads its text, which dominates emission otherwise.
    leaves: std::cell::RefCell<rustc_hash::FxHashMap<LeafKey, syn::Expr>>,
    /// The name of each temporary `tN`, by `N`, built once (the same in every function).
    tmps: std::cell::RefCell<Vec<Option<proc_macro2::Ident>>>,
    /// Whether statements that fit on a line are written as text (the layout prettyplease
    /// gives them) rather than built as syntax and formatted; off only to test that the
    /// two agree.
    text_lines: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum LeafKey {
    Const(u64),
    Var(Var),
}

impl Printer<'_> {
    fn leaf(&self, key: LeafKey, build: impl FnOnce() -> syn::Expr) -> syn::Expr {
        if let Some(e) = self.leaves.borrow().get(&key) {
            return e.clone();
        }
        let e = build();
        self.leaves.borrow_mut().insert(key, e.clone());
        e
    }

    /// The name `tN` of temporary `N`.
    fn tmp_ident(&self, t: usize) -> proc_macro2::Ident {
        let mut tmps = self.tmps.borrow_mut();
        if tmps.len() <= t {
            tmps.resize(t + 1, None);
        }
        tmps[t].get_or_insert_with(|| ident(&tmp_name(t))).clone()
    }

    /// Temporary `N` read.
    fn tmp(&self, t: usize) -> syn::Expr {
        syn::Expr::Path(syn::ExprPath {
            attrs: Vec::new(),
            qself: None,
            path: self.tmp_ident(t).into(),
        })
    }

    fn var(&self, v: Var) -> syn::Expr {
        match v {
            Var::State(i) => index_expr("x", i),
            Var::Input(i) => index_expr("u", i),
            Var::Param(i) => syn::Expr::Field(syn::ExprField {
                attrs: Vec::new(),
                base: Box::new(path_expr(&["p"])),
                dot_token: Default::default(),
                member: syn::Member::Named(ident(&self.spec.params[i].name)),
            }),
        }
    }

    fn code(&self, e: &Ex) -> Code {
        let bin = |a: &Ex, b: &Ex, op: syn::BinOp, prec: u8| {
            let l = self.code(a).at_least(prec);
            let r = self.code(b).at_least(prec + 1);
            Code {
                expr: syn::Expr::Binary(syn::ExprBinary {
                    attrs: Vec::new(),
                    left: Box::new(l),
                    op,
                    right: Box::new(r),
                }),
                prec,
            }
        };
        match e {
            Ex::Const(v) => Code {
                expr: self.leaf(LeafKey::Const(v.to_bits()), || float_expr(*v)),
                prec: if v.is_sign_negative() { 2 } else { 3 },
            },
            Ex::Var(v) => Code {
                expr: self.leaf(LeafKey::Var(*v), || self.var(*v)),
                prec: 3,
            },
            Ex::Tmp(t) => Code {
                expr: self.tmp(*t),
                prec: 3,
            },
            Ex::Add(a, b) => bin(a, b, syn::BinOp::Add(Default::default()), 0),
            Ex::Sub(a, b) => bin(a, b, syn::BinOp::Sub(Default::default()), 0),
            Ex::Mul(a, b) => bin(a, b, syn::BinOp::Mul(Default::default()), 1),
            Ex::Div(a, b) => bin(a, b, syn::BinOp::Div(Default::default()), 1),
            Ex::Neg(a) => Code {
                expr: neg_expr(self.code(a).at_least(3)),
                prec: 2,
            },
            Ex::Call(f, a) => Code {
                expr: math_call(func_name(*f), vec![self.code(a).expr]),
                prec: 3,
            },
            Ex::Call2(f, a, b) => Code {
                expr: math_call(func2_name(*f), vec![self.code(a).expr, self.code(b).expr]),
                prec: 3,
            },
            Ex::Select(c, parts) => {
                let [a, b, t, e] = &**parts;
                let op = match c {
                    Cmp::Lt => syn::BinOp::Lt(Default::default()),
                    Cmp::Le => syn::BinOp::Le(Default::default()),
                    Cmp::Gt => syn::BinOp::Gt(Default::default()),
                    Cmp::Ge => syn::BinOp::Ge(Default::default()),
                };
                let cond = syn::Expr::Binary(syn::ExprBinary {
                    attrs: Vec::new(),
                    left: Box::new(self.code(a).at_least(1)),
                    op,
                    right: Box::new(self.code(b).at_least(1)),
                });
                let otherwise = syn::Expr::Block(syn::ExprBlock {
                    attrs: Vec::new(),
                    label: None,
                    block: block_of(self.code(e).expr),
                });
                Code {
                    expr: syn::Expr::If(syn::ExprIf {
                        attrs: Vec::new(),
                        if_token: Default::default(),
                        cond: Box::new(cond),
                        then_branch: block_of(self.code(t).expr),
                        else_branch: Some((Default::default(), Box::new(otherwise))),
                    }),
                    prec: 0,
                }
            }
        }
    }

    /// `tN` as a pattern.
    fn tmp_pat(&self, t: usize) -> syn::Pat {
        syn::Pat::Ident(syn::PatIdent {
            attrs: Vec::new(),
            by_ref: None,
            mutability: None,
            ident: self.tmp_ident(t),
            subpat: None,
        })
    }

    fn stmt(&self, s: &Stmt) -> syn::Stmt {
        match s {
            Stmt::Let(t, e) => let_stmt(self.tmp_pat(*t), self.code(e).expr),
            Stmt::SinCos(ts, tc, e) => {
                let pat = syn::Pat::Tuple(syn::PatTuple {
                    attrs: Vec::new(),
                    paren_token: Default::default(),
                    elems: [self.tmp_pat(*ts), self.tmp_pat(*tc)].into_iter().collect(),
                });
                let_stmt(pat, math_call("sin_cos", vec![self.code(e).expr]))
            }
        }
    }

    fn block_type(shape: &[usize]) -> syn::Type {
        let f64_ty = ty("f64");
        match shape {
            [] => f64_ty,
            [n] => array_ty(f64_ty, usize_expr(*n)),
            [r, c] => array_ty(array_ty(f64_ty, usize_expr(*c)), usize_expr(*r)),
            _ => syntax::tuple_ty([]),
        }
    }

    /// The value of one block from its entries, moved in (row-major for a matrix).
    fn block_value(shape: &[usize], entries: Vec<syn::Expr>) -> Result<syn::Expr, crate::Error> {
        Ok(match shape {
            [_, c] => {
                if *c == 0 {
                    return Err(crate::Error::Internal(
                        "a matrix block without columns".into(),
                    ));
                }
                let mut rows = Vec::with_capacity(entries.len() / c + 1);
                let mut it = entries.into_iter().peekable();
                while it.peek().is_some() {
                    rows.push(array_expr(it.by_ref().take(*c)));
                }
                array_expr(rows)
            }
            [_] => array_expr(entries),
            _ => entries
                .into_iter()
                .next()
                .unwrap_or_else(|| float_expr(0.0)),
        })
    }

    /// The formatted text of a function.
    fn function(&self, l: &Lowered) -> Result<String, crate::Error> {
        let f = l.function;
        let mut attrs: Vec<syn::Attribute> = f.doc.iter().map(|d| doc(&format!(" {d}"))).collect();
        attrs.push(doc(" "));
        for b in &f.blocks {
            attrs.push(doc(&format!(" - `{}`: {}.", b.name, b.layout)));
        }
        attrs.push(doc(" "));
        attrs.push(doc(&format!(
            " {} operations ({}).",
            l.program.ops.total(),
            l.program.ops
        )));
        attrs.push(attr_list(
            "allow",
            quote!(non_snake_case, unused_variables, clippy::all),
        ));
        attrs.push(syntax::attr_path("inline"));
        let mut types: Vec<syn::Type> = f
            .blocks
            .iter()
            .map(|b| Self::block_type(&b.shape))
            .collect();
        let ret = if types.len() == 1 {
            types.remove(0)
        } else {
            syntax::tuple_ty(types)
        };
        let sig = syntax::signature(&f.name, self.inputs(f.uses_input), Some(ret));
        let mut entries = l.program.outputs.iter().map(|e| self.code(e).expr);
        let mut values = Vec::with_capacity(f.blocks.len());
        for b in &f.blocks {
            let part: Vec<syn::Expr> = entries.by_ref().take(b.nodes.len()).collect();
            values.push(Self::block_value(&b.shape, part)?);
        }
        let value = if values.len() == 1 {
            values.remove(0)
        } else {
            syn::Expr::Tuple(syn::ExprTuple {
                attrs: Vec::new(),
                paren_token: Default::default(),
                elems: values.into_iter().collect(),
            })
        };
        // Statements that fit on a line are written as text in runs, each run standing in
        // the syntax tree as a marker statement until the function is formatted.
        let mut stmts: Vec<syn::Stmt> = Vec::new();
        let mut runs: Vec<String> = Vec::new();
        let mut run = String::new();
        for s in &l.program.stmts {
            if !(self.text_lines && self.line(s, &mut run)) {
                if !run.is_empty() {
                    stmts.push(run_marker(runs.len()));
                    runs.push(std::mem::take(&mut run));
                }
                stmts.push(self.stmt(s));
            }
        }
        if !run.is_empty() {
            stmts.push(run_marker(runs.len()));
            runs.push(run);
        }
        stmts.push(syn::Stmt::Expr(value, None));
        let item = syntax::fn_item(attrs, syntax::public(), sig, stmts);
        splice_runs(&unparse(vec![item]), &runs)
    }

    /// Appends `s` as one line of text, `let tN = ...;` with its newline and without its
    /// indentation, if it fits within [`LINE_WIDTH`] at [`BODY_INDENT`]: then prettyplease
    /// would print it so. Returns whether it did; otherwise `out` is as it was.
    fn line(&self, s: &Stmt, out: &mut String) -> bool {
        let start = out.len();
        out.push_str("let ");
        let e = match s {
            Stmt::Let(t, e) => {
                infix::write_tmp(*t, out);
                out.push_str(" = ");
                e
            }
            Stmt::SinCos(ts, tc, e) => {
                out.push('(');
                infix::write_tmp(*ts, out);
                out.push_str(", ");
                infix::write_tmp(*tc, out);
                out.push_str(") = math::sin_cos(");
                e
            }
        };
        // The Rust spelling has no failing constant: every program constant is finite.
        let written = infix::write(self, e, out).is_ok();
        if matches!(s, Stmt::SinCos(..)) {
            out.push(')');
        }
        out.push(';');
        let line = &out[start..];
        if written && line.is_ascii() && BODY_INDENT + line.len() <= LINE_WIDTH {
            out.push('\n');
            true
        } else {
            out.truncate(start);
            false
        }
    }

    /// `x: &[f64; NX], [u: &[f64; NU],] p: &Params`.
    fn inputs(&self, uses_input: bool) -> Vec<syn::FnArg> {
        let vector = |len: &str| ref_ty(array_ty(ty("f64"), path_expr(&[len])), None, false);
        let mut inputs = vec![syntax::arg("x", vector("NX"))];
        if uses_input {
            inputs.push(syntax::arg("u", vector("NU")));
        }
        inputs.push(syntax::arg("p", ref_ty(ty("Params"), None, false)));
        inputs
    }

    /// The `FUNCTIONS` table entry: a uniform, flattened call for tools.
    fn table_entry(&self, f: &GeneratedFunction, operations: usize) -> syn::Expr {
        let name_str = f.name.as_str();
        let doc_line = f.doc.first().map_or("", |d| d.as_str());
        let mut call_args = vec![path_expr(&["x"])];
        if f.uses_input {
            call_args.push(path_expr(&["u"]));
        }
        call_args.push(path_expr(&["p"]));
        let call = call_expr(path_expr(&[name_str]), call_args);
        let blocks_info = f.blocks.iter().map(|b| {
            syntax::struct_expr(
                path(&["BlockInfo"]),
                [
                    (ident("name"), str_expr(&b.name)),
                    (
                        ident("shape"),
                        ref_expr(array_expr(b.shape.iter().map(|&d| usize_expr(d)))),
                    ),
                ],
            )
        });
        // The returned blocks, flattened row-major, as one iterator over `&f64`.
        let mut empty = path(&["core", "iter", "empty"]);
        if let Some(last) = empty.segments.last_mut() {
            last.arguments =
                syn::PathArguments::AngleBracketed(syn::AngleBracketedGenericArguments {
                    colon2_token: Some(Default::default()),
                    lt_token: Default::default(),
                    args: [syn::GenericArgument::Type(ref_ty(ty("f64"), None, false))]
                        .into_iter()
                        .collect(),
                    gt_token: Default::default(),
                });
        }
        let mut values = call_expr(
            syn::Expr::Path(syn::ExprPath {
                attrs: Vec::new(),
                qself: None,
                path: empty,
            }),
            [],
        );
        for (k, b) in f.blocks.iter().enumerate() {
            let base = if f.blocks.len() == 1 {
                path_expr(&["r"])
            } else {
                syntax::tuple_field(path_expr(&["r"]), k)
            };
            let part = match b.shape.len() {
                0 => call_expr(path_expr(&["core", "iter", "once"]), [ref_expr(base)]),
                1 => method_call(base, "iter", []),
                _ => method_call(method_call(base, "as_flattened", []), "iter", []),
            };
            values = method_call(values, "chain", [part]);
        }
        let pairs = method_call(
            method_call(path_expr(&["out"]), "iter_mut", []),
            "zip",
            [values],
        );
        let copy = syn::Expr::Assign(syn::ExprAssign {
            attrs: Vec::new(),
            left: Box::new(deref_expr(path_expr(&["o"]))),
            eq_token: Default::default(),
            right: Box::new(deref_expr(path_expr(&["v"]))),
        });
        let for_loop = syn::Expr::ForLoop(syn::ExprForLoop {
            attrs: Vec::new(),
            label: None,
            for_token: Default::default(),
            pat: Box::new(syntax::tuple_pat([ident_pat("o"), ident_pat("v")])),
            in_token: Default::default(),
            expr: Box::new(pairs),
            body: syntax::block(vec![syn::Stmt::Expr(copy, Some(Default::default()))]),
        });
        let eval = syn::Expr::Closure(syn::ExprClosure {
            attrs: Vec::new(),
            lifetimes: None,
            modifiers: Default::default(),
            constness: None,
            asyncness: None,
            capture: None,
            inputs_begin: Default::default(),
            inputs: ["x", "u", "p", "out"].into_iter().map(ident_pat).collect(),
            inputs_end: Default::default(),
            output: syn::ReturnType::Default,
            body: Box::new(syntax::block_expr(vec![
                let_stmt(syntax::wild_pat(), path_expr(&["u"])),
                let_stmt(ident_pat("r"), call),
                syn::Stmt::Expr(for_loop, None),
            ])),
        });
        let len: usize = f.blocks.iter().map(|b| b.nodes.len()).sum();
        syntax::struct_expr(
            path(&["FunctionInfo"]),
            [
                (ident("name"), str_expr(name_str)),
                (ident("doc"), str_expr(doc_line)),
                (ident("uses_input"), bool_expr(f.uses_input)),
                (ident("blocks"), ref_expr(array_expr(blocks_info))),
                (ident("len"), usize_expr(len)),
                (ident("operations"), usize_expr(operations)),
                (ident("eval"), eval),
            ],
        )
    }
}

impl Spelling for Printer<'_> {
    const CONDITIONAL: Conditional = Conditional::IfElse;
    const FIELD: &'static str = ".";

    fn constant(&self, v: f64, out: &mut String) -> Result<(), crate::Error> {
        use std::fmt::Write;
        let _ = write!(out, "{v:?}");
        Ok(())
    }

    fn param(&self, i: usize) -> &str {
        &self.spec.params[i].name
    }

    fn func(&self, f: Func, out: &mut String) {
        out.push_str("math::");
        out.push_str(func_name(f));
    }

    fn func2(&self, f: Func2, out: &mut String) {
        out.push_str("math::");
        out.push_str(func2_name(f));
    }
}

/// The column prettyplease keeps lines within (its margin).
const LINE_WIDTH: usize = 89;

/// The indentation of a statement in a function body.
const BODY_INDENT: usize = 4;

/// The name of the marker macro that holds the place of a run of text statements.
const RUN_MARKER: &str = "dynsurf_run";

/// `dynsurf_run!(k);`: holds the place of run `k` in a function's syntax tree.
fn run_marker(k: usize) -> syn::Stmt {
    syn::Stmt::Macro(syn::StmtMacro {
        attrs: Vec::new(),
        mac: syn::Macro {
            path: path(&[RUN_MARKER]),
            bang_token: Default::default(),
            delimiter: syn::MacroDelimiter::Paren(Default::default()),
            tokens: proc_macro2::TokenTree::Literal(Literal::usize_unsuffixed(k)).into(),
        },
        semi_token: Some(Default::default()),
    })
}

/// A formatted function with each marker line `dynsurf_run!(k);` replaced by the lines of
/// run `k`, at the marker's indentation (which must be [`BODY_INDENT`], the indentation the
/// runs were measured at).
fn splice_runs(text: &str, runs: &[String]) -> Result<String, crate::Error> {
    if runs.is_empty() {
        return Ok(text.to_string());
    }
    let mut out =
        String::with_capacity(text.len() + runs.iter().map(|r| r.len() * 9 / 8).sum::<usize>());
    let mut used = 0;
    for line in text.split_inclusive('\n') {
        let body = line.trim_start_matches(' ');
        let indent = line.len() - body.len();
        let k = body
            .strip_prefix(RUN_MARKER)
            .and_then(|r| r.strip_prefix("!("))
            .and_then(|r| r.strip_suffix(");\n"))
            .and_then(|k| k.parse::<usize>().ok());
        match k {
            Some(k) if k == used && indent == BODY_INDENT => {
                for l in runs[k].split_inclusive('\n') {
                    out.push_str(&line[..indent]);
                    out.push_str(l);
                }
                used += 1;
            }
            _ => out.push_str(line),
        }
    }
    if used == runs.len() {
        Ok(out)
    } else {
        Err(crate::Error::Internal(format!(
            "{} of {} runs of statements found their place in the formatted function",
            used,
            runs.len()
        )))
    }
}

/// `&str`.
fn str_ty() -> syn::Type {
    ref_ty(ty("str"), None, false)
}

/// `[elem; LEN]`.
fn table_ty(elem: syn::Type, len: &str) -> syn::Type {
    array_ty(elem, path_expr(&[len]))
}

/// `pub const NAME: [&str; LEN] = [...]` with a doc line.
fn str_table(doc_line: &str, name: &str, len: &str, values: &[&str]) -> syn::Item {
    syntax::const_item(
        vec![doc(doc_line)],
        name,
        table_ty(str_ty(), len),
        array_expr(values.iter().map(|v| str_expr(v))),
    )
}

/// `pub const NAME: [f64; LEN] = [...]` with a doc line.
fn float_table(doc_line: &str, name: &str, len: &str, values: Vec<syn::Expr>) -> syn::Item {
    syntax::const_item(
        vec![doc(doc_line)],
        name,
        table_ty(ty("f64"), len),
        array_expr(values),
    )
}

fn symbol_consts(out: &mut Vec<syn::Item>, prefix: &str, what: &str, syms: &[Symbol], len: &str) {
    let names: Vec<&str> = syms.iter().map(|s| s.name.as_str()).collect();
    let units: Vec<&str> = syms.iter().map(|s| s.unit.as_str()).collect();
    let docs: Vec<&str> = syms.iter().map(|s| s.doc.as_str()).collect();
    out.push(str_table(
        &format!(" Names of the {what}, in order."),
        &format!("{prefix}_NAMES"),
        len,
        &names,
    ));
    out.push(str_table(
        &format!(" Units of the {what}."),
        &format!("{prefix}_UNITS"),
        len,
        &units,
    ));
    out.push(str_table(
        &format!(" One line on each of the {what}."),
        &format!("{prefix}_DOCS"),
        len,
        &docs,
    ));
}

/// The items around the functions that need only the declarations: the head (metadata,
/// `Params`) and the tail (`BlockInfo`, `FunctionInfo`).
pub(crate) struct Frame {
    head: String,
    tail: String,
}

/// Formats the [`Frame`] of a model; `spec` needs only its declarations (see
/// [`ModelSpec::declarations`]).
pub(crate) fn format_frame(spec: &ModelSpec) -> Frame {
    Frame {
        head: unparse(head_items(spec)),
        tail: unparse(tail_items()),
    }
}

/// Lowers one derived function to its program.
pub(crate) fn lower(graph: &crate::Graph, f: &GeneratedFunction) -> Program {
    let roots: Vec<NodeId> = f
        .blocks
        .iter()
        .flat_map(|b| b.nodes.iter().copied())
        .collect();
    crate::program::lower(graph, &roots)
}

/// What the items around the functions need of a lowered function.
#[derive(Clone, Copy)]
struct Summary {
    ops: OpCount,
    /// The functions of `mod math` it calls, a bit set over [`MATH`].
    math: u32,
}

/// The work shared by the emitting threads: each takes the next function to lower, build
/// and format until none is left, and leaves its result in the function's slot, so the
/// output does not depend on scheduling.
struct Jobs<'a> {
    spec: &'a ModelSpec,
    functions: &'a [GeneratedFunction],
    /// The functions in the order they are taken: the largest first.
    order: Vec<usize>,
    next: AtomicUsize,
    /// Each function's summary, its text and that of its entry in the `FUNCTIONS` table,
    /// once they are formatted.
    done: Vec<OnceLock<Done>>,
}

/// A function lowered and formatted: its summary, then its text and that of its entry in
/// the `FUNCTIONS` table (or why they could not be printed).
type Done = (Summary, Result<(String, String), crate::Error>);

impl<'a> Jobs<'a> {
    fn new(spec: &'a ModelSpec, functions: &'a [GeneratedFunction]) -> Self {
        // How big each function is, in nodes it reaches: its cost, roughly, before it is
        // lowered.
        let mut seen = vec![usize::MAX; spec.graph.len()];
        let mut stack = Vec::new();
        let sizes: Vec<usize> = functions
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let mut size = 0;
                stack.extend(f.blocks.iter().flat_map(|b| b.nodes.iter().copied()));
                while let Some(id) = stack.pop() {
                    if let Some(mark) = seen.get_mut(id.index())
                        && *mark != i
                    {
                        *mark = i;
                        size += 1;
                        stack.extend(spec.graph.node(id).children());
                    }
                }
                size
            })
            .collect();
        let mut order: Vec<usize> = (0..functions.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(sizes[i]));
        Jobs {
            spec,
            functions,
            order,
            next: AtomicUsize::new(0),
            done: functions.iter().map(|_| OnceLock::new()).collect(),
        }
    }

    /// Takes jobs until none is left.
    fn work(&self) {
        let printer = Printer {
            spec: self.spec,
            leaves: Default::default(),
            tmps: Default::default(),
            text_lines: true,
        };
        while let Some(&i) = self.order.get(self.next.fetch_add(1, Ordering::Relaxed)) {
            let function = &self.functions[i];
            let program = lower(&self.spec.graph, function);
            let lowered = Lowered { function, program };
            let _ = self.done[i].set(print(&printer, &lowered, self.functions.len()));
        }
    }
}

/// One lowered function of `n` formatted, with its entry of the `FUNCTIONS` table.
fn print(printer: &Printer, l: &Lowered, n: usize) -> Done {
    let summary = Summary {
        ops: l.program.ops,
        math: math_mask(&l.program),
    };
    let text = printer.function(l).map(|text| {
        let entry = table_entry_text(printer, l.function, summary.ops.total(), n);
        (text, entry)
    });
    (summary, text)
}

/// Every function of a model lowered and formatted, with its entry of the `FUNCTIONS`
/// table, waiting for the items around them (see [`assemble_file`]).
pub(crate) struct Printed {
    done: Vec<Done>,
}

impl Printed {
    /// Operation count of each function, in order.
    pub(crate) fn operations(&self) -> Vec<OpCount> {
        self.done.iter().map(|(s, _)| s.ops).collect()
    }
}

/// Lowers, builds and formats every function, largest first, on as many threads of the
/// generator's pool as there are (it must run on one). Each result goes to the function's
/// slot, so the output does not depend on scheduling.
pub(crate) fn lower_and_print(spec: &ModelSpec, functions: &[GeneratedFunction]) -> Printed {
    let jobs = Jobs::new(spec, functions);
    let helpers = rayon::current_num_threads().min(functions.len()).max(1) - 1;
    rayon::scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| jobs.work());
        }
        jobs.work();
    });
    Printed {
        done: jobs
            .done
            .into_iter()
            .map(|d| {
                // Every slot is filled once the scope has ended (a panic would have ended
                // the generation).
                d.into_inner().unwrap_or_else(|| {
                    let ops = OpCount::default();
                    let lost = crate::Error::Internal("a function was not printed".into());
                    (Summary { ops, math: 0 }, Err(lost))
                })
            })
            .collect(),
    }
}

/// The whole file from its formatted pieces: the [`Frame`], `mod math`, the functions and
/// the `FUNCTIONS` table, one after another. The text is the same as formatting the whole
/// file at once.
pub(crate) fn assemble_file<'a>(
    spec: &ModelSpec,
    functions: impl IntoIterator<Item = &'a GeneratedFunction>,
    frame: Frame,
    printed: Printed,
) -> Result<String, crate::Error> {
    let math = unparse(vec![math_module(
        printed.done.iter().fold(0, |m, (s, _)| m | s.math),
    )]);
    let operations = printed.operations();
    let (fns, entries): (Vec<String>, Vec<String>) = printed
        .done
        .into_iter()
        .map(|(_, text)| text)
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let table = match entries.is_empty() {
        true => unparse(vec![functions_table(spec, &[])]),
        false => join_table(&entries)?,
    };
    let names: Vec<(&str, &OpCount)> = functions
        .into_iter()
        .zip(&operations)
        .map(|(f, ops)| (f.name.as_str(), ops))
        .collect();
    let Frame { head, tail } = frame;
    Ok(assemble(spec, &names, head + &math, &fns, tail + &table))
}

/// A float constant, `f64::INFINITY` and `f64::NEG_INFINITY` included.
fn float_or_inf(v: f64) -> syn::Expr {
    if v == f64::INFINITY {
        path_expr(&["f64", "INFINITY"])
    } else if v == f64::NEG_INFINITY {
        path_expr(&["f64", "NEG_INFINITY"])
    } else {
        float_expr(v)
    }
}

/// The items before the functions: metadata, `Params` and `mod math`.
fn head_items(spec: &ModelSpec) -> Vec<syn::Item> {
    let mut items = Vec::new();
    let usize_const = |doc_line: &str, name: &str, n: usize| {
        syntax::const_item(vec![doc(doc_line)], name, ty("usize"), usize_expr(n))
    };
    items.push(syntax::const_item(
        vec![doc(&format!(" {}", spec.doc))],
        "MODEL_NAME",
        str_ty(),
        str_expr(&spec.name),
    ));
    items.push(usize_const(" Number of states.", "NX", spec.states.len()));
    items.push(usize_const(" Number of inputs.", "NU", spec.inputs.len()));
    items.push(usize_const(" Number of outputs.", "NY", spec.outputs.len()));
    items.push(usize_const(
        " Number of parameters.",
        "NP",
        spec.params.len(),
    ));
    symbol_consts(&mut items, "STATE", "states", &spec.states, "NX");
    symbol_consts(&mut items, "INPUT", "inputs", &spec.inputs, "NU");
    {
        let names: Vec<&str> = spec.outputs.iter().map(|o| o.name.as_str()).collect();
        let units: Vec<&str> = spec.outputs.iter().map(|o| o.unit.as_str()).collect();
        let docs: Vec<&str> = spec.outputs.iter().map(|o| o.doc.as_str()).collect();
        items.push(str_table(
            " Names of the outputs, in order.",
            "OUTPUT_NAMES",
            "NY",
            &names,
        ));
        items.push(str_table(
            " Units of the outputs.",
            "OUTPUT_UNITS",
            "NY",
            &units,
        ));
        items.push(str_table(
            " One line on each output.",
            "OUTPUT_DOCS",
            "NY",
            &docs,
        ));
    }
    symbol_consts(&mut items, "PARAM", "parameters", &spec.params, "NP");
    let nominal = |syms: &[Symbol]| syms.iter().map(|s| float_expr(s.nominal)).collect();
    let range = |syms: &[Symbol], lo: bool| -> Vec<syn::Expr> {
        syms.iter()
            .map(|s| match s.range {
                Some((a, b)) => float_expr(if lo { a } else { b }),
                None => float_or_inf(if lo { f64::NEG_INFINITY } else { f64::INFINITY }),
            })
            .collect()
    };
    items.push(float_table(
        " Nominal state (the model's trim point).",
        "X_NOMINAL",
        "NX",
        nominal(&spec.states),
    ));
    items.push(float_table(
        " Nominal input.",
        "U_NOMINAL",
        "NU",
        nominal(&spec.inputs),
    ));
    items.push(float_table(
        " Lower ends of the state envelope (`-inf` where none is declared).",
        "X_MIN",
        "NX",
        range(&spec.states, true),
    ));
    items.push(float_table(
        " Upper ends of the state envelope.",
        "X_MAX",
        "NX",
        range(&spec.states, false),
    ));
    items.push(float_table(
        " Lower ends of the input range.",
        "U_MIN",
        "NU",
        range(&spec.inputs, true),
    ));
    items.push(float_table(
        " Upper ends of the input range.",
        "U_MAX",
        "NU",
        range(&spec.inputs, false),
    ));
    items.push(syntax::struct_item(
        vec![
            doc(
                " Model parameters; `Default` (and `Params::NOMINAL`) are the nominal values, so a",
            ),
            doc(" perturbed plant is just other `Params`."),
            attr_list("derive", quote!(Clone, Copy, Debug, PartialEq)),
            attr_list("allow", quote!(non_snake_case)),
        ],
        "Params",
        spec.params.iter().map(|s| {
            (
                vec![doc(&format!(" {} (`{}`)", s.doc, s.unit))],
                ident(&s.name),
                ty("f64"),
            )
        }),
    ));
    let nominal_params = syntax::struct_expr(
        path(&["Params"]),
        spec.params
            .iter()
            .map(|s| (ident(&s.name), float_expr(s.nominal))),
    );
    // `pub const fn name(inputs) -> ret { value }` in `impl Params`.
    let const_fn = |attrs: Vec<syn::Attribute>, name: &str, inputs, ret, value| {
        let mut sig = syntax::signature(name, inputs, Some(ret));
        sig.constness = Some(Default::default());
        syn::ImplItem::Fn(syn::ImplItemFn {
            attrs,
            vis: syntax::public(),
            modifiers: Default::default(),
            sig,
            block: syntax::block(vec![syn::Stmt::Expr(value, None)]),
        })
    };
    let values_ty = || array_ty(ty("f64"), path_expr(&["NP"]));
    let from_values = const_fn(
        vec![
            doc(" The parameters from their values in declaration order (that of `PARAM_NAMES`)."),
            attr_list("allow", quote!(unused_variables)),
        ],
        "from_values",
        vec![syntax::arg("v", ref_ty(values_ty(), None, false))],
        ty("Params"),
        syntax::struct_expr(
            path(&["Params"]),
            spec.params
                .iter()
                .enumerate()
                .map(|(i, s)| (ident(&s.name), index_expr("v", i))),
        ),
    );
    let self_ref = syn::FnArg::Receiver(syn::Receiver {
        attrs: Vec::new(),
        mutability: None,
        self_token: Default::default(),
        kind: syn::ReceiverKind::Reference(Default::default(), None, None),
    });
    let values = const_fn(
        vec![doc(
            " The values in declaration order (that of `PARAM_NAMES`).",
        )],
        "values",
        vec![self_ref],
        values_ty(),
        array_expr(spec.params.iter().map(|s| {
            syn::Expr::Field(syn::ExprField {
                attrs: Vec::new(),
                base: Box::new(path_expr(&["self"])),
                dot_token: Default::default(),
                member: syn::Member::Named(ident(&s.name)),
            })
        })),
    );
    items.push(syntax::impl_item(
        Vec::new(),
        None,
        "Params",
        vec![
            syn::ImplItem::Const(syn::ImplItemConst {
                attrs: vec![doc(" The nominal parameters.")],
                vis: syntax::public(),
                modifiers: Default::default(),
                const_token: Default::default(),
                ident: ident("NOMINAL"),
                generics: Default::default(),
                colon_token: Default::default(),
                ty: ty("Params"),
                eq_token: Default::default(),
                expr: nominal_params,
                semi_token: Default::default(),
            }),
            from_values,
            values,
        ],
    ));
    items.push(syntax::impl_item(
        Vec::new(),
        Some("Default"),
        "Params",
        vec![syn::ImplItem::Fn(syn::ImplItemFn {
            attrs: Vec::new(),
            vis: syn::Visibility::Inherited,
            modifiers: Default::default(),
            sig: syntax::signature("default", Vec::new(), Some(ty("Self"))),
            block: syntax::block(vec![syn::Stmt::Expr(path_expr(&["Self", "NOMINAL"]), None)]),
        })],
    ));
    items
}

/// The items after the functions that do not depend on them: `BlockInfo` and
/// `FunctionInfo`.
fn tail_items() -> Vec<syn::Item> {
    let static_ref = |elem: syn::Type| ref_ty(elem, Some("'static"), false);
    let field = |doc_line: &str, name: &str, t: syn::Type| (vec![doc(doc_line)], ident(name), t);
    let derive = || attr_list("derive", quote!(Clone, Copy, Debug));
    let vector = |len: &str| ref_ty(table_ty(ty("f64"), len), None, false);
    vec![
        syntax::struct_item(
            vec![
                doc(" One returned block of a generated function."),
                derive(),
            ],
            "BlockInfo",
            [
                field(
                    " Its name (`f`, `G`, `J`, ...).",
                    "name",
                    static_ref(ty("str")),
                ),
                field(
                    " `[]` scalar, `[n]` vector, `[rows, cols]` matrix (row-major).",
                    "shape",
                    static_ref(slice_ty(ty("usize"))),
                ),
            ],
        ),
        syntax::struct_item(
            vec![
                doc(
                    " A generated function behind a uniform call, for tools that list and evaluate them.",
                ),
                derive(),
            ],
            "FunctionInfo",
            [
                field(" The function's name.", "name", static_ref(ty("str"))),
                field(" Its doc line.", "doc", static_ref(ty("str"))),
                field(" Whether it reads the inputs.", "uses_input", ty("bool")),
                field(
                    " Its returned blocks, in order.",
                    "blocks",
                    static_ref(slice_ty(ty("BlockInfo"))),
                ),
                field(
                    " Number of returned values, all blocks flattened row-major.",
                    "len",
                    ty("usize"),
                ),
                field(" Operations per call.", "operations", ty("usize")),
                field(
                    " Evaluates it and writes the flattened values into `out` (as many as fit).",
                    "eval",
                    syntax::fn_ptr_ty([
                        vector("NX"),
                        vector("NU"),
                        ref_ty(ty("Params"), None, false),
                        ref_ty(slice_ty(ty("f64")), None, true),
                    ]),
                ),
            ],
        ),
    ]
}

/// The `FUNCTIONS` table, from each function and its operation count.
fn functions_table(spec: &ModelSpec, functions: &[(&GeneratedFunction, usize)]) -> syn::Item {
    let p = Printer {
        spec,
        leaves: Default::default(),
        tmps: Default::default(),
        text_lines: true,
    };
    syntax::const_item(
        vec![doc(" Every generated function, in spec order.")],
        "FUNCTIONS",
        array_ty(ty("FunctionInfo"), usize_expr(functions.len())),
        array_expr(functions.iter().map(|&(f, ops)| p.table_entry(f, ops))),
    )
}

/// The `FUNCTIONS` table formatted with `f`'s entry alone, for a table of `n` entries; see
/// [`join_table`].
fn table_entry_text(p: &Printer, f: &GeneratedFunction, operations: usize, n: usize) -> String {
    unparse(vec![syntax::const_item(
        vec![doc(" Every generated function, in spec order.")],
        "FUNCTIONS",
        array_ty(ty("FunctionInfo"), usize_expr(n)),
        array_expr([p.table_entry(f, operations)]),
    )])
}

/// The `FUNCTIONS` table from tables of one entry each (see [`table_entry_text`]): the
/// entries' lines one after another, between the lines around them. An entry spans lines
/// (its closure has a block), so prettyplease puts each entry of the whole table on lines of
/// its own, with the indentation and trailing comma it has alone: the text is the same.
fn join_table(tables: &[String]) -> Result<String, crate::Error> {
    fn split(t: &str) -> Option<(&str, &str)> {
        let open = t.find(" = [\n")? + " = [\n".len();
        let body = t.get(open..)?.strip_suffix("];\n")?;
        Some((&t[..open], body))
    }
    let mut out = String::with_capacity(tables.iter().map(String::len).sum());
    let mut head = None;
    for t in tables {
        let Some((h, body)) = split(t) else {
            return Err(crate::Error::Internal(format!(
                "a table entry printed in an unexpected layout:\n{t}"
            )));
        };
        match head {
            None => {
                out.push_str(h);
                head = Some(h);
            }
            Some(first) if first != h => {
                return Err(crate::Error::Internal(
                    "table entries printed with different heads".into(),
                ));
            }
            Some(_) => {}
        }
        out.push_str(body);
    }
    out.push_str("];\n");
    Ok(out)
}

fn unparse(items: Vec<syn::Item>) -> String {
    prettyplease::unparse(&syn::File {
        shebang: None,
        frontmatter: None,
        attrs: Vec::new(),
        items,
    })
}

/// The whole file from its formatted pieces: the header comment, the head, the functions and
/// the tail.
fn assemble(
    spec: &ModelSpec,
    functions: &[(&str, &OpCount)],
    head: String,
    fns: &[String],
    tail: String,
) -> String {
    let mut out = String::with_capacity(
        head.len() + tail.len() + fns.iter().map(|f| f.len() + 1).sum::<usize>() + 2048,
    );
    out.push_str(&format!(
        "// Generated by dynsurf-codegen from the model `{}`. Do not edit: edit the model.\n",
        spec.name
    ));
    out.push_str("//\n// Operation counts after common-subexpression elimination:\n");
    for (name, ops) in functions {
        out.push_str(&format!(
            "//   {:<24} {:>5}  ({})\n",
            name,
            ops.total(),
            ops
        ));
    }
    out.push('\n');
    // Sections and functions are separated by a blank line, which prettyplease leaves out.
    out.push_str(&head);
    for f in fns {
        out.push('\n');
        out.push_str(f);
    }
    out.push('\n');
    out.push_str(&tail);
    out
}

/// The whole file, formatted, from functions already lowered (on the calling thread).
pub fn emit(spec: &ModelSpec, functions: &[Lowered]) -> Result<String, crate::Error> {
    emit_with(spec, functions, true)
}

/// [`emit`], with statements that fit on a line written as text or not (`text_lines`).
fn emit_with(
    spec: &ModelSpec,
    functions: &[Lowered],
    text_lines: bool,
) -> Result<String, crate::Error> {
    let printer = Printer {
        spec,
        leaves: Default::default(),
        tmps: Default::default(),
        text_lines,
    };
    let printed = Printed {
        done: functions
            .iter()
            .map(|l| print(&printer, l, functions.len()))
            .collect(),
    };
    assemble_file(
        spec,
        functions.iter().map(|l| l.function),
        format_frame(spec),
        printed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Ex;

    fn model(src: &str) -> crate::Generated {
        match crate::generate_str(src, "m.rs") {
            Ok(g) => g,
            Err(e) => panic!("{e}"),
        }
    }

    fn printer(spec: &ModelSpec) -> Printer<'_> {
        Printer {
            spec,
            leaves: Default::default(),
            tmps: Default::default(),
            text_lines: true,
        }
    }

    /// The body of `fn f() { s }` as prettyplease formats the statement built as syntax.
    fn formatted(p: &Printer, s: &Stmt) -> String {
        let item = syntax::fn_item(
            Vec::new(),
            syn::Visibility::Inherited,
            syntax::signature("f", Vec::new(), None),
            vec![p.stmt(s)],
        );
        let text = unparse(vec![item]);
        let body = text
            .strip_prefix("fn f() {\n")
            .and_then(|t| t.strip_suffix("}\n"))
            .unwrap_or_else(|| panic!("unexpected layout:\n{text}"));
        body.lines()
            .map(|l| format!("{}\n", &l[BODY_INDENT..]))
            .collect()
    }

    /// Statements of every length around the margin are written as text exactly when
    /// prettyplease keeps them on one line, and then as prettyplease prints them.
    #[test]
    fn a_statement_is_text_exactly_when_prettyplease_keeps_it_on_one_line() {
        let names = ["a", "bb", "ccc", "dddd", "eeeee", "ffffff", "ggggggg"];
        let params: String = names
            .iter()
            .map(|n| format!("param {n}: \"1\" = 2.0;"))
            .collect();
        let src = format!(
            "model! {{ name = m; state s: \"1\" = 0.0; {params} der s = -s; \
             fn field = vector_field(); }}"
        );
        let g = model(&src);
        let p = printer(&g.model);
        let term = |i: usize| {
            Box::new(Ex::Mul(
                Box::new(Ex::Var(Var::Param(i % names.len()))),
                Box::new(Ex::Var(Var::State(0))),
            ))
        };
        let (mut one_line, mut broken) = (0, 0);
        for n in 1..8 {
            for first in 0..names.len() {
                let mut e = Ex::Neg(term(first));
                for k in 1..n {
                    e = Ex::Sub(Box::new(e), term(first + k));
                }
                let e = Ex::Call(Func::Exp, Box::new(e));
                for s in [Stmt::Let(12345, e.clone()), Stmt::SinCos(7, 8, e)] {
                    let expected = formatted(&p, &s);
                    let mut text = String::new();
                    if p.line(&s, &mut text) {
                        assert_eq!(text, expected);
                        one_line += 1;
                    } else {
                        assert!(expected.lines().count() > 1, "{expected}");
                        broken += 1;
                    }
                }
            }
        }
        // Lengths from about 40 to 140: both sides of the margin are tried.
        assert!(one_line > 20 && broken > 20, "{one_line} {broken}");
    }

    /// Models that use every construct of the lowered programs, lowered.
    fn lowered_models() -> Vec<(crate::Generated, Vec<Program>)> {
        let srcs = [
            include_str!("../../generated/models/winged_cone.rs").to_string(),
            "model! { name = m; state a: \"1\" = 0.5; state b: \"1\" = 0.25;
                input w: \"1\" = 0.0; param k: \"1\" = 2.0;
                der a = if a < b { k * a.sin() * a.cos() } else { -(a * b).exp() } + w;
                der b = (a * a + 1.0).sqrt().ln() / b.tanh() + a.atan2(b) * a.powf(b)
                    - a.min(b).abs() + b.max(0.1) * (a - 1.0).tan() * w;
                fn field = vector_field(); fn jac = jacobian(vector_field, [x, u]);
                fn hess = hessian(der(b), [a, b]); }"
                .to_string(),
        ];
        srcs.iter()
            .map(|src| {
                let g = model(src);
                let programs = g
                    .functions
                    .iter()
                    .map(|f| lower(&g.model.graph, f))
                    .collect();
                (g, programs)
            })
            .collect()
    }

    /// Text lines and syntax give the same file, byte for byte, and it is the file the
    /// generator's threads print.
    #[test]
    fn text_lines_give_the_file_that_syntax_gives() {
        for (g, programs) in lowered_models() {
            let lowered = crate::pair(&g.functions, programs);
            let text = emit_with(&g.model, &lowered, true).map_err(|e| e.to_string());
            let syntax = emit_with(&g.model, &lowered, false).map_err(|e| e.to_string());
            assert_eq!(text, syntax);
            assert_eq!(text.as_deref(), Ok(g.code.as_str()));
        }
    }

    /// The `FUNCTIONS` table joined from one-entry tables is the table formatted whole.
    #[test]
    fn the_table_joined_from_its_entries_is_the_table_formatted_whole() {
        for (g, programs) in lowered_models() {
            let p = printer(&g.model);
            let n = g.functions.len();
            let entries: Vec<String> = g
                .functions
                .iter()
                .zip(&programs)
                .map(|(f, prog)| table_entry_text(&p, f, prog.ops.total(), n))
                .collect();
            let table: Vec<(&GeneratedFunction, usize)> = g
                .functions
                .iter()
                .zip(&programs)
                .map(|(f, prog)| (f, prog.ops.total()))
                .collect();
            let whole = unparse(vec![functions_table(&g.model, &table)]);
            assert_eq!(join_table(&entries).map_err(|e| e.to_string()), Ok(whole));
        }
    }
}
