//! Small builders of syn syntax trees, so the emitter never prints tokens to parse them
//! back: parsing the emitted items cost more than building and formatting them.
//!
//! Each builder gives the tree syn's parser gives for the same source text, so prettyplease
//! prints the same bytes.

use proc_macro2::{Ident, Literal, Span, TokenStream};
use syn::punctuated::Punctuated;
use syn::{Attribute, Expr, Item, Pat, Stmt, Type};

pub(super) fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// `a::b::c`.
pub(super) fn path(segments: &[&str]) -> syn::Path {
    let mut path = syn::Path {
        leading_colon: None,
        segments: Punctuated::new(),
    };
    for s in segments {
        path.segments.push(ident(s).into());
    }
    path
}

pub(super) fn path_expr(segments: &[&str]) -> Expr {
    Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: path(segments),
    })
}

/// `#[doc = "text"]`, which prettyplease prints as `///text`.
pub(super) fn doc(text: &str) -> Attribute {
    attr(syn::Meta::NameValue(syn::MetaNameValue {
        path: ident("doc").into(),
        eq_token: Default::default(),
        value: str_expr(text),
    }))
}

/// `#[name(tokens)]`.
pub(super) fn attr_list(name: &str, tokens: TokenStream) -> Attribute {
    attr(syn::Meta::List(syn::MetaList {
        path: ident(name).into(),
        delimiter: syn::MacroDelimiter::Paren(Default::default()),
        tokens,
    }))
}

fn attr(meta: syn::Meta) -> Attribute {
    Attribute {
        pound_token: Default::default(),
        style: syn::AttrStyle::Outer,
        bracket_token: Default::default(),
        meta,
    }
}

pub(super) fn lit_expr(lit: syn::Lit) -> Expr {
    Expr::Lit(syn::ExprLit {
        attrs: Vec::new(),
        lit,
    })
}

pub(super) fn str_expr(s: &str) -> Expr {
    lit_expr(syn::Lit::Str(syn::LitStr::new(s, Span::call_site())))
}

/// An integer literal as syn parses it (`Lit::Int`: prettyplease lays out arrays of those
/// differently from other literals).
pub(super) fn usize_expr(n: usize) -> Expr {
    lit_expr(syn::Lit::new(Literal::usize_unsuffixed(n)))
}

pub(super) fn bool_expr(b: bool) -> Expr {
    lit_expr(syn::Lit::Bool(syn::LitBool::new(b, Span::call_site())))
}

pub(super) fn array_expr(elems: impl IntoIterator<Item = Expr>) -> Expr {
    Expr::Array(syn::ExprArray {
        attrs: Vec::new(),
        bracket_token: Default::default(),
        elems: elems.into_iter().collect(),
    })
}

/// `&expr`.
pub(super) fn ref_expr(expr: Expr) -> Expr {
    Expr::Reference(syn::ExprReference {
        attrs: Vec::new(),
        and_token: Default::default(),
        mutability: None,
        expr: Box::new(expr),
    })
}

/// `*expr`.
pub(super) fn deref_expr(expr: Expr) -> Expr {
    Expr::Unary(syn::ExprUnary {
        attrs: Vec::new(),
        op: syn::UnOp::Deref(Default::default()),
        expr: Box::new(expr),
    })
}

pub(super) fn call_expr(func: Expr, args: impl IntoIterator<Item = Expr>) -> Expr {
    Expr::Call(syn::ExprCall {
        attrs: Vec::new(),
        func: Box::new(func),
        paren_token: Default::default(),
        args: args.into_iter().collect(),
    })
}

pub(super) fn method_call(
    receiver: Expr,
    method: &str,
    args: impl IntoIterator<Item = Expr>,
) -> Expr {
    Expr::MethodCall(syn::ExprMethodCall {
        attrs: Vec::new(),
        receiver: Box::new(receiver),
        dot_token: Default::default(),
        method: ident(method),
        turbofish: None,
        paren_token: Default::default(),
        args: args.into_iter().collect(),
    })
}

/// `base.index` for a tuple field.
pub(super) fn tuple_field(base: Expr, index: usize) -> Expr {
    Expr::Field(syn::ExprField {
        attrs: Vec::new(),
        base: Box::new(base),
        dot_token: Default::default(),
        member: syn::Member::Unnamed(index.into()),
    })
}

/// `Path { name: value, ... }`.
pub(super) fn struct_expr(
    path: syn::Path,
    fields: impl IntoIterator<Item = (Ident, Expr)>,
) -> Expr {
    Expr::Struct(syn::ExprStruct {
        attrs: Vec::new(),
        qself: None,
        path,
        brace_token: Default::default(),
        fields: fields
            .into_iter()
            .map(|(name, expr)| syn::FieldValue {
                attrs: Vec::new(),
                member: syn::Member::Named(name),
                colon_token: Some(Default::default()),
                expr,
            })
            .collect(),
        dot2_token: None,
        rest: None,
    })
}

pub(super) fn block(stmts: Vec<Stmt>) -> syn::Block {
    syn::Block {
        brace_token: Default::default(),
        stmts,
    }
}

pub(super) fn block_expr(stmts: Vec<Stmt>) -> Expr {
    Expr::Block(syn::ExprBlock {
        attrs: Vec::new(),
        label: None,
        block: block(stmts),
    })
}

pub(super) fn let_stmt(pat: Pat, init: Expr) -> Stmt {
    Stmt::Local(syn::Local {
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

pub(super) fn ident_pat(name: &str) -> Pat {
    Pat::Ident(syn::PatIdent {
        attrs: Vec::new(),
        by_ref: None,
        mutability: None,
        ident: ident(name),
        subpat: None,
    })
}

pub(super) fn wild_pat() -> Pat {
    Pat::Wild(syn::PatWild {
        attrs: Vec::new(),
        underscore_token: Default::default(),
    })
}

pub(super) fn tuple_pat(elems: impl IntoIterator<Item = Pat>) -> Pat {
    Pat::Tuple(syn::PatTuple {
        attrs: Vec::new(),
        paren_token: Default::default(),
        elems: elems.into_iter().collect(),
    })
}

/// `Name` or `a::b`.
pub(super) fn ty(name: &str) -> Type {
    Type::Path(syn::TypePath {
        attrs: Vec::new(),
        qself: None,
        path: ident(name).into(),
    })
}

/// `&elem`, `&'static elem` or `&mut elem`.
pub(super) fn ref_ty(elem: Type, lifetime: Option<&str>, mutable: bool) -> Type {
    Type::Reference(syn::TypeReference {
        attrs: Vec::new(),
        and_token: Default::default(),
        lifetime: lifetime.map(|l| syn::Lifetime::new(l, Span::call_site())),
        mutability: mutable.then(Default::default),
        elem: Box::new(elem),
    })
}

/// `[elem; len]`.
pub(super) fn array_ty(elem: Type, len: Expr) -> Type {
    Type::Array(syn::TypeArray {
        attrs: Vec::new(),
        bracket_token: Default::default(),
        elem: Box::new(elem),
        semi_token: Default::default(),
        len,
    })
}

/// `[elem]`.
pub(super) fn slice_ty(elem: Type) -> Type {
    Type::Slice(syn::TypeSlice {
        attrs: Vec::new(),
        bracket_token: Default::default(),
        elem: Box::new(elem),
    })
}

pub(super) fn tuple_ty(elems: impl IntoIterator<Item = Type>) -> Type {
    Type::Tuple(syn::TypeTuple {
        attrs: Vec::new(),
        paren_token: Default::default(),
        elems: elems.into_iter().collect(),
    })
}

/// `fn(args)`.
pub(super) fn fn_ptr_ty(args: impl IntoIterator<Item = Type>) -> Type {
    Type::FnPtr(syn::TypeFnPtr {
        attrs: Vec::new(),
        lifetimes: None,
        unsafety: None,
        abi: None,
        fn_token: Default::default(),
        paren_token: Default::default(),
        inputs: args
            .into_iter()
            .map(|ty| syn::NamedArg {
                attrs: Vec::new(),
                name: None,
                ty,
            })
            .collect(),
        variadic: None,
        output: syn::ReturnType::Default,
    })
}

pub(super) fn public() -> syn::Visibility {
    syn::Visibility::Public(Default::default())
}

/// `attrs pub const NAME: ty = expr;`
pub(super) fn const_item(attrs: Vec<Attribute>, name: &str, ty: Type, expr: Expr) -> Item {
    Item::Const(syn::ItemConst {
        attrs,
        vis: public(),
        modifiers: Default::default(),
        const_token: Default::default(),
        ident: ident(name),
        generics: Default::default(),
        colon_token: Default::default(),
        ty: Box::new(ty),
        eq_token: Default::default(),
        expr: Box::new(expr),
        semi_token: Default::default(),
    })
}

/// `attrs pub struct Name { fields }` with public fields.
pub(super) fn struct_item(
    attrs: Vec<Attribute>,
    name: &str,
    fields: impl IntoIterator<Item = (Vec<Attribute>, Ident, Type)>,
) -> Item {
    Item::Struct(syn::ItemStruct {
        attrs,
        vis: public(),
        struct_token: Default::default(),
        ident: ident(name),
        generics: Default::default(),
        fields: syn::Fields::Named(syn::FieldsNamed {
            brace_token: Default::default(),
            named: fields
                .into_iter()
                .map(|(attrs, name, ty)| syn::Field {
                    attrs,
                    vis: public(),
                    modifiers: Default::default(),
                    ident: Some(name),
                    colon_token: Some(Default::default()),
                    ty,
                    default: None,
                })
                .collect(),
        }),
        semi_token: None,
    })
}

/// `name: ty` as a function argument.
pub(super) fn arg(name: &str, ty: Type) -> syn::FnArg {
    syn::FnArg::Typed(syn::PatType {
        attrs: Vec::new(),
        pat: Box::new(ident_pat(name)),
        colon_token: Default::default(),
        ty: Box::new(ty),
    })
}

pub(super) fn signature(
    name: &str,
    inputs: Vec<syn::FnArg>,
    output: Option<Type>,
) -> syn::Signature {
    syn::Signature {
        constness: None,
        asyncness: None,
        safety: Default::default(),
        abi: None,
        fn_token: Default::default(),
        ident: ident(name),
        generics: Default::default(),
        paren_token: Default::default(),
        inputs: inputs.into_iter().collect(),
        variadic: None,
        output: match output {
            Some(t) => syn::ReturnType::Type(Default::default(), Box::new(t)),
            None => syn::ReturnType::Default,
        },
    }
}

/// `attrs [pub] fn sig { stmts }`.
pub(super) fn fn_item(
    attrs: Vec<Attribute>,
    vis: syn::Visibility,
    sig: syn::Signature,
    stmts: Vec<Stmt>,
) -> Item {
    Item::Fn(syn::ItemFn {
        attrs,
        vis,
        modifiers: Default::default(),
        sig,
        block: Box::new(block(stmts)),
    })
}

/// `attrs impl [trait for] self_ty { items }`.
pub(super) fn impl_item(
    attrs: Vec<Attribute>,
    trait_: Option<&str>,
    self_ty: &str,
    items: Vec<syn::ImplItem>,
) -> Item {
    Item::Impl(syn::ItemImpl {
        attrs,
        modifiers: Default::default(),
        unsafety: None,
        impl_token: Default::default(),
        generics: Default::default(),
        trait_: trait_.map(|t| (ident(t).into(), Default::default())),
        self_ty: Box::new(ty(self_ty)),
        brace_token: Default::default(),
        items,
    })
}

/// `#[name]`.
pub(super) fn attr_path(name: &str) -> Attribute {
    attr(syn::Meta::Path(ident(name).into()))
}

/// The tokens `feature = "name"` of a `cfg`.
pub(super) fn feature_tokens(name: &str) -> TokenStream {
    use proc_macro2::{Punct, Spacing, TokenTree};
    [
        TokenTree::Ident(ident("feature")),
        TokenTree::Punct(Punct::new('=', Spacing::Alone)),
        TokenTree::Literal(Literal::string(name)),
    ]
    .into_iter()
    .collect()
}
