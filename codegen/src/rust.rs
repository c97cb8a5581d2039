//! The Rust emitter. The emitted file holds, in order:
//! 1. the model's metadata: `MODEL_NAME`, the dimensions `NX`, `NU`, `NY`, `NP`, names,
//!    units and docs of states, inputs, outputs and parameters, nominal values and the
//!    envelope (`X_MIN`, ...);
//! 2. `Params` with its defaults and `values`/`from_values`;
//! 3. one flat function per spec item, whose body is its compiled [`Program`];
//! 4. `mod math` with the float functions those bodies call (`std` or the `libm` crate);
//! 5. `BlockInfo`, `FunctionInfo` and the `FUNCTIONS` table of every function for tools.
//!
//! Items 1, 2, 4 and 5 are the frame (`rust/frame.rs`); the jobs that print the functions
//! on the generator's threads are `rust/jobs.rs`, and the layout machinery that writes the
//! text prettyplease would, mostly without prettyplease, `rust/layout.rs`. The test-only
//! path that builds every statement as syntax ([`emit`]'s twin `emit_as_syntax`) checks
//! that machinery.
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

use crate::compile::{Compiled, compile_function};
use crate::derive::GeneratedFunction;
use crate::expr::{Cmp, Func, Func2, Var};
use crate::infix::{self, Conditional, Spelling};
use crate::math::{self, MathOp};
use crate::model::{ModelSpec, Symbol};
use crate::program::{Ex, OpCount, Program, Stmt};
use crate::sparse::{Sparsity, Triangle};
use proc_macro2::{Literal, Span};
use quote::quote;
use syntax::{
    array_expr, array_ty, attr_list, bool_expr, call_expr, deref_expr, doc, ident, ident_pat,
    let_stmt, method_call, path, path_expr, ref_expr, ref_ty, slice_ty, str_expr, ty, usize_expr,
};

mod frame;
mod jobs;
mod layout;
mod sparse;
mod syntax;

pub(crate) use frame::{Frame, format_frame};
use frame::{functions_table, math_mask, math_module};
use jobs::print;
pub(crate) use jobs::{Printed, lower_and_print};
use layout::{join_table, run_marker, splice_runs, unparse};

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
    /// [`crate::Options::dense_limit`].
    dense_limit: usize,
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
                expr: math_call(math::unary(*f).name, vec![self.code(a).expr]),
                prec: 3,
            },
            Ex::Call2(f, a, b) => Code {
                expr: math_call(
                    math::binary(*f).name,
                    vec![self.code(a).expr, self.code(b).expr],
                ),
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

    fn new(spec: &ModelSpec) -> Printer<'_> {
        Printer {
            spec,
            leaves: Default::default(),
            tmps: Default::default(),
            dense_limit: crate::sparse::SPARSE_ONLY_ENTRIES,
        }
    }

    /// The formatted text of a function.
    fn function(&self, l: &Compiled) -> Result<String, crate::Error> {
        self.function_with(l, |p, s, out| p.line(s, out))
    }

    /// [`Printer::function`] with every statement built as syntax.
    #[cfg(test)]
    fn function_as_syntax(&self, l: &Compiled) -> Result<String, crate::Error> {
        self.function_with(l, |_, _, _| false)
    }

    /// The formatted text of a function, and for a Jacobian or Hessian its pattern and its
    /// sparse companion after it (see `rust/sparse.rs`); `line` writes a statement as a line
    /// of text (see [`Printer::line`]) or says it did not.
    fn function_with(
        &self,
        l: &Compiled,
        line: fn(&Printer, &Stmt, &mut String) -> bool,
    ) -> Result<String, crate::Error> {
        let Some(s) = &l.function.sparsity else {
            return self.body_with(l, line, None);
        };
        let zero_filled = crate::sparse::sparse_only(s, self.dense_limit).then_some(s);
        let dense = self.body_with(l, line, zero_filled)?;
        let (function, program) = crate::sparse::companion(l.function, s, &l.program);
        let sparse = self.body_with(
            &Compiled {
                function: &function,
                program,
            },
            line,
            None,
        )?;
        Ok(format!(
            "{dense}\n{}\n{sparse}",
            self.pattern_items(l.function, s)
        ))
    }

    /// The attributes of a function: its doc, one line a block, the operation count.
    fn function_attrs(&self, l: &Compiled) -> Vec<syn::Attribute> {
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
        attrs
    }

    /// The signature of a function.
    fn function_sig(&self, f: &GeneratedFunction) -> syn::Signature {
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
        syntax::signature(&f.name, self.inputs(f.uses_input), Some(ret))
    }

    /// The value of a function as one array literal a block (a tuple of them for several).
    fn value_literal(&self, l: &Compiled) -> Result<syn::Expr, crate::Error> {
        let mut entries = l.program.outputs.iter().map(|e| self.code(e).expr);
        let mut values = Vec::with_capacity(l.function.blocks.len());
        for b in &l.function.blocks {
            let part: Vec<syn::Expr> = entries.by_ref().take(b.nodes.len()).collect();
            values.push(Self::block_value(&b.shape, part)?);
        }
        Ok(if values.len() == 1 {
            values.remove(0)
        } else {
            syn::Expr::Tuple(syn::ExprTuple {
                attrs: Vec::new(),
                paren_token: Default::default(),
                elems: values.into_iter().collect(),
            })
        })
    }

    /// `let mut m = [[0.0; cols]; rows];` and `m[i][j] = ..;` for each nonzero of `s` (the
    /// mirror of a Hessian's off-diagonal nonzero `m[j][i] = m[i][j];`), built as syntax
    /// (parsing each assignment from tokens doubled the generation time of the chain N = 32).
    fn zero_fill(&self, l: &Compiled, s: &Sparsity) -> Vec<syn::Stmt> {
        let (r, c) = (
            Literal::usize_unsuffixed(s.rows),
            Literal::usize_unsuffixed(s.cols),
        );
        let entry = |i: usize, j: usize| {
            syn::Expr::Index(syn::ExprIndex {
                attrs: Vec::new(),
                expr: Box::new(index_expr("m", i)),
                bracket_token: Default::default(),
                index: Box::new(syntax::lit_expr(syn::Lit::Verbatim(
                    Literal::usize_unsuffixed(j),
                ))),
            })
        };
        let assign = |left: syn::Expr, right: syn::Expr| {
            syn::Stmt::Expr(
                syn::Expr::Assign(syn::ExprAssign {
                    attrs: Vec::new(),
                    left: Box::new(left),
                    eq_token: Default::default(),
                    right: Box::new(right),
                }),
                Some(Default::default()),
            )
        };
        let mut stmts: Vec<syn::Stmt> = vec![syn::parse_quote!(let mut m = [[0.0; #c]; #r];)];
        for k in 0..s.nnz() {
            let (i, j) = (s.row[k], s.col[k]);
            let e = self.code(&l.program.outputs[s.dense_index(k)]).expr;
            stmts.push(assign(entry(i, j), e));
            if s.triangle == Triangle::Upper && i != j {
                stmts.push(assign(entry(j, i), entry(i, j)));
            }
        }
        stmts
    }

    /// The formatted text of one function printed entry by entry.
    ///
    /// With a pattern `zero_filled` (a matrix past [`crate::Options::dense_limit`] entries) the
    /// value is a zeroed array and one assignment a structural nonzero (its mirror a copy of
    /// it), so the text grows with the nonzeros, not the entries.
    fn body_with(
        &self,
        l: &Compiled,
        line: fn(&Printer, &Stmt, &mut String) -> bool,
        zero_filled: Option<&Sparsity>,
    ) -> Result<String, crate::Error> {
        let f = l.function;
        let mut attrs = self.function_attrs(l);
        if zero_filled.is_some() {
            attrs.push(doc(&format!(
                " Past {} entries only the structural nonzeros are assigned (the pattern \
                 `{}_ROWS`, `{}_COLS`); every other entry is 0.",
                self.dense_limit,
                sparse::const_prefix(&f.name),
                sparse::const_prefix(&f.name)
            )));
        }
        attrs.push(attr_list(
            "allow",
            quote!(non_snake_case, unused_variables, clippy::all),
        ));
        attrs.push(syntax::attr_path("inline"));
        let sig = self.function_sig(f);
        let value = match zero_filled {
            Some(_) => path_expr(&["m"]),
            None => self.value_literal(l)?,
        };
        // Statements that fit on a line are written as text in runs, each run standing in
        // the syntax tree as a marker statement until the function is formatted.
        let mut stmts: Vec<syn::Stmt> = Vec::new();
        let mut runs: Vec<String> = Vec::new();
        let mut run = String::new();
        for s in &l.program.stmts {
            if !line(self, s, &mut run) {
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
        if let Some(s) = zero_filled {
            stmts.extend(self.zero_fill(l, s));
        }
        stmts.push(syn::Stmt::Expr(value, None));
        let item = syntax::fn_item(attrs, syntax::public(), sig, stmts);
        splice_runs(&unparse(vec![item]), &runs)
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
        out.push_str(math::unary(f).name);
    }

    fn func2(&self, f: Func2, out: &mut String) {
        out.push_str("math::");
        out.push_str(math::binary(f).name);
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
pub fn emit(spec: &ModelSpec, functions: &[Compiled]) -> Result<String, crate::Error> {
    emit_with(spec, functions, |p, l| p.function(l))
}

/// [`emit`] with every statement built as syntax and formatted by prettyplease, none
/// written as a line of text: what [`emit`]'s text must equal (a test checks it).
#[cfg(test)]
fn emit_as_syntax(spec: &ModelSpec, functions: &[Compiled]) -> Result<String, crate::Error> {
    emit_with(spec, functions, |p, l| p.function_as_syntax(l))
}

/// How a function's text is made.
type FunctionText = fn(&Printer, &Compiled) -> Result<String, crate::Error>;

/// [`emit`], each function printed by `function`.
fn emit_with(
    spec: &ModelSpec,
    functions: &[Compiled],
    function: FunctionText,
) -> Result<String, crate::Error> {
    let printer = Printer::new(spec);
    let printed = Printed {
        done: functions
            .iter()
            .map(|l| print(&printer, l, functions.len(), function))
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
    use frame::table_entry_text;
    use layout::BODY_INDENT;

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
            dense_limit: crate::sparse::SPARSE_ONLY_ENTRIES,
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
                    .map(|f| compile_function(&g.model.graph, f))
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
            let text = emit(&g.model, &lowered).map_err(|e| e.to_string());
            let syntax = emit_as_syntax(&g.model, &lowered).map_err(|e| e.to_string());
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
