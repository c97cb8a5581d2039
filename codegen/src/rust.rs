//! The Rust emitter: one flat function per spec item, a `Params` struct, metadata, and a
//! table of every function for tools; formatted with prettyplease.
//!
//! Conventions of the emitted code:
//! - every function takes `x: &[f64; NX]`, then `u: &[f64; NU]` if it reads the inputs, then
//!   `p: &Params`, and returns fixed-size arrays: `f64` for a scalar, `[f64; n]` for a vector,
//!   `[[f64; cols]; rows]` for a matrix (row-major), a tuple when it has several blocks;
//! - no allocation, no panic, no `unsafe`, no dependency beyond `core` float methods;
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
struct Code {
    tokens: TokenStream,
    prec: u8,
}

impl Code {
    fn at_least(self, prec: u8) -> TokenStream {
        let t = self.tokens;
        if self.prec < prec { quote!((#t)) } else { t }
    }
}

struct Printer<'a> {
    spec: &'a ModelSpec,
}

impl Printer<'_> {
    fn var(&self, v: Var) -> TokenStream {
        match v {
            Var::State(i) => {
                let i = Literal::usize_unsuffixed(i);
                quote!(x[#i])
            }
            Var::Input(i) => {
                let i = Literal::usize_unsuffixed(i);
                quote!(u[#i])
            }
            Var::Param(i) => {
                let f = ident(&self.spec.params[i].name);
                quote!(p.#f)
            }
        }
    }

    fn code(&self, e: &Ex) -> Code {
        let bin = |a: &Ex, b: &Ex, op: TokenStream, prec: u8| {
            let l = self.code(a).at_least(prec);
            let r = self.code(b).at_least(prec + 1);
            Code {
                tokens: quote!(#l #op #r),
                prec,
            }
        };
        match e {
            Ex::Const(v) => Code {
                tokens: float(*v),
                prec: if v.is_sign_negative() { 2 } else { 3 },
            },
            Ex::Var(v) => Code {
                tokens: self.var(*v),
                prec: 3,
            },
            Ex::Tmp(t) => {
                let id = format_ident!("t{}", t);
                Code {
                    tokens: quote!(#id),
                    prec: 3,
                }
            }
            Ex::Add(a, b) => bin(a, b, quote!(+), 0),
            Ex::Sub(a, b) => bin(a, b, quote!(-), 0),
            Ex::Mul(a, b) => bin(a, b, quote!(*), 1),
            Ex::Div(a, b) => bin(a, b, quote!(/), 1),
            Ex::Neg(a) => {
                let inner = self.code(a).at_least(3);
                Code {
                    tokens: quote!(-#inner),
                    prec: 2,
                }
            }
            Ex::Call(f, a) => {
                let recv = self.code(a).at_least(3);
                let m = ident(match f {
                    Func::Sqrt => "sqrt",
                    Func::Exp => "exp",
                    Func::Ln => "ln",
                    Func::Sin => "sin",
                    Func::Cos => "cos",
                    Func::Tan => "tan",
                    Func::Tanh => "tanh",
                    Func::Abs => "abs",
                });
                Code {
                    tokens: quote!(#recv.#m()),
                    prec: 3,
                }
            }
            Ex::Call2(f, a, b) => {
                let recv = self.code(a).at_least(3);
                let arg = self.code(b).tokens;
                let m = ident(match f {
                    Func2::Powf => "powf",
                    Func2::Atan2 => "atan2",
                    Func2::Min => "min",
                    Func2::Max => "max",
                });
                Code {
                    tokens: quote!(#recv.#m(#arg)),
                    prec: 3,
                }
            }
            Ex::Select(c, parts) => {
                let [a, b, t, e] = &**parts;
                let a = self.code(a).at_least(1);
                let b = self.code(b).at_least(1);
                let t = self.code(t).tokens;
                let e = self.code(e).tokens;
                let op = match c {
                    Cmp::Lt => quote!(<),
                    Cmp::Le => quote!(<=),
                    Cmp::Gt => quote!(>),
                    Cmp::Ge => quote!(>=),
                };
                Code {
                    tokens: quote!(if #a #op #b { #t } else { #e }),
                    prec: 0,
                }
            }
        }
    }

    fn stmt(&self, s: &Stmt) -> TokenStream {
        match s {
            Stmt::Let(t, e) => {
                let id = format_ident!("t{}", t);
                let e = self.code(e).tokens;
                quote!(let #id = #e;)
            }
            Stmt::SinCos(ts, tc, e) => {
                let (s, c) = (format_ident!("t{}", ts), format_ident!("t{}", tc));
                let e = self.code(e).at_least(3);
                quote!(let (#s, #c) = #e.sin_cos();)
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

    fn block_value(shape: &[usize], entries: &[TokenStream]) -> TokenStream {
        match shape {
            [] => entries.first().cloned().unwrap_or_else(|| quote!(0.0)),
            [_] => quote!([#(#entries),*]),
            [_, c] => {
                let rows = entries.chunks(*c).map(|row| quote!([#(#row),*]));
                quote!([#(#rows),*])
            }
            _ => quote!(()),
        }
    }

    fn function(&self, l: &Lowered) -> TokenStream {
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
        let stmts = l.program.stmts.iter().map(|s| self.stmt(s));
        let entries: Vec<TokenStream> = l
            .program
            .outputs
            .iter()
            .map(|e| self.code(e).tokens)
            .collect();
        let mut at = 0;
        let mut types = Vec::new();
        let mut values = Vec::new();
        for b in &f.blocks {
            let n = b.nodes.len();
            types.push(Self::block_type(&b.shape));
            values.push(Self::block_value(&b.shape, &entries[at..at + n]));
            at += n;
        }
        let (ret, val) = if types.len() == 1 {
            (types[0].clone(), values[0].clone())
        } else {
            (quote!((#(#types),*)), quote!((#(#values),*)))
        };
        let u_arg = if f.uses_input {
            quote!(u: &[f64; NU],)
        } else {
            quote!()
        };
        quote! {
            #(#docs)*
            #[allow(non_snake_case, unused_variables, clippy::all)]
            #[inline]
            pub fn #name(x: &[f64; NX], #u_arg p: &Params) -> #ret {
                #(#stmts)*
                #val
            }
        }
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
        let mut flat = Vec::new();
        let blocks_info = f
            .blocks
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let bname = &b.name;
                let shape = b.shape.iter().map(|&d| Literal::usize_unsuffixed(d));
                let k_lit = Literal::usize_unsuffixed(k);
                let base = if f.blocks.len() == 1 {
                    quote!(r)
                } else {
                    quote!(r.#k_lit)
                };
                match b.shape.as_slice() {
                    [] => flat.push(base.clone()),
                    [n] => {
                        for i in 0..*n {
                            let i = Literal::usize_unsuffixed(i);
                            flat.push(quote!(#base[#i]));
                        }
                    }
                    [rows, cols] => {
                        for i in 0..*rows {
                            for j in 0..*cols {
                                let (i, j) =
                                    (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                                flat.push(quote!(#base[#i][#j]));
                            }
                        }
                    }
                    _ => {}
                }
                quote!(BlockInfo { name: #bname, shape: &[#(#shape),*] })
            })
            .collect::<Vec<_>>();
        let len = Literal::usize_unsuffixed(flat.len());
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
                    let flat: [f64; #len] = [#(#flat),*];
                    for (o, v) in out.iter_mut().zip(flat) {
                        *o = v;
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

/// The whole file, formatted.
pub fn emit(spec: &ModelSpec, functions: &[Lowered]) -> Result<String, crate::Error> {
    let p = Printer { spec };
    let nx = Literal::usize_unsuffixed(spec.states.len());
    let nu = Literal::usize_unsuffixed(spec.inputs.len());
    let ny = Literal::usize_unsuffixed(spec.outputs.len());
    let np = Literal::usize_unsuffixed(spec.params.len());
    let model_name = &spec.name;
    let model_doc = format!(" {}", spec.doc);
    let fields = spec.params.iter().map(|s| {
        let f = ident(&s.name);
        let d = format!(" {} [{}]", s.doc, s.unit);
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
    let fns = functions.iter().map(|l| p.function(l));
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

        #(#fns)*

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
    let file: syn::File = syn::parse2(tokens)
        .map_err(|e| crate::Error::Internal(format!("emitted tokens do not parse: {e}")))?;
    let body = prettyplease::unparse(&file);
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
