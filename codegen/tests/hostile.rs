//! Hostile input: random text, token soup, mutated models, and random well-formed models that
//! are huge, deeply nested or blow up under differentiation. The generator must never panic
//! (a panic on its thread comes back as an "internal error"), never overflow its stack, stay
//! within its node budget, and report every failure as a model error with a plausible
//! position. Valid models must generate, and give the same bytes twice.
//!
//! The case counts are small so that `cargo test` stays fast in debug; set `PROPTEST_CASES`
//! for a longer run (in release: `cargo test --release -p dynsurf-codegen --test hostile`).

use dynsurf_codegen::{Error, Options, generate_str, generate_str_with};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// `cases` unless `PROPTEST_CASES` says otherwise.
fn config(cases: u32) -> Config {
    let mut c = Config::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    c
}

/// What every failure must look like: a model error (or the node budget) inside the input,
/// with a message; never an internal error (a panic of the generator is one).
fn check_error(src: &str, err: &Error) -> Result<(), TestCaseError> {
    let (Error::Model { line, column, .. } | Error::NodeLimit { line, column, .. }) = err else {
        return Err(TestCaseError::fail(format!("not a model error: {err}")));
    };
    let message = err.message();
    prop_assert!(!message.trim().is_empty(), "empty message: {err}");
    let lines = src.lines().count();
    prop_assert!(*line >= 1 && *column >= 1, "position out of range: {err}");
    prop_assert!(
        *line <= lines + 1,
        "line {line} past the end of a {lines}-line input: {err}"
    );
    Ok(())
}

/// Any input: it generates, or fails as it should.
fn generates_or_fails_well(src: &str) -> Result<(), TestCaseError> {
    let options = Options {
        node_limit: Some(20_000),
        ..Options::default()
    };
    match generate_str_with(src, "m.rs", options) {
        Ok(_) => Ok(()),
        Err(e) => check_error(src, &e),
    }
}

/// A small valid model, the seed of the mutations.
const BASE: &str = r#"model! {
    //! A chain.
    name = chain;
    /// a
    state a: "1" = 0.0 in -1.0..1.0;
    /// b
    state b: "1" = 0.0;
    /// input
    input w: "1" = 0.0;
    /// gain
    param k: "1" = 2.0;
    let s = a.sin();
    der a = b;
    der b = -k * s + if a < 0.5 { w } else { 2.0 * w } + a.powi(3) / (1.0 + b.exp());
    /// y
    output y: "1" = a;
    /// f and G
    fn f_g = io_linearization([y], [2]);
    fn j = jacobian(vector_field, [x, u]);
    fn h = hessian(der(b), [a, b]);
}
"#;

/// Pieces of models and of Rust, valid and not.
const FRAGMENTS: &[&str] = &[
    "model!",
    "model",
    "!",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "<",
    ">",
    "name",
    "=",
    "m",
    ";",
    ":",
    ",",
    ".",
    "..",
    "state",
    "input",
    "param",
    "let",
    "der",
    "output",
    "fn",
    "in",
    "a",
    "b",
    "w",
    "k",
    "x",
    "u",
    "\"1\"",
    "\"",
    "0.0",
    "1",
    "-1",
    "1e400",
    "-1e400",
    "1e-400",
    "1e308",
    "0x7f",
    "1_000",
    "99999999999999999999999999",
    "2147483648",
    "1.0f32",
    "1u8",
    "NaN",
    "inf",
    "-",
    "+",
    "*",
    "/",
    "%",
    "^",
    "&",
    "|",
    "&&",
    "||",
    "#",
    "#[doc = \"x\"]",
    "///",
    "//!",
    "//",
    "/*",
    "*/",
    "\n",
    " ",
    "\t",
    "'a",
    "'\"'",
    "b'x'",
    "r#\"",
    "\"#",
    "r\"\\\"",
    "é",
    "∞",
    "🚀",
    "\u{feff}",
    "\u{0}",
    "if",
    "else",
    "return",
    "as",
    "V<",
    "::",
    "=>",
    "->",
    "?",
    "@",
    "sin()",
    ".sin()",
    ".powi(2147483647)",
    ".powi(-2147483647)",
    ".powf(0.5)",
    "atan2",
    "der(a)",
    "vector_field()",
    "jacobian(vector_field, [x, u])",
    "gradient(a, [a])",
    "hessian(a * b, [a, b])",
    "lie_derivative(a, 99)",
    "io_linearization([y], [2])",
    "appendix_route(a, b, [a, b])",
    "state a: \"1\" = 0.0;",
    "der a = a;",
    "name = m;",
    "fn f = vector_field();",
];

fn fragment() -> impl Strategy<Value = String> {
    prop::sample::select(FRAGMENTS).prop_map(str::to_string)
}

/// A sequence of fragments, joined by a space or not.
fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec((fragment(), any::<bool>()), 0..80).prop_map(|parts| {
        parts
            .into_iter()
            .map(|(t, space)| if space { t + " " } else { t })
            .collect()
    })
}

/// A model wrapped around token soup.
fn soup_in_a_model() -> impl Strategy<Value = String> {
    token_soup().prop_map(|body| format!("model! {{ name = m; state a: \"1\" = 0.0; {body} }}"))
}

/// The base model with a few byte ranges replaced by fragments (kept on char boundaries).
fn mutated_model() -> impl Strategy<Value = String> {
    prop::collection::vec((any::<prop::sample::Index>(), 0usize..12, fragment()), 1..6).prop_map(
        |edits| {
            let mut s = BASE.to_string();
            for (at, len, text) in edits {
                let mut start = at.index(s.len() + 1);
                while !s.is_char_boundary(start) {
                    start -= 1;
                }
                let mut end = (start + len).min(s.len());
                while !s.is_char_boundary(end) {
                    end -= 1;
                }
                s.replace_range(start..end, &text);
            }
            s
        },
    )
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn random_text(src in "\\PC{0,300}") {
        generates_or_fails_well(&src)?;
    }

    #[test]
    fn random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let src = String::from_utf8_lossy(&bytes);
        generates_or_fails_well(&src)?;
    }

    #[test]
    fn random_text_in_a_model(body in "\\PC{0,200}") {
        generates_or_fails_well(&format!("model! {{ name = m; {body} }}"))?;
    }

    #[test]
    fn token_streams(src in token_soup()) {
        generates_or_fails_well(&src)?;
    }

    #[test]
    fn token_streams_in_a_model(src in soup_in_a_model()) {
        generates_or_fails_well(&src)?;
    }

    #[test]
    fn mutated_models(src in mutated_model()) {
        generates_or_fails_well(&src)?;
    }
}

/// A random expression over the names in scope, as model text.
#[derive(Clone, Debug)]
enum E {
    Name(usize),
    Num(f64),
    Neg(Box<E>),
    Bin(char, Box<E>, Box<E>),
    Unary(&'static str, Box<E>),
    Binary(&'static str, Box<E>, Box<E>),
    Powi(Box<E>, i32),
    If(&'static str, Box<E>, Box<E>, Box<E>, Box<E>),
}

impl E {
    fn text(&self, names: &[String], out: &mut String) {
        match self {
            E::Name(i) => out.push_str(&names[i % names.len()]),
            E::Num(v) => {
                // `{:?}` gives a literal that reads back to the same f64 (1e300, 0.1, 5.0).
                let lit = format!("{:?}", v.abs());
                if *v < 0.0 {
                    out.push_str(&format!("(-{lit})"));
                } else {
                    out.push_str(&lit);
                }
            }
            E::Neg(a) => {
                out.push_str("-(");
                a.text(names, out);
                out.push(')');
            }
            E::Bin(op, a, b) => {
                out.push('(');
                a.text(names, out);
                out.push_str(&format!(" {op} "));
                b.text(names, out);
                out.push(')');
            }
            E::Unary(f, a) => {
                out.push('(');
                a.text(names, out);
                out.push_str(&format!(").{f}()"));
            }
            E::Binary(f, a, b) => {
                out.push_str(&format!("{f}("));
                a.text(names, out);
                out.push_str(", ");
                b.text(names, out);
                out.push(')');
            }
            E::Powi(a, n) => {
                out.push('(');
                a.text(names, out);
                out.push_str(&format!(").powi({n})"));
            }
            E::If(cmp, a, b, t, e) => {
                out.push_str("(if ");
                a.text(names, out);
                out.push_str(&format!(" {cmp} "));
                b.text(names, out);
                out.push_str(" { ");
                t.text(names, out);
                out.push_str(" } else { ");
                e.text(names, out);
                out.push_str(" })");
            }
        }
    }
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-10i32..10).prop_map(f64::from),
        -1e3f64..1e3,
        prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        Just(1e-320),
    ]
}

fn expr() -> impl Strategy<Value = E> {
    let leaf = prop_oneof![
        3 => any::<usize>().prop_map(E::Name),
        1 => number().prop_map(E::Num),
    ];
    leaf.prop_recursive(6, 48, 3, |inner| {
        let b = || inner.clone().prop_map(Box::new);
        prop_oneof![
            b().prop_map(E::Neg),
            (prop::sample::select(vec!['+', '-', '*', '/']), b(), b())
                .prop_map(|(o, a, c)| E::Bin(o, a, c)),
            (
                prop::sample::select(vec![
                    "sin", "cos", "tan", "tanh", "exp", "ln", "sqrt", "abs"
                ]),
                b()
            )
                .prop_map(|(f, a)| E::Unary(f, a)),
            (
                prop::sample::select(vec!["powf", "atan2", "min", "max"]),
                b(),
                b()
            )
                .prop_map(|(f, a, c)| E::Binary(f, a, c)),
            (
                b(),
                prop_oneof![
                    -4i32..6,
                    Just(i32::MAX),
                    Just(-i32::MAX),
                    Just(65536),
                    Just(-65536)
                ]
            )
                .prop_map(|(a, n)| E::Powi(a, n)),
            (
                prop::sample::select(vec!["<", "<=", ">", ">="]),
                b(),
                b(),
                b(),
                b()
            )
                .prop_map(|(c, a, d, t, e)| E::If(c, a, d, t, e)),
        ]
    })
}

/// A random valid model: `nx` states, `nu` inputs, `np` params, lets, equations over them,
/// and a spec of derivations that always exist.
#[derive(Clone, Debug)]
struct Model {
    nx: usize,
    nu: usize,
    np: usize,
    lets: Vec<E>,
    ders: Vec<E>,
    lie_order: usize,
    of: E,
}

impl Model {
    fn text(&self) -> String {
        let mut s = String::from("model! {\n    //! A random model.\n    name = random;\n");
        let mut names = Vec::new();
        for (role, n, prefix) in [
            ("state", self.nx, "s"),
            ("input", self.nu, "i"),
            ("param", self.np, "p"),
        ] {
            for j in 0..n {
                s.push_str(&format!(
                    "    /// {role} {j}\n    {role} {prefix}{j}: \"1\" = 0.{j}5;\n"
                ));
                names.push(format!("{prefix}{j}"));
            }
        }
        for (j, e) in self.lets.iter().enumerate() {
            let mut t = String::new();
            e.text(&names, &mut t);
            s.push_str(&format!("    let l{j} = {t};\n"));
            names.push(format!("l{j}"));
        }
        for (j, e) in self.ders.iter().enumerate() {
            let mut t = String::new();
            e.text(&names, &mut t);
            // The inputs enter affinely, so every derivation below exists.
            let input = if self.nu > 0 {
                format!(" + i{}", j % self.nu)
            } else {
                String::new()
            };
            s.push_str(&format!("    der s{j} = {t}{input};\n"));
        }
        let mut of = String::new();
        self.of.text(&names, &mut of);
        s.push_str(&format!(
            "    /// y\n    output y: \"1\" = {of};\n\
             \x20   fn dynamics = vector_field();\n\
             \x20   fn jac = jacobian(vector_field, [x, u]);\n\
             \x20   fn grad = gradient(der(s0), [x]);\n\
             \x20   fn hess = hessian({of}, [x]);\n\
             \x20   fn lie = lie_derivative({of}, {});\n}}\n",
            self.lie_order
        ));
        s
    }
}

fn model() -> impl Strategy<Value = Model> {
    (1usize..6, 0usize..3, 0usize..3).prop_flat_map(|(nx, nu, np)| {
        (
            prop::collection::vec(expr(), 0..4),
            prop::collection::vec(expr(), nx),
            1usize..3,
            expr(),
        )
            .prop_map(move |(lets, ders, lie_order, of)| Model {
                nx,
                nu,
                np,
                lets,
                ders,
                lie_order,
                of,
            })
    })
}

/// The errors a valid model may give: the node budget, and an operation on constants that is
/// never finite (a random expression may divide by a constant 0 or take `ln` of one).
fn is_budget_error(err: &Error, limit: usize) -> bool {
    let m = err.message();
    let budget = format!(
        " needs more than {limit} expression nodes, the size limit of one generation (about 150 \
         bytes a node); raise it with `dynsurf generate --node-limit N` or `Options::node_limit`"
    );
    (m.starts_with("the model needs") || m.starts_with("deriving `")) && m.ends_with(&budget)
        || m.ends_with(": this expression is never finite")
        || m == "division by zero: the divisor is the constant 0, so this is never finite"
}

proptest! {
    #![proptest_config(config(10))]

    #[test]
    fn valid_models_generate_deterministically(m in model()) {
        let src = m.text();
        let first = generate_str(&src, "random.rs");
        let first = match first {
            Ok(g) => g,
            Err(e) => {
                check_error(&src, &e)?;
                // The default budget: at least 2^20 nodes, more for a model of many entries.
                let limit = match &e {
                    Error::NodeLimit { limit, .. } => *limit,
                    _ => dynsurf_codegen::DEFAULT_NODE_LIMIT,
                };
                prop_assert!(limit >= dynsurf_codegen::DEFAULT_NODE_LIMIT);
                prop_assert!(is_budget_error(&e, limit), "a valid model failed: {e}\n{src}");
                return Ok(());
            }
        };
        let second = generate_str(&src, "random.rs").expect("it generated once");
        prop_assert_eq!(&first.code, &second.code);
        prop_assert!(first.code.contains("pub fn lie("));
    }

    #[test]
    fn blow_ups_stop_at_the_node_budget(
        m in model(),
        order in 5usize..40,
        limit in 50usize..4000,
    ) {
        let m = Model { lie_order: order, ..m };
        let src = m.text();
        match generate_str_with(
            &src,
            "random.rs",
            Options {
                node_limit: Some(limit),
                ..Options::default()
            },
        ) {
            Ok(g) => prop_assert!(g.model.graph.len() <= limit),
            Err(e) => {
                check_error(&src, &e)?;
                prop_assert!(is_budget_error(&e, limit), "not the budget error: {e}");
            }
        }
    }
}

/// The base model with `der b` replaced.
fn with_der_b(expr: &str) -> String {
    BASE.replace(
        "    der b = -k * s + if a < 0.5 { w } else { 2.0 * w } + a.powi(3) / (1.0 + b.exp());",
        &format!("    der b = {expr} + w;"),
    )
}

proptest! {
    #![proptest_config(config(4))]

    /// Sums of up to 4000 terms are within the depth limit and generate.
    #[test]
    fn long_sums_generate(n in 1usize..4000, op in prop::sample::select(vec!["+", "-"])) {
        let terms: Vec<String> = (0..n).map(|i| ["a", "b", "k", "s"][i % 4].to_string()).collect();
        let src = with_der_b(&terms.join(&format!(" {op} ")));
        if let Err(e) = generate_str(&src, "m.rs") {
            return Err(TestCaseError::fail(format!("a sum of {n} terms failed: {e}")));
        }
    }

}

proptest! {
    #![proptest_config(config(8))]

    /// Past the depth limit, a sum is an error at its first term.
    #[test]
    fn too_long_sums_are_errors(n in 4097usize..6000) {
        let src = with_der_b(&vec!["a"; n].join(" + "));
        let err = generate_str(&src, "m.rs").expect_err("too deep");
        check_error(&src, &err)?;
        prop_assert_eq!(err.position(), Some((14, 13)));
        prop_assert_eq!(err.message(), "expression nested deeper than 4096 levels");
    }

    /// Brackets up to the limit generate; past it, the bracket too deep is blamed.
    #[test]
    fn nesting_near_and_past_the_limit(depth in 240usize..300, unary in any::<bool>()) {
        let open = if unary { "-(" } else { "(" };
        let expr = format!("{}a{}", open.repeat(depth), ")".repeat(depth));
        let src = with_der_b(&expr);
        // The `{` of `model!` is the first level.
        match generate_str(&src, "m.rs") {
            Ok(_) => prop_assert!(depth < 256, "{depth} levels accepted"),
            Err(e) => {
                check_error(&src, &e)?;
                prop_assert!(depth >= 256, "{depth} levels rejected: {e}");
                let column = 13 + open.len() * 255 + open.len() - 1;
                prop_assert_eq!(e.position(), Some((14, column)));
                prop_assert_eq!(e.message(), "brackets nested deeper than 256 levels");
            }
        }
    }

    /// Prefix operators up to the limit generate; past it, they are an error.
    #[test]
    fn unary_chains_near_and_past_the_limit(n in 3900usize..4300) {
        let src = with_der_b(&format!("{}a", "-".repeat(n)));
        match generate_str(&src, "m.rs") {
            Ok(_) => prop_assert!(n <= 4094, "{n} minus signs accepted"),
            Err(e) => {
                check_error(&src, &e)?;
                prop_assert!(n > 4094, "{n} minus signs rejected: {e}");
            }
        }
    }

}

proptest! {
    #![proptest_config(config(3))]

    /// Many states, each a long equation.
    #[test]
    fn many_states(nx in 20usize..120, len in 1usize..8) {
        let mut src = String::from("model! {\n    name = wide;\n");
        for i in 0..nx {
            src.push_str(&format!("    state s{i}: \"1\" = 0.0;\n"));
        }
        for i in 0..nx {
            let terms: Vec<String> = (0..len).map(|k| format!("s{}", (i + k) % nx)).collect();
            src.push_str(&format!("    der s{i} = ({}).sin();\n", terms.join(" * ")));
        }
        src.push_str("    fn dynamics = vector_field();\n    fn jac = jacobian(vector_field, [x]);\n}\n");
        let g = generate_str_with(
            &src,
            "wide.rs",
            Options {
                node_limit: Some(200_000),
                ..Options::default()
            },
        );
        match g {
            Ok(g) => prop_assert!(g.code.contains("pub fn jac(")),
            Err(e) => {
                check_error(&src, &e)?;
                prop_assert!(is_budget_error(&e, 200_000), "{e}");
            }
        }
    }
}

/// A million-token input of each kind that once overflowed the stack. Slow in debug.
#[test]
#[ignore = "slow in debug; run with --ignored, preferably in release"]
fn million_token_inputs() {
    let n = 1_000_000;
    let cases = [
        format!("{}a", "a + ".repeat(n)),
        format!("a{}", ".sin()".repeat(n)),
        format!("{}a .. b", "a + ".repeat(n)),
        format!("|| {}a", "a + ".repeat(n)),
        format!("{}a", "-".repeat(n)),
        format!("{}a", "! ".repeat(n)),
        format!("{}a", "a = ".repeat(n)),
        format!("a as {}f64{}", "V<".repeat(n), ">".repeat(n)),
        format!("'\"' + {}a{}", "(".repeat(n), ")".repeat(n)),
    ];
    for body in cases {
        let src = with_der_b(&body);
        let err = generate_str(&src, "m.rs").expect_err("hostile");
        check_error(&src, &err).expect("a well-formed error");
    }
}
