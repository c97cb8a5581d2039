//! The model language's syntax: a `model! { ... }` body parsed with syn into declarations.
//!
//! ```text
//! model! {
//!     //! One line on the model.
//!     name = my_model;
//!     /// Doc line               (every declaration takes one)
//!     state V: "ft/s" = 15060.0 in 7000.0..16000.0;   // nominal value, optional envelope
//!     input delta_e: "rad" = 0.0 in -0.35..0.35;
//!     param m: "slug" = 9375.0;
//!     let qbar = 0.5 * rho * V.powi(2);                // intermediates, in order
//!     der V = (T * alpha.cos() - D) / m;               // one equation per state
//!     output h_dot: "ft/s" = V * gamma.sin();
//!     fn f_g = io_linearization([V, h_dot], [3, 3]);   // the functions to generate
//! }
//! ```

use crate::error::Diag;
use proc_macro2::Span;
use syn::parse::{ParseStream, Parser};
use syn::spanned::Spanned;
use syn::{Attribute, Expr, Ident, LitStr, Token};

mod kw {
    syn::custom_keyword!(name);
    syn::custom_keyword!(state);
    syn::custom_keyword!(input);
    syn::custom_keyword!(param);
    syn::custom_keyword!(der);
    syn::custom_keyword!(output);
}

/// What a declared symbol is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A state.
    State,
    /// An input.
    Input,
    /// A parameter.
    Param,
}

/// A state, input or parameter declaration.
pub struct SymbolDecl {
    pub role: Role,
    pub name: Ident,
    pub unit: LitStr,
    pub nominal: f64,
    pub range: Option<(f64, f64, Span)>,
    pub doc: String,
}

/// One declaration of the model body.
pub enum Decl {
    Name(Ident),
    Symbol(SymbolDecl),
    Let {
        name: Ident,
        expr: Expr,
    },
    Der {
        name: Ident,
        expr: Expr,
    },
    Output {
        name: Ident,
        unit: LitStr,
        expr: Expr,
        doc: String,
    },
    Function {
        name: Ident,
        call: Expr,
        doc: String,
    },
}

/// The parsed body of a `model!` invocation.
pub struct ModelAst {
    pub doc: String,
    pub decls: Vec<Decl>,
    /// The span of the whole `model!` invocation, for errors about what is missing.
    pub span: Span,
}

/// The deepest bracket nesting accepted in a model file.
pub const MAX_NESTING: usize = 256;

/// Rejects bracket nesting deeper than [`MAX_NESTING`] before syn sees the text, so that
/// hostile input cannot exhaust the parser's stack. Strings and comments are skipped.
pub fn check_nesting(src: &str) -> Result<(), Diag> {
    let mut depth = 0usize;
    let (mut line, mut col) = (1usize, 1usize);
    let mut chars = src.chars().peekable();
    while let Some(c) = chars.next() {
        let (l, k) = (line, col);
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
        match c {
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Diag::new(
                        l,
                        k,
                        format!("brackets nested deeper than {MAX_NESTING} levels"),
                    ));
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            '"' => {
                let mut escaped = false;
                for s in chars.by_ref() {
                    if s == '\n' {
                        line += 1;
                        col = 1;
                    } else {
                        col += 1;
                    }
                    if escaped {
                        escaped = false;
                    } else if s == '\\' {
                        escaped = true;
                    } else if s == '"' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                for s in chars.by_ref() {
                    if s == '\n' {
                        line += 1;
                        col = 1;
                        break;
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Parses a model file: exactly one `model! { ... }` item.
pub fn parse_file(src: &str) -> Result<ModelAst, Diag> {
    check_nesting(src)?;
    let file = syn::parse_file(src).map_err(Diag::from_syn)?;
    let mut found = None;
    for item in file.items {
        match item {
            syn::Item::Macro(m) if m.mac.path.is_ident("model") => {
                if found.is_some() {
                    return Err(Diag::at(
                        m.span(),
                        "a model file holds one `model!` invocation",
                    ));
                }
                found = Some(m);
            }
            other => {
                return Err(Diag::at(
                    other.span(),
                    "a model file holds only a `model! { ... }` invocation",
                ));
            }
        }
    }
    let Some(m) = found else {
        return Err(Diag::new(
            1,
            1,
            "no `model! { ... }` invocation in this file",
        ));
    };
    let span = m.mac.path.span();
    let body = |input: ParseStream| parse_body(input, span);
    body.parse2(m.mac.tokens).map_err(Diag::from_syn)
}

fn parse_body(input: ParseStream, span: Span) -> syn::Result<ModelAst> {
    let doc = doc_text(&input.call(Attribute::parse_inner)?)?;
    let mut decls = Vec::new();
    while !input.is_empty() {
        let doc = doc_text(&input.call(Attribute::parse_outer)?)?;
        decls.push(parse_decl(input, doc)?);
    }
    Ok(ModelAst { doc, decls, span })
}

fn doc_text(attrs: &[Attribute]) -> syn::Result<String> {
    let mut lines = Vec::new();
    for attr in attrs {
        if !attr.path().is_ident("doc") {
            return Err(syn::Error::new(
                attr.span(),
                "only doc comments (`///`) may annotate a declaration",
            ));
        }
        if let syn::Meta::NameValue(nv) = &attr.meta
            && let Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
        {
            lines.push(s.value().trim().to_string());
        }
    }
    Ok(lines.join(" ").trim().to_string())
}

fn parse_decl(input: ParseStream, doc: String) -> syn::Result<Decl> {
    let look = input.lookahead1();
    let decl = if look.peek(kw::name) {
        input.parse::<kw::name>()?;
        input.parse::<Token![=]>()?;
        Decl::Name(input.parse()?)
    } else if look.peek(kw::state) || look.peek(kw::input) || look.peek(kw::param) {
        let role = if input.peek(kw::state) {
            input.parse::<kw::state>()?;
            Role::State
        } else if input.peek(kw::input) {
            input.parse::<kw::input>()?;
            Role::Input
        } else {
            input.parse::<kw::param>()?;
            Role::Param
        };
        let name: Ident = input.parse()?;
        input.parse::<Token![:]>()?;
        let unit: LitStr = input.parse()?;
        input.parse::<Token![=]>()?;
        let nominal = parse_number(input)?;
        let range = if input.peek(Token![in]) {
            let tok = input.parse::<Token![in]>()?;
            let lo = parse_number(input)?;
            input.parse::<Token![..]>()?;
            let hi = parse_number(input)?;
            if lo >= hi || lo.is_nan() || hi.is_nan() {
                return Err(syn::Error::new(
                    tok.span,
                    format!("the range of `{name}` must have lo < hi, got {lo}..{hi}"),
                ));
            }
            Some((lo, hi, tok.span))
        } else {
            None
        };
        Decl::Symbol(SymbolDecl {
            role,
            name,
            unit,
            nominal,
            range,
            doc,
        })
    } else if look.peek(Token![let]) {
        input.parse::<Token![let]>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Let {
            name,
            expr: input.parse()?,
        }
    } else if look.peek(kw::der) {
        input.parse::<kw::der>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Der {
            name,
            expr: input.parse()?,
        }
    } else if look.peek(kw::output) {
        input.parse::<kw::output>()?;
        let name = input.parse()?;
        input.parse::<Token![:]>()?;
        let unit = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Output {
            name,
            unit,
            expr: input.parse()?,
            doc,
        }
    } else if look.peek(Token![fn]) {
        input.parse::<Token![fn]>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Function {
            name,
            call: input.parse()?,
            doc,
        }
    } else {
        return Err(look.error());
    };
    input.parse::<Token![;]>()?;
    Ok(decl)
}

fn parse_number(input: ParseStream) -> syn::Result<f64> {
    let negative = input.peek(Token![-]);
    if negative {
        input.parse::<Token![-]>()?;
    }
    let lit: syn::Lit = input.parse()?;
    let v = literal_value(&lit)?;
    Ok(if negative { -v } else { v })
}

/// The value of an integer or float literal.
pub fn literal_value(lit: &syn::Lit) -> syn::Result<f64> {
    let v = match lit {
        syn::Lit::Float(f) => f.base10_parse::<f64>()?,
        syn::Lit::Int(i) => i.base10_parse::<f64>()?,
        other => return Err(syn::Error::new(other.span(), "expected a number")),
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(syn::Error::new(lit.span(), "number out of range of f64"))
    }
}
