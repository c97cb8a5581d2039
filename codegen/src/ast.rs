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
//!     param qbar_ref: "psf" = 0.5 * rho0 * V0 * V0;    // derived from other parameters
//!     const g0 = 32.174;                               // a constant expression
//!     table cl = spline([0.0, 0.1], [0.0, 0.6], natural, clamp); // or spline2, csv("..")
//!     fn sq(t) = t * t;                                // a helper, expanded at each call
//!     let qbar = 0.5 * rho * V.powi(2);                // intermediates, in order
//!     let [a, b] = solve([[m, 0.0], [0.0, m]], [T, L]); // a 2x2 or 3x3 system
//!     der V = (T * alpha.cos() - D) / m;               // one equation per state
//!     output h_dot: "ft/s" = V * gamma.sin();
//!     fn f_g = io_linearization([V, h_dot], [3, 3]);   // the functions to generate
//!     control disturbance = delta_e;                   // control facts (crate::control)
//! }
//! ```

use crate::error::Diag;
use proc_macro2::Span;
use syn::parse::{Parse, ParseStream, Parser};
use syn::spanned::Spanned;
use syn::{Attribute, Expr, Ident, LitStr, Token};

mod kw {
    syn::custom_keyword!(name);
    syn::custom_keyword!(state);
    syn::custom_keyword!(input);
    syn::custom_keyword!(param);
    syn::custom_keyword!(der);
    syn::custom_keyword!(output);
    syn::custom_keyword!(table);
    syn::custom_keyword!(control);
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
    /// A constant expression (a number, usually).
    pub nominal: Expr,
    /// `in lo..hi` or `lo..=hi`, constant expressions, and where `in` is.
    pub range: Option<(Expr, Expr, Span)>,
    pub doc: String,
}

/// One declaration of the model body.
pub enum Decl {
    Name(Ident),
    Symbol(Box<SymbolDecl>),
    Let {
        name: Ident,
        expr: Expr,
    },
    /// `let [a, b] = solve(M, b);`: intermediates from a small linear system.
    LetMany {
        names: Vec<Ident>,
        expr: Expr,
    },
    /// `const g0 = 9.80665;`: a constant expression.
    Const {
        name: Ident,
        expr: Expr,
    },
    /// `param qbar_ref: "Pa" = 0.5 * rho0 * V0 * V0;`: a parameter defined from others.
    Derived {
        name: Ident,
        expr: Expr,
    },
    /// `table cl = spline([..], [..], natural, clamp);`: a table, called like a function.
    Table {
        name: Ident,
        expr: Expr,
    },
    /// `fn sq(t) = t * t;`: a helper function, expanded where it is called.
    Helper {
        name: Ident,
        params: Vec<Ident>,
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
    /// `control trim_unknowns = [tau1, tau2];`: a control fact ([`crate::control`]).
    Control {
        key: Ident,
        value: Expr,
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

/// The most unfinished constructs accepted at one point of a declaration (see
/// [`check_nesting`]); the same bound as the lowering's expression depth.
pub const MAX_PENDING: usize = 4096;

/// What a pending `<` counts towards [`MAX_PENDING`]: syn's type parser takes about eight
/// times the stack of a unary minus per level.
const ANGLE_WEIGHT: usize = 8;

/// Words that never end an operand, so that an operator after them is a prefix one.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "become", "box", "break", "const", "continue", "crate", "do", "dyn",
    "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl", "in", "let",
    "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// The tokens of a model file as syn reads them: a leading byte order mark and a shebang line
/// are dropped (the shebang's newline is kept, so lines keep their numbers).
fn lex(src: &str) -> Result<proc_macro2::TokenStream, Diag> {
    let mut content = src.strip_prefix('\u{feff}').unwrap_or(src);
    if let Some(rest) = content.strip_prefix("#!")
        && !rest.trim_start().starts_with('[')
    {
        content = content.find('\n').map_or("", |i| &content[i..]);
    }
    content
        .parse()
        .map_err(|e: proc_macro2::LexError| Diag::from_syn(syn::Error::from(e)))
}

/// The state of one bracket level while [`check_nesting`] walks the tokens.
struct Level {
    tokens: proc_macro2::token_stream::IntoIter,
    /// What the enclosing levels have pending, plus one for each bracket.
    base: usize,
    /// Prefix operators, keywords and `=` since the last `;` of this level.
    run: usize,
    /// `<` not yet closed by a `>`.
    angles: usize,
    /// The previous token ends an operand (a name, a literal, a bracket, `?`), so an operator
    /// after it is binary.
    after_operand: bool,
    /// The previous token was `else`: `else if` continues a chain syn reads in a loop.
    after_else: bool,
    /// A `#` or `#!` starts an attribute: its bracket leaves `after_operand` as it was.
    in_attribute: bool,
    /// The previous token was the `'` of a lifetime.
    after_quote: bool,
    /// The previous token was a `-` or `=` joint with the next (`->`, `=>`).
    after_arrow_start: bool,
}

impl Level {
    fn new(tokens: proc_macro2::TokenStream, base: usize) -> Self {
        Level {
            tokens: tokens.into_iter(),
            base,
            run: 0,
            angles: 0,
            after_operand: false,
            after_else: false,
            in_attribute: false,
            after_quote: false,
            after_arrow_start: false,
        }
    }

    fn pending(&self) -> usize {
        self.base + self.run + ANGLE_WEIGHT * self.angles
    }
}

/// Rejects input whose parse would recurse too deeply, before syn sees it, so that hostile
/// input cannot exhaust the parser's stack: brackets nested deeper than [`MAX_NESTING`], or
/// more than [`MAX_PENDING`] unfinished constructs at one point. syn recurses once per
/// bracket, prefix operator (`-`, `!`, `&`, `*`, closures' `|`), keyword (`return`, `if` as a
/// condition, `as` types), right-associative `=` and generic `<`, so their count bounds its
/// depth; binary operators, method chains and `else if` chains are read in loops and do not
/// count. The count restarts at each `;` of its bracket level, where syn has finished a
/// statement or declaration. The walk is iterative.
pub fn check_nesting(tokens: &proc_macro2::TokenStream) -> Result<(), Diag> {
    use proc_macro2::{Delimiter, Spacing, TokenTree};
    let mut levels = vec![Level::new(tokens.clone(), 0)];
    loop {
        let depth = levels.len();
        let Some(level) = levels.last_mut() else {
            break;
        };
        let Some(token) = level.tokens.next() else {
            levels.pop();
            continue;
        };
        let span = token.span();
        let attribute = std::mem::take(&mut level.in_attribute);
        let after_quote = std::mem::take(&mut level.after_quote);
        let after_arrow_start = std::mem::take(&mut level.after_arrow_start);
        let after_else = std::mem::take(&mut level.after_else);
        let after_operand = level.after_operand;
        level.after_operand = false;
        match token {
            TokenTree::Group(g) => {
                if depth > MAX_NESTING {
                    return Err(Diag::at(
                        g.span_open(),
                        format!("brackets nested deeper than {MAX_NESTING} levels"),
                    ));
                }
                let is_attribute = attribute && g.delimiter() == Delimiter::Bracket;
                if is_attribute {
                    level.after_operand = after_operand;
                } else {
                    if g.delimiter() == Delimiter::Brace && after_operand {
                        // `if a < b { .. }`: a block after an operand ends a condition; no
                        // generic argument list goes on past one.
                        level.angles = 0;
                    }
                    level.after_operand = true;
                }
                let base = level.pending() + 1;
                levels.push(Level::new(g.stream(), base));
                continue;
            }
            TokenTree::Literal(_) => level.after_operand = true,
            TokenTree::Ident(id) => {
                let text = id.to_string();
                if after_quote {
                    // A lifetime: `&'a &'a T` is a chain of prefix `&`.
                } else if KEYWORDS.contains(&text.as_str()) {
                    if text == "else" {
                        level.after_else = true;
                    } else if !(text == "if" && after_else) {
                        level.run += 1;
                    }
                } else {
                    level.after_operand = true;
                }
            }
            TokenTree::Punct(p) => match p.as_char() {
                ';' => {
                    level.run = 0;
                    level.angles = 0;
                }
                ',' | ':' => {}
                '#' => {
                    level.in_attribute = true;
                    level.after_operand = after_operand;
                }
                '!' if attribute => {
                    level.in_attribute = true;
                    level.after_operand = after_operand;
                }
                '\'' => level.after_quote = true,
                '?' => level.after_operand = true,
                '.' => {
                    if p.spacing() == Spacing::Joint {
                        level.run += 1;
                    }
                }
                '<' => level.angles += 1,
                '>' => {
                    if !after_arrow_start {
                        level.angles = level.angles.saturating_sub(1);
                    }
                }
                c => {
                    if c == '=' || c == '@' || !after_operand {
                        level.run += 1;
                    }
                    level.after_arrow_start =
                        (c == '-' || c == '=') && p.spacing() == Spacing::Joint;
                }
            },
        }
        if level.pending() > MAX_PENDING {
            return Err(Diag::at(
                span,
                format!("operators nested deeper than {MAX_PENDING} levels"),
            ));
        }
    }
    Ok(())
}

/// Parses a model file: exactly one `model! { ... }` item.
pub fn parse_file(src: &str) -> Result<ModelAst, Diag> {
    let tokens = lex(src)?;
    check_nesting(&tokens)?;
    // The usual file is `model! { ... }` and nothing else: its body is taken as is, without
    // reading the whole file as items first (which walks every token once more).
    if let Some((span, body_tokens)) = lone_model_invocation(&tokens) {
        let body = |input: ParseStream| parse_body(input, span);
        return body.parse2(body_tokens).map_err(Diag::from_syn);
    }
    // As `syn::File` parses, keeping where each item starts: `Spanned::span` would print the
    // whole item, recursively.
    let items = |input: ParseStream| -> syn::Result<Vec<(Span, syn::Item)>> {
        input.call(Attribute::parse_inner)?;
        let mut items = Vec::new();
        while !input.is_empty() {
            items.push((input.span(), input.parse()?));
        }
        Ok(items)
    };
    let items = items.parse2(tokens).map_err(Diag::from_syn)?;
    let mut found = None;
    for (start, item) in items {
        match item {
            syn::Item::Macro(m) if m.mac.path.is_ident("model") => {
                if found.is_some() {
                    return Err(Diag::at(
                        start,
                        "a model file holds one `model!` invocation",
                    ));
                }
                found = Some(m);
            }
            _ => {
                return Err(Diag::at(
                    start,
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

/// The span of `model` and the body of a file that is exactly the three tokens
/// `model ! { ... }`: what syn reads as one `model!` macro item with that body.
fn lone_model_invocation(
    tokens: &proc_macro2::TokenStream,
) -> Option<(Span, proc_macro2::TokenStream)> {
    use proc_macro2::{Delimiter, TokenTree};
    let mut it = tokens.clone().into_iter();
    let (
        Some(TokenTree::Ident(name)),
        Some(TokenTree::Punct(bang)),
        Some(TokenTree::Group(g)),
        None,
    ) = (it.next(), it.next(), it.next(), it.next())
    else {
        return None;
    };
    (name == "model" && bang.as_char() == '!' && g.delimiter() == Delimiter::Brace)
        .then(|| (name.span(), g.stream()))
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
        // A parameter whose value is not a number is derived from others.
        if role == Role::Param && !is_plain_number(input) {
            let _ = unit;
            let decl = Decl::Derived {
                name,
                expr: input.parse()?,
            };
            input.parse::<Token![;]>()?;
            return Ok(decl);
        }
        let nominal: Expr = input.parse()?;
        let range = if input.peek(Token![in]) {
            let tok = input.parse::<Token![in]>()?;
            // `lo..hi` and `lo..=hi` are the same envelope: both ends belong to it.
            let Expr::Range(syn::ExprRange {
                start: Some(lo),
                end: Some(hi),
                ..
            }) = input.parse::<Expr>()?
            else {
                return Err(syn::Error::new(
                    tok.span,
                    format!("expected the envelope of `{name}` after `in`: `lo..hi` or `lo..=hi`"),
                ));
            };
            Some((*lo, *hi, tok.span))
        } else {
            None
        };
        Decl::Symbol(Box::new(SymbolDecl {
            role,
            name,
            unit,
            nominal,
            range,
            doc,
        }))
    } else if look.peek(Token![let]) {
        input.parse::<Token![let]>()?;
        if input.peek(syn::token::Bracket) {
            let content;
            syn::bracketed!(content in input);
            let names = content.parse_terminated(Ident::parse, Token![,])?;
            input.parse::<Token![=]>()?;
            let decl = Decl::LetMany {
                names: names.into_iter().collect(),
                expr: input.parse()?,
            };
            input.parse::<Token![;]>()?;
            return Ok(decl);
        }
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Let {
            name,
            expr: input.parse()?,
        }
    } else if look.peek(kw::table) {
        input.parse::<kw::table>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Table {
            name,
            expr: input.parse()?,
        }
    } else if look.peek(Token![const]) {
        input.parse::<Token![const]>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Const {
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
    } else if look.peek(kw::control) {
        input.parse::<kw::control>()?;
        let key = input.parse()?;
        input.parse::<Token![=]>()?;
        Decl::Control {
            key,
            value: input.parse()?,
        }
    } else if look.peek(Token![fn]) {
        input.parse::<Token![fn]>()?;
        let name = input.parse()?;
        if input.peek(syn::token::Paren) {
            let content;
            syn::parenthesized!(content in input);
            let params = content.parse_terminated(Ident::parse, Token![,])?;
            input.parse::<Token![=]>()?;
            let decl = Decl::Helper {
                name,
                params: params.into_iter().collect(),
                expr: input.parse()?,
            };
            input.parse::<Token![;]>()?;
            return Ok(decl);
        }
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

/// Whether the input is a number, signed or not, followed by `in` or `;`: the value of a
/// parameter that is not derived.
fn is_plain_number(input: ParseStream) -> bool {
    let fork = input.fork();
    if fork.peek(Token![-]) {
        let _ = fork.parse::<Token![-]>();
    }
    fork.parse::<syn::Lit>()
        .is_ok_and(|l| matches!(l, syn::Lit::Int(_) | syn::Lit::Float(_)))
        && (fork.peek(Token![in]) || fork.peek(Token![;]))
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
