//! The reserved names are the identifiers the emitters print: every item of an emitted Rust
//! file and every `<model>_` identifier of an emitted C header is a generated function or
//! in the lists of `dynsurf_codegen::names`, so that a new emitted item cannot go unreserved.

use dynsurf_codegen::names::{C_ITEMS, PATTERN_TABLES, RUST_ITEMS};
use dynsurf_codegen::{generate_c_str, generate_str};

const MODEL: &str = r#"model! {
    name = m;
    /// a
    state a: "1" = 0.5;
    /// b
    state b: "1" = 0.0;
    /// w
    input w: "1" = 0.0;
    /// k
    param k: "1" = 2.0;
    der a = b;
    der b = -k * a.sin() + w;
    /// y
    output y: "1" = a;
    /// f
    fn field = vector_field();
    /// J
    fn jac = jacobian(vector_field, [x, u]);
    /// f and G
    fn f_g = io_linearization([y], [2]);
}"#;

#[test]
fn every_item_of_the_rust_output_is_a_function_or_reserved() {
    let g = generate_str(MODEL, "m.rs").expect("valid");
    let file = syn::parse_file(&g.code).expect("parses");
    let mut functions: Vec<String> = Vec::new();
    for f in &g.functions {
        functions.push(f.name.clone());
        if f.sparsity.is_some() {
            functions.push(format!("{}_sparse", f.name));
            for table in PATTERN_TABLES {
                functions.push(format!("{}_{table}", f.name.to_uppercase()));
            }
        }
    }
    let mut seen = 0;
    for item in &file.items {
        let name = match item {
            syn::Item::Const(c) => c.ident.to_string(),
            syn::Item::Struct(s) => s.ident.to_string(),
            syn::Item::Mod(m) => m.ident.to_string(),
            syn::Item::Fn(f) => f.sig.ident.to_string(),
            syn::Item::Impl(_) => continue,
            other => panic!("an item the test does not know: {}", quote::quote!(#other)),
        };
        assert!(
            functions.contains(&name) || RUST_ITEMS.contains(&name.as_str()),
            "`{name}` is emitted and not reserved"
        );
        seen += 1;
    }
    assert!(seen > RUST_ITEMS.len() - 4, "{seen} items");
}

#[test]
fn every_prefixed_identifier_of_the_c_output_is_a_function_or_reserved() {
    let c = generate_c_str(MODEL, "m.rs", &Default::default()).expect("valid");
    let mut functions: Vec<String> = Vec::new();
    for f in &c.functions {
        functions.push(f.name.clone());
        if f.sparsity.is_some() {
            functions.push(format!("{}_sparse", f.name));
        }
    }
    let text = format!("{}\n{}", c.header, c.source);
    let mut found = 0;
    for word in text.split(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_')) {
        let Some(rest) = word.strip_prefix("m_") else {
            continue;
        };
        found += 1;
        assert!(
            functions.iter().any(|f| f == rest) || C_ITEMS.contains(&rest),
            "`{word}` is emitted and not reserved"
        );
    }
    assert!(found > C_ITEMS.len(), "{found} identifiers");
}
