//! The Rust emitter: one flat function per spec item, a `Params` struct, metadata, and a
//! table of every function for tools; formatted with prettyplease.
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
use crate::expr::{Cmp, Func, Func2, Var};
use crate::model::{ModelSpec, Symbol};
use crate::program::{Ex, OpCount, Program, Stmt};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

/// A function ready to print: its derivation and its program.
pub struct Lowered<'a> {
    /// What it computes.
    pub function: &'a GeneratedFunction,
    /// How.
    pub program: Program,
}

fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// A non-negative finite value as the shortest literal that reads back to the same `f64`:
/// Rust's `{:?}`, with an exponent only where `{:?}` uses one.
fn float_literal(v: f64) -> syn::Lit {
    let repr = format!("{v:?}");
    if repr.contains('e') {
        syn::Lit::Float(syn::LitFloat::new(&repr, Span::call_site()))
    } else {
        syn::Lit::new(Literal::f64_unsuffixed(v))
    }
}

fn float(v: f64) -> TokenStream {
    let repr = format!("{v:?}");
    let lit: Literal = repr
        .trim_start_matches('-')
        .parse()
        .unwrap_or_else(|_| Literal::f64_unsuffixed(v.abs()));
    if v.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

fn float_or_inf(v: f64) -> TokenStream {
    if v == f64::INFINITY {
        quote!(f64::INFINITY)
    } else if v == f64::NEG_INFINITY {
        quote!(f64::NEG_INFINITY)
    } else {
        float(v)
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

fn path_expr(name: &str) -> syn::Expr {
    syn::Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: ident(name).into(),
    })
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
        expr: Box::new(path_expr(base)),
        bracket_token: Default::default(),
        index: Box::new(syn::Expr::Lit(syn::ExprLit {
            attrs: Vec::new(),
            lit: syn::Lit::new(Literal::usize_unsuffixed(i)),
        })),
    })
}

/// `math::name(args)`: every float function goes through the emitted `mod math`.
fn math_call(name: &str, args: Vec<syn::Expr>) -> syn::Expr {
    let mut path: syn::Path = ident("math").into();
    path.segments.push(ident(name).into());
    syn::Expr::Call(syn::ExprCall {
        attrs: Vec::new(),
        func: Box::new(syn::Expr::Path(syn::ExprPath {
            attrs: Vec::new(),
            qself: None,
            path,
        })),
        paren_token: Default::default(),
        args: args.into_iter().collect(),
    })
}

/// The name of a one-argument function in the emitted `mod math` (Rust's method names).
fn func_name(f: Func) -> &'static str {
    match f {
        Func::Sqrt => "sqrt",
        Func::Exp => "exp",
        Func::Ln => "ln",
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Tanh => "tanh",
        Func::Abs => "abs",
    }
}

/// The name of a two-argument function in the emitted `mod math`.
fn func2_name(f: Func2) -> &'static str {
    match f {
        Func2::Powf => "powf",
        Func2::Atan2 => "atan2",
        Func2::Min => "min",
        Func2::Max => "max",
    }
}

/// The functions of `mod math`: (name, arity, the `libm` function).
const MATH: [(&str, usize, &str); 13] = [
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
];

/// The names of `mod math` the programs call.
fn math_used(functions: &[Lowered]) -> Vec<&'static str> {
    fn walk(e: &Ex, used: &mut Vec<&'static str>) {
        let mut add = |n: &'static str| {
            if !used.contains(&n) {
                used.push(n);
            }
        };
        match e {
            Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
            Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) => {
                walk(a, used);
                walk(b, used);
            }
            Ex::Neg(a) => walk(a, used),
            Ex::Call(f, a) => {
                add(func_name(*f));
                walk(a, used);
            }
            Ex::Call2(f, a, b) => {
                add(func2_name(*f));
                walk(a, used);
                walk(b, used);
            }
            Ex::Select(_, parts) => parts.iter().for_each(|p| walk(p, used)),
        }
    }
    let mut used = Vec::new();
    for l in functions {
        for s in &l.program.stmts {
            match s {
                Stmt::Let(_, e) => walk(e, &mut used),
                Stmt::SinCos(_, _, e) => {
                    if !used.contains(&"sin_cos") {
                        used.push("sin_cos");
                    }
                    walk(e, &mut used);
                }
            }
        }
        l.program.outputs.iter().for_each(|e| walk(e, &mut used));
    }
    used
}

/// `mod math`: the float functions the programs call, through `f64` methods (`std`) or, when
/// the crate that includes the code has the feature `libm`, through the `libm` crate
/// (`no_std`). Always inlined, so the indirection costs nothing.
fn math_module(functions: &[Lowered]) -> TokenStream {
    let used = math_used(functions);
    let items = MATH
        .iter()
        .filter(|m| used.contains(&m.0))
        .map(|&(name, arity, libm)| {
            let f = ident(name);
            let l = ident(libm);
            let (args, ret, via_libm, via_std) = match (name, arity) {
                ("sin_cos", _) => (
                    quote!(x: f64),
                    quote!((f64, f64)),
                    quote!(libm::#l(x)),
                    quote!(x.#f()),
                ),
                (_, 1) => (
                    quote!(x: f64),
                    quote!(f64),
                    quote!(libm::#l(x)),
                    quote!(x.#f()),
                ),
                _ => (
                    quote!(x: f64, y: f64),
                    quote!(f64),
                    quote!(libm::#l(x, y)),
                    quote!(x.#f(y)),
                ),
            };
            quote! {
                #[cfg(feature = "libm")]
                #[inline(always)]
                pub fn #f(#args) -> #ret {
                    #via_libm
                }
                #[cfg(not(feature = "libm"))]
                #[inline(always)]
                pub fn #f(#args) -> #ret {
                    #via_std
                }
            }
        });
    quote! {
        /// The float functions of the generated code: `f64` methods (`std`), or the `libm`
        /// crate when the including crate enables its feature `libm` (for `no_std`).
        #[allow(unexpected_cfgs)]
        mod math {
            #(#items)*
        }
    }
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

fn let_stmt(pat: syn::Pat, init: syn::Expr) -> syn::Stmt {
    syn::Stmt::Local(syn::Local {
        attrs: Vec::new(),
        let_token: Default::default(),
        modifiers: syn::LocalModifiers::default(),
        pat,
        init: Some(syn::LocalInit {
            eq_token: Default::default(),
            expr: Box::new(init),
            diverge: None,
        }),
        semi_token: Default::default(),
    })
}

fn ident_pat(name: &str) -> syn::Pat {
    syn::Pat::Ident(syn::PatIdent {
        attrs: Vec::new(),
        by_ref: None,
        mutability: None,
        ident: ident(name),
        subpat: None,
    })
}

struct Printer<'a> {
    spec: &'a ModelSpec,
    /// Built syntax of each constant and leaf, cloned where used: building a literal
    /// re-reads its text, which dominates emission otherwise.
    leaves: std::cell::RefCell<rustc_hash::FxHashMap<LeafKey, syn::Expr>>,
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

    fn var(&self, v: Var) -> syn::Expr {
        match v {
            Var::State(i) => index_expr("x", i),
            Var::Input(i) => index_expr("u", i),
            Var::Param(i) => syn::Expr::Field(syn::ExprField {
                attrs: Vec::new(),
                base: Box::new(path_expr("p")),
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
                expr: path_expr(&tmp_name(*t)),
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

    fn stmt(&self, s: &Stmt) -> syn::Stmt {
        match s {
            Stmt::Let(t, e) => let_stmt(ident_pat(&tmp_name(*t)), self.code(e).expr),
            Stmt::SinCos(ts, tc, e) => {
                let pat = syn::Pat::Tuple(syn::PatTuple {
                    attrs: Vec::new(),
                    paren_token: Default::default(),
                    elems: [ident_pat(&tmp_name(*ts)), ident_pat(&tmp_name(*tc))]
                        .into_iter()
                        .collect(),
                });
                let_stmt(pat, math_call("sin_cos", vec![self.code(e).expr]))
            }
        }
    }

    fn block_type(shape: &[usize]) -> TokenStream {
        match shape {
            [] => quote!(f64),
            [n] => {
                let n = Literal::usize_unsuffixed(*n);
                quote!([f64; #n])
            }
            [r, c] => {
                let (r, c) = (Literal::usize_unsuffixed(*r), Literal::usize_unsuffixed(*c));
                quote!([[f64; #c]; #r])
            }
            _ => quote!(()),
        }
    }

    fn block_value(shape: &[usize], entries: &[syn::Expr]) -> syn::Expr {
        let array = |elems: Vec<syn::Expr>| {
            syn::Expr::Array(syn::ExprArray {
                attrs: Vec::new(),
                bracket_token: Default::default(),
                elems: elems.into_iter().collect(),
            })
        };
        match shape {
            [_, c] => array(entries.chunks(*c).map(|row| array(row.to_vec())).collect()),
            [_] => array(entries.to_vec()),
            _ => entries.first().cloned().unwrap_or_else(|| float_expr(0.0)),
        }
    }

    fn function(&self, l: &Lowered) -> Result<syn::Item, crate::Error> {
        let f = l.function;
        let name = ident(&f.name);
        let mut docs: Vec<String> = f.doc.clone();
        docs.push(String::new());
        for b in &f.blocks {
            docs.push(format!("- `{}`: {}.", b.name, b.layout));
        }
        docs.push(String::new());
        docs.push(format!(
            "{} operations ({}).",
            l.program.ops.total(),
            ops_detail(&l.program.ops)
        ));
        let docs = docs.iter().map(|d| {
            let d = format!(" {d}");
            quote!(#[doc = #d])
        });
        let mut types = Vec::new();
        for b in &f.blocks {
            types.push(Self::block_type(&b.shape));
        }
        let ret = if types.len() == 1 {
            types[0].clone()
        } else {
            quote!((#(#types),*))
        };
        let u_arg = if f.uses_input {
            quote!(u: &[f64; NU],)
        } else {
            quote!()
        };
        let signature = quote! {
            #(#docs)*
            #[allow(non_snake_case, unused_variables, clippy::all)]
            #[inline]
            pub fn #name(x: &[f64; NX], #u_arg p: &Params) -> #ret {}
        };
        let mut item: syn::ItemFn = syn::parse2(signature).map_err(|e| {
            crate::Error::Internal(format!("emitted signature does not parse: {e}"))
        })?;
        let entries: Vec<syn::Expr> = l
            .program
            .outputs
            .iter()
            .map(|e| self.code(e).expr)
            .collect();
        let mut at = 0;
        let mut values = Vec::new();
        for b in &f.blocks {
            let n = b.nodes.len();
            values.push(Self::block_value(&b.shape, &entries[at..at + n]));
            at += n;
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
        let mut stmts: Vec<syn::Stmt> = l.program.stmts.iter().map(|s| self.stmt(s)).collect();
        stmts.push(syn::Stmt::Expr(value, None));
        item.block.stmts = stmts;
        Ok(syn::Item::Fn(item))
    }

    /// The `FUNCTIONS` table entry: a uniform, flattened call for tools.
    fn table_entry(&self, l: &Lowered) -> TokenStream {
        let f = l.function;
        let name = ident(&f.name);
        let name_str = &f.name;
        let doc = f.doc.first().cloned().unwrap_or_default();
        let call = if f.uses_input {
            quote!(#name(x, u, p))
        } else {
            quote!(#name(x, p))
        };
        let blocks_info: Vec<TokenStream> = f
            .blocks
            .iter()
            .map(|b| {
                let bname = &b.name;
                let shape = b.shape.iter().map(|&d| Literal::usize_unsuffixed(d));
                quote!(BlockInfo { name: #bname, shape: &[#(#shape),*] })
            })
            .collect();
        // The returned blocks, flattened row-major, as one iterator over `&f64`.
        let parts = f.blocks.iter().enumerate().map(|(k, b)| {
            let k_lit = Literal::usize_unsuffixed(k);
            let base = if f.blocks.len() == 1 {
                quote!(r)
            } else {
                quote!(r.#k_lit)
            };
            match b.shape.len() {
                0 => quote!(core::iter::once(&#base)),
                1 => quote!(#base.iter()),
                _ => quote!(#base.as_flattened().iter()),
            }
        });
        let mut values = quote!(core::iter::empty::<&f64>());
        for part in parts {
            values = quote!(#values.chain(#part));
        }
        let len = Literal::usize_unsuffixed(f.blocks.iter().map(|b| b.nodes.len()).sum());
        let ops = Literal::usize_unsuffixed(l.program.ops.total());
        let uses_input = f.uses_input;
        quote! {
            FunctionInfo {
                name: #name_str,
                doc: #doc,
                uses_input: #uses_input,
                blocks: &[#(#blocks_info),*],
                len: #len,
                operations: #ops,
                eval: |x, u, p, out| {
                    let _ = u;
                    let r = #call;
                    for (o, v) in out.iter_mut().zip(#values) {
                        *o = *v;
                    }
                },
            }
        }
    }
}

fn ops_detail(ops: &OpCount) -> String {
    format!(
        "{} add/sub, {} mul, {} div, {} neg, {} calls, {} comparisons",
        ops.add, ops.mul, ops.div, ops.neg, ops.call, ops.cmp
    )
}

fn symbol_consts(prefix: &str, what: &str, syms: &[Symbol], len: &Ident) -> TokenStream {
    let names = syms.iter().map(|s| s.name.as_str());
    let units = syms.iter().map(|s| s.unit.as_str());
    let docs = syms.iter().map(|s| s.doc.as_str());
    let n_names = format_ident!("{}_NAMES", prefix);
    let n_units = format_ident!("{}_UNITS", prefix);
    let n_docs = format_ident!("{}_DOCS", prefix);
    let d1 = format!(" Names of the {what}, in order.");
    let d2 = format!(" Units of the {what}.");
    let d3 = format!(" One line on each of the {what}.");
    quote! {
        #[doc = #d1]
        pub const #n_names: [&str; #len] = [#(#names),*];
        #[doc = #d2]
        pub const #n_units: [&str; #len] = [#(#units),*];
        #[doc = #d3]
        pub const #n_docs: [&str; #len] = [#(#docs),*];
    }
}

/// Items the emitter defines itself; a spec function may not take these names.
pub const RESERVED_ITEMS: [&str; 4] = ["Params", "FunctionInfo", "BlockInfo", "FUNCTIONS"];

/// Each function formatted on its own, in order. The functions are the bulk of the file, so
/// they are built and formatted on up to as many threads as the machine has cores; the text
/// is the same as formatting the whole file at once (items are printed one after another),
/// and the order is fixed, so the output does not depend on scheduling.
fn format_functions(spec: &ModelSpec, functions: &[Lowered]) -> Result<Vec<String>, crate::Error> {
    let format_one = |printer: &Printer, l: &Lowered| -> Result<String, crate::Error> {
        let item = printer.function(l)?;
        Ok(prettyplease::unparse(&syn::File {
            shebang: None,
            frontmatter: None,
            attrs: Vec::new(),
            items: vec![item],
        }))
    };
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(4)
        .min(functions.len().max(1));
    // Largest first onto the least loaded worker.
    let mut order: Vec<usize> = (0..functions.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(functions[i].program.ops.total()));
    let mut groups: Vec<(usize, Vec<usize>)> = vec![(0, Vec::new()); workers];
    for i in order {
        let lightest = groups
            .iter_mut()
            .min_by_key(|(load, _)| *load)
            .expect("at least one worker");
        lightest.0 += functions[i].program.ops.total() + 1;
        lightest.1.push(i);
    }
    let mut texts: Vec<Option<Result<String, crate::Error>>> =
        (0..functions.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = groups
            .iter()
            .map(|(_, group)| {
                scope.spawn(move || {
                    let printer = Printer {
                        spec,
                        leaves: Default::default(),
                    };
                    group
                        .iter()
                        .map(|&i| (i, format_one(&printer, &functions[i])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            // A worker that panicked leaves its entries empty: reported below.
            if let Ok(done) = h.join() {
                for (i, text) in done {
                    texts[i] = Some(text);
                }
            }
        }
    });
    texts
        .into_iter()
        .map(|t| {
            t.unwrap_or_else(|| Err(crate::Error::Internal("an emitter thread panicked".into())))
        })
        .collect()
}

/// The whole file, formatted.
pub fn emit(spec: &ModelSpec, functions: &[Lowered]) -> Result<String, crate::Error> {
    let p = Printer {
        spec,
        leaves: Default::default(),
    };
    let nx = Literal::usize_unsuffixed(spec.states.len());
    let nu = Literal::usize_unsuffixed(spec.inputs.len());
    let ny = Literal::usize_unsuffixed(spec.outputs.len());
    let np = Literal::usize_unsuffixed(spec.params.len());
    let model_name = &spec.name;
    let model_doc = format!(" {}", spec.doc);
    let fields = spec.params.iter().map(|s| {
        let f = ident(&s.name);
        let d = format!(" {} (`{}`)", s.doc, s.unit);
        quote!(#[doc = #d] pub #f: f64)
    });
    let nominal = spec.params.iter().map(|s| {
        let f = ident(&s.name);
        let v = float(s.nominal);
        quote!(#f: #v)
    });
    let range = |syms: &[Symbol], lo: bool| -> Vec<TokenStream> {
        syms.iter()
            .map(|s| match s.range {
                Some((a, b)) => float(if lo { a } else { b }),
                None => float_or_inf(if lo { f64::NEG_INFINITY } else { f64::INFINITY }),
            })
            .collect()
    };
    let x_nom = spec.states.iter().map(|s| float(s.nominal));
    let u_nom = spec.inputs.iter().map(|s| float(s.nominal));
    let (x_min, x_max) = (range(&spec.states, true), range(&spec.states, false));
    let (u_min, u_max) = (range(&spec.inputs, true), range(&spec.inputs, false));
    let nx_id = ident("NX");
    let nu_id = ident("NU");
    let np_id = ident("NP");
    let states = symbol_consts("STATE", "states", &spec.states, &nx_id);
    let inputs = symbol_consts("INPUT", "inputs", &spec.inputs, &nu_id);
    let params = symbol_consts("PARAM", "parameters", &spec.params, &np_id);
    let outputs = {
        let names = spec.outputs.iter().map(|o| o.name.as_str());
        let units = spec.outputs.iter().map(|o| o.unit.as_str());
        let docs = spec.outputs.iter().map(|o| o.doc.as_str());
        quote! {
            /// Names of the outputs, in order.
            pub const OUTPUT_NAMES: [&str; NY] = [#(#names),*];
            /// Units of the outputs.
            pub const OUTPUT_UNITS: [&str; NY] = [#(#units),*];
            /// One line on each output.
            pub const OUTPUT_DOCS: [&str; NY] = [#(#docs),*];
        }
    };
    let fns = format_functions(spec, functions)?;
    let table = functions.iter().map(|l| p.table_entry(l));
    let nf = Literal::usize_unsuffixed(functions.len());
    let tokens = quote! {
        #[doc = #model_doc]
        pub const MODEL_NAME: &str = #model_name;
        /// Number of states.
        pub const NX: usize = #nx;
        /// Number of inputs.
        pub const NU: usize = #nu;
        /// Number of outputs.
        pub const NY: usize = #ny;
        /// Number of parameters.
        pub const NP: usize = #np;
        #states
        #inputs
        #outputs
        #params
        /// Nominal state (the model's trim point).
        pub const X_NOMINAL: [f64; NX] = [#(#x_nom),*];
        /// Nominal input.
        pub const U_NOMINAL: [f64; NU] = [#(#u_nom),*];
        /// Lower ends of the state envelope (`-inf` where none is declared).
        pub const X_MIN: [f64; NX] = [#(#x_min),*];
        /// Upper ends of the state envelope.
        pub const X_MAX: [f64; NX] = [#(#x_max),*];
        /// Lower ends of the input range.
        pub const U_MIN: [f64; NU] = [#(#u_min),*];
        /// Upper ends of the input range.
        pub const U_MAX: [f64; NU] = [#(#u_max),*];

        /// Model parameters; `Default` (and `Params::NOMINAL`) are the nominal values, so a
        /// perturbed plant is just other `Params`.
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case)]
        pub struct Params {
            #(#fields),*
        }

        impl Params {
            /// The nominal parameters.
            pub const NOMINAL: Params = Params { #(#nominal),* };
        }

        impl Default for Params {
            fn default() -> Self {
                Self::NOMINAL
            }
        }
    };
    let tail = quote! {
        /// One returned block of a generated function.
        #[derive(Clone, Copy, Debug)]
        pub struct BlockInfo {
            /// Its name (`f`, `G`, `J`, ...).
            pub name: &'static str,
            /// `[]` scalar, `[n]` vector, `[rows, cols]` matrix (row-major).
            pub shape: &'static [usize],
        }

        /// A generated function behind a uniform call, for tools that list and evaluate them.
        #[derive(Clone, Copy, Debug)]
        pub struct FunctionInfo {
            /// The function's name.
            pub name: &'static str,
            /// Its doc line.
            pub doc: &'static str,
            /// Whether it reads the inputs.
            pub uses_input: bool,
            /// Its returned blocks, in order.
            pub blocks: &'static [BlockInfo],
            /// Number of returned values, all blocks flattened row-major.
            pub len: usize,
            /// Operations per call.
            pub operations: usize,
            /// Evaluates it and writes the flattened values into `out` (as many as fit).
            pub eval: fn(&[f64; NX], &[f64; NU], &Params, &mut [f64]),
        }

        /// Every generated function, in spec order.
        pub const FUNCTIONS: [FunctionInfo; #nf] = [#(#table),*];
    };
    let parse = |t: TokenStream| {
        syn::parse2::<syn::File>(t)
            .map_err(|e| crate::Error::Internal(format!("emitted tokens do not parse: {e}")))
    };
    let mut file = parse(tokens)?;
    file.items.extend(parse(math_module(functions))?.items);
    // Sections and functions are separated by a blank line, which prettyplease leaves out.
    let mut body = prettyplease::unparse(&file);
    for f in fns {
        body.push('\n');
        body.push_str(&f);
    }
    body.push('\n');
    body.push_str(&prettyplease::unparse(&parse(tail)?));
    let mut header = String::new();
    header.push_str(&format!(
        "// Generated by dynsurf-codegen from the model `{}`. Do not edit: edit the model.\n",
        spec.name
    ));
    header.push_str("//\n// Operation counts after common-subexpression elimination:\n");
    for l in functions {
        header.push_str(&format!(
            "//   {:<24} {:>5}  ({})\n",
            l.function.name,
            l.program.ops.total(),
            ops_detail(&l.program.ops)
        ));
    }
    header.push('\n');
    Ok(header + &body)
}
