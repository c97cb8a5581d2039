//! Every class of bad model gets `file:line:column: message`, checked against the exact text.

use dynsurf_codegen::{Options, generate_str, generate_str_with};

/// The default options with the node budget `limit`.
fn node_limit(limit: usize) -> Options {
    Options {
        node_limit: Some(limit),
        ..Options::default()
    }
}

/// A small valid model; tests replace one line of it.
const BASE: &str = r#"model! {
    name = chain;
    /// a
    state a: "1" = 0.0;
    /// b
    state b: "1" = 0.0;
    /// input
    input w: "1" = 0.0;
    /// gain
    param k: "1" = 2.0;
    der a = b;
    der b = -k * a.sin() + w;
    /// y
    output y: "1" = a;
    /// f and G
    fn f_g = io_linearization([y], [2]);
}
"#;

fn with_line(line: usize, text: &str) -> String {
    let mut lines: Vec<&str> = BASE.lines().collect();
    lines[line - 1] = text;
    lines.join("\n")
}

/// `src` with one more line, `decl`, before its closing brace (at line 18 of [`BASE`]).
fn appended(src: &str, decl: &str) -> String {
    format!("{}\n    {decl}\n}}", src.trim_end().trim_end_matches('}'))
}

#[track_caller]
fn check(src: &str, expect: &str) {
    match generate_str(src, "m.rs") {
        Ok(_) => panic!("expected an error `{expect}`, the model was accepted"),
        Err(e) => assert_eq!(e.to_string(), expect),
    }
}

#[test]
fn the_base_model_is_valid() {
    let g = generate_str(BASE, "m.rs").expect("valid");
    assert!(g.code.contains("pub fn f_g("));
}

#[test]
fn outputs_of_a_model_without_outputs() {
    let src = with_line(14, "    fn ys = outputs();").replace(
        "fn f_g = io_linearization([y], [2]);",
        "fn field = vector_field();",
    );
    check(
        &src,
        "m.rs:14:8: `ys` returns the outputs, but the model declares none",
    );
}

#[test]
fn syntax_error() {
    check(
        &with_line(4, r#"    state a "1" = 0.0;"#),
        "m.rs:4:13: expected `:`",
    );
}

#[test]
fn unknown_identifier() {
    check(
        &with_line(11, "    der a = c;"),
        "m.rs:11:13: unknown identifier `c`",
    );
}

#[test]
fn state_without_equation() {
    check(
        &with_line(11, ""),
        "m.rs:4:11: state `a` has no equation (add `der a = ...;`)",
    );
}

#[test]
fn state_with_two_equations() {
    check(
        &with_line(11, "    der b = a;"),
        "m.rs:12:9: state `b` has a second equation (the first is at line 11)",
    );
}

#[test]
fn name_declared_twice() {
    check(
        &with_line(8, r#"    param a: "1" = 0.0;"#),
        "m.rs:8:11: `a` is already declared at line 4",
    );
}

#[test]
fn unsupported_function() {
    check(
        &with_line(12, "    der b = -k * a.erf() + w;"),
        "m.rs:12:20: unsupported function `erf` (supported: sqrt, cbrt, exp, ln, sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, abs, powi, powf, atan2, hypot, min, max)",
    );
}

#[test]
fn unsupported_construct() {
    check(
        &with_line(12, "    der b = a as f64;"),
        "m.rs:12:13: unsupported construct (cast): the model language has numbers, names, + - * /, unary minus, function calls and if/else",
    );
    check(
        &with_line(12, "    der b = a % 2.0;"),
        "m.rs:12:15: unsupported operator: the model language has + - * / and comparisons in `if` conditions",
    );
}

#[test]
fn wrong_number_of_arguments() {
    check(
        &with_line(12, "    der b = atan2(a) + w;"),
        "m.rs:12:13: `atan2` takes 2 arguments (counting the receiver of a method call), got 1",
    );
    check(
        &with_line(12, "    der b = a.sin(b) + w;"),
        "m.rs:12:13: `sin` takes 1 argument (counting the receiver of a method call), got 2",
    );
}

#[test]
fn no_relative_degree() {
    check(
        &with_line(12, "    der b = -k * a.sin();"),
        "m.rs:16:32: output `y` has no relative degree: L_g L_f^k y vanishes identically for every k < 2 (G is identically zero)",
    );
}

#[test]
fn relative_degree_differs_from_spec() {
    check(
        &with_line(16, "    fn f_g = io_linearization([y], [3]);"),
        "m.rs:16:37: output `y` has relative degree 2, not 3 as the spec asks",
    );
}

#[test]
fn input_that_is_not_affine() {
    check(
        &with_line(12, "    der b = -k * a.sin() + w * w;"),
        "m.rs:16:32: the equation of `b` is not affine in the inputs and the derivatives of `y` reach it, so y^(r) = f + G u does not hold",
    );
}

#[test]
fn output_with_an_input_term_has_relative_degree_zero() {
    check(
        &with_line(14, r#"    output y: "1" = a + w;"#),
        "m.rs:16:37: output `y` has relative degree 0, not 2 as the spec asks",
    );
    check(
        &with_line(14, r#"    output y: "1" = a + w * w;"#),
        "m.rs:16:32: output `y` is not affine in the inputs, so y = f + G u does not hold",
    );
    check(
        &with_line(16, "    fn f_g = io_linearization([y], [-1]);"),
        "m.rs:16:37: a relative degree is an integer >= 0",
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    // The `{` of `model!` is the first level, so the 256th `(` is the one too deep.
    let deep = format!("    der b = {}a{} + w;", "(".repeat(5000), ")".repeat(5000));
    check(
        &with_line(12, &deep),
        "m.rs:12:268: brackets nested deeper than 256 levels",
    );
}

#[test]
fn long_unary_chains_are_an_error_not_a_stack_overflow() {
    let deep = format!("    der b = {}a + w;", "-".repeat(20000));
    let err = generate_str(&with_line(12, &deep), "m.rs").expect_err("too deep");
    assert!(err.to_string().starts_with("m.rs:12:"), "{err}");
    assert!(
        err.message().contains("nested deeper than 4096 levels"),
        "{err}"
    );
}

#[test]
fn blow_up_is_an_error_within_the_node_budget() {
    let src = with_line(
        16,
        "    fn big = lie_derivative((a * b).sin() / (1.0 + a.exp()), 40);",
    );
    let err = generate_str_with(&src, "m.rs", node_limit(20_000)).expect_err("must blow up");
    assert_eq!(
        err.to_string(),
        "m.rs:16:8: deriving `big` needs more than 20000 expression nodes, the size limit of \
         one generation (about 150 bytes a node); raise it with `dynsurf generate --node-limit N` \
         or `Options::node_limit`"
    );
    // The budget is its own kind of error, with the item and the limit as values.
    let dynsurf_codegen::Error::NodeLimit {
        line,
        column,
        what,
        limit,
        ..
    } = &err
    else {
        panic!("not a node-limit error: {err:?}");
    };
    assert_eq!(
        (*line, *column, what.as_str(), *limit),
        (16, 8, "deriving `big`", 20_000)
    );
    assert!(err.is_bad_input());
    assert_eq!(err.position(), Some((16, 8)));
    assert!(
        err.message()
            .starts_with("deriving `big` needs more than 20000")
    );
}

#[test]
fn derive_all_leaves_the_graph_as_it_was_when_a_function_fails() {
    // `jac` derives (adding nodes), then `f_g` fails: the graph is the parsed model's again,
    // and deriving a valid spec from it afterwards gives the same functions as a fresh one.
    let src = with_line(12, "    der b = -k * a.sin();");
    let src = appended(
        &src.replace(
            "fn f_g = ",
            "fn jac = jacobian(vector_field, [x, u]);\n    fn f_g = ",
        ),
        "",
    );
    let mut spec = dynsurf_codegen::parse_str(&src, "m.rs").expect("parses");
    let before = spec.graph.len();
    let err = dynsurf_codegen::derive::derive_all(&mut spec).expect_err("no relative degree");
    assert!(err.message.contains("has no relative degree"), "{err}");
    assert_eq!(spec.graph.len(), before);
    // The graph still answers for every node it had: the failed function's nodes are gone
    // from its index too, so asking for them again makes them afresh in order.
    spec.functions.retain(|f| f.name == "jac");
    let mut fresh = dynsurf_codegen::parse_str(&src, "m.rs").expect("parses");
    fresh.functions.retain(|f| f.name == "jac");
    let again = dynsurf_codegen::derive::derive_all(&mut spec).expect("jac derives");
    let once = dynsurf_codegen::derive::derive_all(&mut fresh).expect("jac derives");
    assert_eq!(again, once);
    assert_eq!(spec.graph.len(), fresh.graph.len());
}

#[test]
fn a_lie_derivative_of_order_100000_is_refused_up_front() {
    check(
        &with_line(16, "    fn big = lie_derivative(a, 100000);"),
        "m.rs:16:32: the order of a Lie derivative is at most 100 (got 100000): each order \
         differentiates the whole previous one",
    );
    // The limit itself is accepted.
    let src = BASE.replace(
        "    fn f_g = io_linearization([y], [2]);",
        "    fn f_g = io_linearization([y], [2]);\n    fn deep = lie_derivative(w, 100);",
    );
    let g = generate_str(&src, "m.rs").expect("order 100");
    assert!(g.code.contains("pub fn deep("));
}

/// A model of `n` states `s0..`, each `der si = s(i+1) * si + w`, with `function` last.
fn wide(n: usize, function: &str) -> String {
    let mut src =
        String::from("model! {\n    name = wide;\n    /// w\n    input w: \"1\" = 0.0;\n");
    for i in 0..n {
        src.push_str(&format!("    /// s{i}\n    state s{i}: \"1\" = 0.0;\n"));
    }
    for i in 0..n {
        src.push_str(&format!("    der s{i} = s{} * s{i} + w;\n", (i + 1) % n));
    }
    src.push_str(&format!("    /// f\n{function}\n}}\n"));
    src
}

/// The message of a function of `entries` entries past the entry limit `limit`.
fn entry_limit(line: usize, function: &str, entries: usize, limit: usize) -> String {
    format!(
        "m.rs:{line}:8: `{function}` would have {entries} entries, more than the {limit} of one \
         generated function (its code holds every entry, and generating it takes about \
         500 bytes of memory an entry); raise the limit with `dynsurf generate \
         --max-entries N` or `Options::max_entries`"
    )
}

#[test]
fn a_jacobian_or_hessian_past_the_entry_limit_is_refused_before_deriving() {
    let n = 10;
    let line = 4 + 2 * n + n + 2;
    let limit = |max_entries| Options {
        max_entries,
        ..Options::default()
    };
    let jac = wide(n, "    fn jac = jacobian(vector_field, [x, u]);");
    let hess = wide(n, "    fn hess = hessian(s0, [x]);");
    let err = generate_str_with(&jac, "m.rs", limit(109)).expect_err("10 x 11 > 109");
    assert_eq!(err.to_string(), entry_limit(line, "jac", 110, 109));
    // The limit and what hit it are values of the error too.
    let dynsurf_codegen::Error::EntryLimit {
        function,
        entries,
        limit: max,
        ..
    } = &err
    else {
        panic!("not an entry-limit error: {err:?}");
    };
    assert_eq!((function.as_str(), *entries, *max), ("jac", 110, 109));
    assert!(err.is_bad_input());
    assert_eq!(err.position(), Some((line, 8)));
    assert!(err.message().starts_with("`jac` would have 110 entries"));
    let err = generate_str_with(&hess, "m.rs", limit(99)).expect_err("10 x 10 > 99");
    assert_eq!(err.to_string(), entry_limit(line, "hess", 100, 99));
    // At the limit they generate.
    for (src, max) in [(&jac, 110), (&hess, 100)] {
        let g = generate_str_with(src, "m.rs", limit(max)).expect("within the limit");
        assert_eq!(g.functions.len(), 1);
    }
}

#[test]
fn the_default_entry_limit_is_a_4096_by_4096_function() {
    assert_eq!(
        dynsurf_codegen::derive::DEFAULT_MAX_ENTRIES,
        4096 * 4096,
        "the docs and the --max-entries help name this figure"
    );
    // A 4097-state Hessian is refused before anything is derived (so this is quick); the
    // limit is raised with the option.
    let n = 4097;
    let line = 4 + 2 * n + n + 2;
    check(
        &wide(n, "    fn hess = hessian(s0, [x]);"),
        &entry_limit(line, "hess", n * n, 4096 * 4096),
    );
}

#[test]
fn past_the_node_budget_the_placeholders_are_not_taken_for_a_division_by_zero() {
    // Past the budget the graph returns 0 for every new node; `k * a.sin()` is one of them
    // here, and must not be reported as a divisor of 0.
    let src = with_line(12, "    der b = w / (k * a.sin()) + w;");
    for limit in [0, 4, 8] {
        let err = generate_str_with(&src, "m.rs", node_limit(limit)).expect_err("over the budget");
        assert_eq!(
            err.to_string(),
            format!(
                "m.rs:1:1: the model needs more than {limit} expression nodes, the size limit of \
                 one generation (about 150 bytes a node); raise it with `dynsurf generate \
                 --node-limit N` or `Options::node_limit`"
            )
        );
    }
}

#[test]
fn model_errors_are_bad_input_and_internal_errors_are_not() {
    let err = generate_str(&with_line(11, "    der a = c;"), "m.rs").expect_err("unknown");
    assert!(err.is_bad_input());
    assert!(!dynsurf_codegen::Error::Internal("unparsable output".into()).is_bad_input());
}

#[test]
fn a_division_by_a_literal_zero_is_an_error() {
    check(
        &with_line(12, "    der b = -k * a.sin() / 0.0 + w;"),
        "m.rs:12:26: division by zero: the divisor is the constant 0, so this is never finite",
    );
    // Also when the zero is folded from other constants.
    check(
        &with_line(12, "    der b = (a + w) / (2.0 - 2.0);"),
        "m.rs:12:21: division by zero: the divisor is the constant 0, so this is never finite",
    );
}

#[test]
fn ln_and_sqrt_of_a_negative_constant_are_errors() {
    check(
        &with_line(12, "    der b = -k * (-2.0).ln() + w;"),
        "m.rs:12:25: `ln` of the constant -2 is NaN: this expression is never finite",
    );
    check(
        &with_line(12, "    der b = -k * a + (1.0 - 5.0).sqrt() + w;"),
        "m.rs:12:34: `sqrt` of the constant -4 is NaN: this expression is never finite",
    );
    check(
        &with_line(12, "    der b = -k * a + 0.0.ln() + w;"),
        "m.rs:12:26: `ln` of the constant 0 is -inf: this expression is never finite",
    );
    check(
        &with_line(12, "    der b = 1e300 * 1e300 * a + w;"),
        "m.rs:12:19: 1e300 * 1e300 is inf: this expression is never finite",
    );
}

#[test]
fn missing_name_and_empty_file() {
    check(
        "model! { state a: \"1\" = 0.0; der a = a; }",
        "m.rs:1:1: the model has no `name = ...;` declaration",
    );
    check("", "m.rs:1:1: no `model! { ... }` invocation in this file");
}

#[test]
fn nominal_outside_range() {
    check(
        &with_line(4, r#"    state a: "1" = 5.0 in 0.0..1.0;"#),
        "m.rs:4:24: the nominal value 5 of `a` lies outside its range 0..1",
    );
}

#[test]
fn unknown_derivation() {
    check(
        &with_line(16, "    fn f_g = taylor([y], [2]);"),
        "m.rs:16:14: unknown derivation `taylor` (known: vector_field, jacobian, gradient, hessian, lie_derivative, io_linearization, appendix_route)",
    );
}

#[test]
fn reserved_and_emitter_names() {
    check(
        &with_line(8, r#"    param x: "1" = 0.0;"#),
        "m.rs:8:11: `x` is reserved: it stands for all states or all inputs",
    );
    check(
        &with_line(16, "    fn FUNCTIONS = vector_field();"),
        "m.rs:16:8: the name `FUNCTIONS` is taken by an item the generator emits",
    );
}

/// Every item of either output is reserved: the Rust items, the arguments of the function
/// table's closures, the C functions and tables, Rust 2024's `gen`, C keywords and macros.
#[test]
fn every_emitted_identifier_is_reserved_with_its_position() {
    for item in dynsurf_codegen::names::RUST_ITEMS {
        if item == "x" || item == "u" {
            continue;
        }
        check(
            &with_line(16, &format!("    fn {item} = vector_field();")),
            &format!("m.rs:16:8: the name `{item}` is taken by an item the generator emits"),
        );
    }
    for item in dynsurf_codegen::names::C_ITEMS {
        check(
            &with_line(16, &format!("    fn {item} = vector_field();")),
            &format!(
                "m.rs:16:8: the name `{item}` is taken by an item the generator emits (`chain_{item}` in C)"
            ),
        );
    }
    check(
        &with_line(16, "    fn gen = vector_field();"),
        "m.rs:16:8: the function name `gen` is a keyword of Rust 2024",
    );
    check(
        &with_line(
            16,
            "    fn f_g = io_linearization([y], [2]); fn f_g_transform = vector_field();",
        ),
        "m.rs:16:45: the name `f_g_transform` is taken by `f_g_transform`, the transform of `f_g` (line 16)",
    );
    check(
        &with_line(
            16,
            "    fn f_g_transform = vector_field(); fn f_g = io_linearization([y], [2]);",
        ),
        "m.rs:16:43: `f_g_transform`, the transform of `f_g`, is taken by the function `f_g_transform` (line 16)",
    );
    check(
        &with_line(
            16,
            "    fn f_g = io_linearization([y], [2]); fn F_G = vector_field();",
        ),
        "m.rs:16:45: the name `F_G` differs from the function `f_g` (line 16) only in case, which the C output's upper-case macros cannot tell apart",
    );
    for (param, why) in [
        ("int", "is a C keyword or a macro of <math.h>"),
        ("NAN", "is a C keyword or a macro of <math.h>"),
        (
            "CHAIN_NX",
            "starts with `CHAIN_`, the prefix of the C output's macros",
        ),
        ("gen", "is a keyword of Rust 2024"),
    ] {
        check(
            &with_line(10, &format!(r#"    param {param}: "1" = 2.0;"#)),
            &format!("m.rs:10:11: the parameter name `{param}` {why}"),
        );
    }
    check(
        &with_line(10, r#"    param r#type: "1" = 2.0;"#),
        "m.rs:10:11: the name `r#type` is a raw identifier, which the generated code cannot use",
    );
    check(
        &with_line(2, "    name = __m;"),
        "m.rs:2:12: the model name `__m` is reserved to the C implementation (`__` or `_` and a capital)",
    );
}

#[test]
fn unreadable_file() {
    let err = dynsurf_codegen::generate_file("/nonexistent/model.rs").expect_err("missing");
    assert!(
        err.to_string()
            .starts_with("/nonexistent/model.rs: cannot read the model file:"),
        "{err}"
    );
}

#[test]
fn brackets_behind_a_quote_in_a_char_literal_or_comment_still_count() {
    // The bracket count once skipped from a `"` inside '"' or /* " */ to the next `"`, so the
    // brackets after it reached syn uncounted and overflowed its stack.
    let deep = |prefix: &str| {
        format!(
            "    der b = {prefix}{}a{} + w;",
            "(".repeat(100_000),
            ")".repeat(100_000)
        )
    };
    check(
        &with_line(12, &deep("'\"' + ")),
        "m.rs:12:274: brackets nested deeper than 256 levels",
    );
    check(
        &with_line(12, &deep("/* \" */ ")),
        "m.rs:12:276: brackets nested deeper than 256 levels",
    );
    check(
        &with_line(12, &deep("r\"\\\" + ")),
        "m.rs:12:275: brackets nested deeper than 256 levels",
    );
}

#[test]
fn prefix_operators_and_generics_without_brackets_are_bounded() {
    // syn recurses once per prefix operator, keyword, `=` and generic `<`: 100 000 of them
    // overflowed its stack before any bracket was counted.
    let n = 100_000;
    check(
        &with_line(12, &format!("    der b = {}a + w;", "-".repeat(n))),
        "m.rs:12:4107: operators nested deeper than 4096 levels",
    );
    check(
        &with_line(12, &format!("    der b = {}a;", "return ".repeat(n))),
        "m.rs:12:28671: operators nested deeper than 4096 levels",
    );
    check(
        &with_line(12, &format!("    der b = {}a;", "a = ".repeat(n))),
        "m.rs:12:16391: operators nested deeper than 4096 levels",
    );
    check(
        &with_line(12, &format!("    der b = {}a;", "|| ".repeat(n))),
        "m.rs:12:6154: operators nested deeper than 4096 levels",
    );
    check(
        &with_line(
            12,
            &format!("    der b = a as {}f64{};", "V<".repeat(n), ">".repeat(n)),
        ),
        "m.rs:12:1041: operators nested deeper than 4096 levels",
    );
    check(
        &with_line(12, &format!("    der b = a as {}f64;", "&'a ".repeat(n))),
        "m.rs:12:16390: operators nested deeper than 4096 levels",
    );
}

#[test]
fn errors_in_huge_flat_expressions_do_not_print_them() {
    // A sum is parsed in a loop, but placing the error once printed the whole expression,
    // recursively: a million terms overflowed the stack (tests/hostile.rs, ignored by
    // default, runs that size). Here, the positions.
    let sum = "a + ".repeat(20_000);
    check(
        &with_line(12, &format!("    der b = {sum}a;")),
        "m.rs:12:13: expression nested deeper than 4096 levels",
    );
    check(
        &with_line(12, &format!("    der b = {sum}a .. b;")),
        "m.rs:12:13: unsupported construct (range): the model language has numbers, names, + - * /, unary minus, function calls and if/else",
    );
    check(
        &with_line(
            16,
            &format!("    fn f_g = io_linearization([{sum}a], [2]);"),
        ),
        "m.rs:16:32: expected the name of a declared output",
    );
    check(
        &format!("fn f() {{ {sum}a }}\n{BASE}"),
        "m.rs:1:1: a model file holds only a `model! { ... }` invocation",
    );
}

#[test]
fn huge_integer_exponents_do_not_overflow() {
    // x^m * x^n = x^(m+n) overflowed i32, and x^(-65536 * 32768) = x^i32::MIN overflowed when
    // differentiated and emitted.
    check(
        &format!(
            "{}\n    fn f_g = io_linearization([y], [3]);\n}}",
            with_line(
                12,
                "    der b = -k * a.sin() + w + a.powi(2000000000) * a.powi(2000000000);"
            )
            .lines()
            .take(15)
            .collect::<Vec<_>>()
            .join("\n")
        ),
        "m.rs:16:37: output `y` has relative degree 2, not 3 as the spec asks",
    );
    let src = with_line(
        12,
        "    der b = -k * a.sin() + w + a.powi(-65536).powi(32768) + b.powi(-2147483647);",
    );
    let g = generate_str(&src, "m.rs").expect("valid");
    assert!(g.code.contains("pub fn f_g("));
    // With x^2 at hand, x^n was scheduled as x^2 x^(n-2), recursively: n/2 levels deep.
    let src = with_line(
        12,
        "    der b = -k * a.sin() + w + a.powi(2) * b + a.powi(2147483647);",
    );
    let g = generate_str(&src, "m.rs").expect("valid");
    assert!(g.code.contains("pub fn f_g("));
}

#[test]
fn like_terms_whose_coefficients_overflow_stay_apart() {
    // MAX a + MAX a was collected into inf * a, and the emitter cannot print inf.
    let src = with_line(
        12,
        "    der b = -k * a.sin() + w + 1.7976931348623157e308 * a + 1.7976931348623157e308 * a;",
    );
    let g = generate_str(&src, "m.rs").expect("valid");
    assert!(g.code.contains("pub fn f_g("));
    assert!(g.code.contains("1.7976931348623157e308"), "{}", g.code);
}

#[test]
fn a_let_that_refers_to_itself_or_to_a_later_let() {
    check(
        &appended(BASE, "let q = q + a;"),
        "m.rs:18:13: `q` is used in its own definition: a `let` cannot refer to itself",
    );
    check(
        &appended(BASE, "let q = r + a;\n    let r = q * 2.0;"),
        "m.rs:18:13: `r` is used before its `let` at line 19 (intermediates are defined in order)",
    );
}

#[test]
fn outputs_may_be_named_in_the_functions_expressions() {
    let src = with_line(
        16,
        "    fn g = gradient(y * y, [a, b]); fn l = lie_derivative(y, 2); fn j = jacobian([y], [a]);",
    );
    let g = generate_str(&src, "m.rs").expect("valid");
    assert!(
        g.code
            .contains("pub fn g(x: &[f64; NX], p: &Params) -> [f64; 2]")
    );
    check(
        &with_line(16, "    fn g = gradient(a, [y]);"),
        "m.rs:16:25: `y` is an output; differentiate with respect to states, inputs or parameters",
    );
}

#[test]
fn derivations_of_one_expression_do_not_take_vector_field() {
    for f in ["hessian", "gradient"] {
        check(
            &with_line(16, &format!("    fn h = {f}(vector_field, [a, b]);")),
            &format!(
                "m.rs:16:{}: `{f}` takes one expression, like `der(V)`, not `vector_field` (whose derivatives are `jacobian(vector_field, [x, u])`)",
                13 + f.len()
            ),
        );
    }
}

#[test]
fn a_double_star_suggests_powi() {
    check(
        &with_line(11, "    der a = b**2;"),
        "m.rs:11:14: `**` is not an operator: write `a.powi(2)` for an integer power, `a.powf(b)` otherwise",
    );
}

#[test]
fn inclusive_ranges_are_envelopes_like_half_open_ones() {
    let a = generate_str(
        &with_line(4, r#"    state a: "1" = 0.0 in -0.5..=2.0;"#),
        "m.rs",
    )
    .expect("valid");
    let b = generate_str(
        &with_line(4, r#"    state a: "1" = 0.0 in -0.5..2.0;"#),
        "m.rs",
    )
    .expect("valid");
    assert_eq!(a.model.states[0].range, Some((-0.5, 2.0)));
    assert_eq!(a.code, b.code);
}

#[test]
fn constants_derived_parameters_and_helpers() {
    check(
        &with_line(9, "    const g0 = 2.0 * k;"),
        "m.rs:9:11: the value of `const g0` is not a finite constant: a constant is made of numbers, other constants, `pi` and `e`",
    );
    check(
        &with_line(10, r#"    param k: "1" = 2.0 * a;"#),
        "m.rs:10:11: the derived parameter `k` depends on `a`: a parameter is defined from parameters and constants",
    );
    check(
        &with_line(9, "    fn sin(t) = t;"),
        "m.rs:9:8: `sin` is a built-in function; a helper needs another name",
    );
    check(
        &with_line(9, "    fn h(t, t) = t;"),
        "m.rs:9:13: the helper `h` has two parameters named `t`",
    );
    check(
        &appended(&with_line(11, "    der a = sq(b, a);"), "fn sq(t) = t * t;"),
        "m.rs:11:13: the helper `sq` takes 1 argument (counting the receiver of a method call), got 2",
    );
    check(
        &appended(&with_line(11, "    der a = h(b);"), "fn h(t) = t * h(t);"),
        "m.rs:18:19: the helper `h` calls itself, which cannot be expanded",
    );
    check(
        &appended(&with_line(11, "    der a = h(b);"), "fn h(t) = t * a;"),
        "m.rs:18:19: the helper `h` uses `a`: a helper sees its arguments and the model's parameters and constants only",
    );
    check(
        &appended(&with_line(11, "    der a = h(b);"), "fn h(t) = der(a);"),
        "m.rs:18:15: the helper `h` uses `der`: a helper sees its arguments and the model's parameters and constants only",
    );
}

#[test]
fn tables_from_csv_files() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("errors_csv");
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    std::fs::write(
        dir.join("bad.csv"),
        "x, y\n0.0, 1.0\n# a comment\n1.0, one\n",
    )
    .expect("written");
    let path = dir.join("m.rs").display().to_string();
    let at = |decl: &str| {
        generate_str(&with_line(9, &format!("    table t = {decl};")), &path)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert_eq!(
        at(r#"spline(csv("bad.csv"), natural, clamp)"#),
        Err(format!(
            "{path}:9:22: table `t`: bad.csv line 4: `one` is not a finite number"
        ))
    );
    let missing = at(r#"spline(csv("none.csv"), natural, clamp)"#).expect_err("no file");
    let prefix = format!(
        "{path}:9:22: table `t`: cannot read {}: ",
        dir.join("none.csv").display()
    );
    assert!(missing.starts_with(&prefix), "{missing}");
}

#[test]
fn tables() {
    let table = |decl: &str| with_line(9, &format!("    table t = {decl};"));
    check(
        &table("spline([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], natural, clamp)"),
        "m.rs:9:22: table `t`: the knots must increase strictly, and 1.0 follows 1.0",
    );
    check(
        &table("spline([0.0, 1.0], [0.0, 1.0, 2.0], natural, clamp)"),
        "m.rs:9:34: table `t` has 2 knots and 3 values",
    );
    check(
        &table("spline([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], not_a_knot, clamp)"),
        "m.rs:9:22: table `t`: a not-a-knot spline needs 4 knots or more, got 3",
    );
    check(
        &table("spline([0.0, 1.0], [0.0, k], natural, clamp)"),
        "m.rs:9:40: the entries of table `t` are constant expressions",
    );
    check(
        &table("spline([0.0, 1.0], [0.0, 1.0], cubic, clamp)"),
        "m.rs:9:46: expected `natural` or `not_a_knot`",
    );
    check(
        &table("spline([0.0, 1.0], [0.0, 1.0], natural)"),
        "m.rs:9:15: `spline` takes 4 arguments, got 3: a table is `spline([knots], [values], natural or not_a_knot, clamp or extrapolate)` or `spline2([x knots], [y knots], [[values at x_0], ...], natural or not_a_knot, clamp or extrapolate)`, the data inline or `csv(\"file.csv\")` beside the model",
    );
    check(
        &table("spline2([0.0, 1.0], [0.0, 1.0], [[0.0, 1.0], [2.0]], natural, clamp)"),
        "m.rs:9:60: table `t`: a row has 1 value for 2 y knots",
    );
    check(
        &appended(
            &with_line(11, "    der a = t(b, a);"),
            "table t = spline([0.0, 1.0], [0.0, 1.0], natural, clamp);",
        ),
        "m.rs:11:13: the table `t` takes 1 argument (counting the receiver of a method call), got 2",
    );
}

#[test]
fn nominal_values_and_envelopes_are_constant_expressions() {
    let g = generate_str(
        &appended(
            &with_line(4, r#"    state a: "1" = a0 in -2.0 * a0..=pi * a0;"#),
            "const a0 = 0.25;",
        ),
        "m.rs",
    )
    .expect("valid");
    assert_eq!(g.model.states[0].nominal, 0.25);
    assert_eq!(
        g.model.states[0].range,
        Some((-0.5, std::f64::consts::PI * 0.25))
    );
    check(
        &with_line(4, r#"    state a: "1" = 2.0 * k;"#),
        "m.rs:4:20: the nominal value of `a` is not a constant: write numbers, constants, `pi` and `e`",
    );
    check(
        &with_line(4, r#"    state a: "1" = 0.0 in 1.0..-1.0;"#),
        "m.rs:4:24: the range of `a` must have lo < hi, got 1..-1",
    );
    check(
        &with_line(4, r#"    state a: "1" = 0.0 in 1.0;"#),
        "m.rs:4:24: expected the envelope of `a` after `in`: `lo..hi` or `lo..=hi`",
    );
}

#[test]
fn linear_systems() {
    check(
        &with_line(
            4,
            r#"    state a: "1" = 0.0 in -1.0..1.0; let [p, q] = solve([[a, 1.0], [1.0, 1.0]], [1.0, b]);"#,
        ),
        "m.rs:4:51: the determinant of this system must keep its sign in the envelope: it is -1 at the nominal point and 0 at a = 1",
    );
    check(
        &appended(BASE, "let [p, q] = solve([[a, 1.0]], [1.0, b]);"),
        "m.rs:18:24: `solve` for 2 unknowns takes a 2 x 2 matrix (2 or 3 unknowns): a list of intermediates is `let [a, b] = solve([[m11, m12], [m21, m22]], [b1, b2]);` (2 or 3 unknowns)",
    );
    check(
        &appended(BASE, "let [p, q] = solve([[a, 1.0], [1.0, 2.0]], [1.0]);"),
        "m.rs:18:48: the right-hand side of `solve` is a list of 2 entries",
    );
    check(
        &appended(
            BASE,
            "let [p, q] = inverse([[a, 1.0], [1.0, 2.0]], [1.0, b]);",
        ),
        "m.rs:18:18: a list of intermediates is `let [a, b] = solve([[m11, m12], [m21, m22]], [b1, b2]);` (2 or 3 unknowns)",
    );
}

#[test]
fn the_default_node_budget_grows_with_the_entries_of_the_functions() {
    use dynsurf_codegen::{DEFAULT_NODE_LIMIT, NODES_PER_ENTRY};
    let n = 10;
    let src = wide(
        n,
        "    fn field = vector_field();\n    fn jac = jacobian(vector_field, [x, u]);\n    \
         fn hess = hessian(s0, [x]);\n    fn grad = gradient(s0, [x]);",
    );
    let spec = dynsurf_codegen::parse_str(&src, "m.rs").expect("parses");
    let entries = n + n * (n + 1) + n * n + n;
    assert_eq!(
        spec.graph.limit(),
        DEFAULT_NODE_LIMIT + NODES_PER_ENTRY * entries
    );
    // A limit set is the limit, whatever the model.
    let g = generate_str_with(&src, "m.rs", node_limit(5000)).expect("fits");
    assert_eq!(g.model.graph.limit(), 5000);
    let err = generate_str_with(&src, "m.rs", node_limit(20)).expect_err("too small");
    assert!(
        err.message()
            .contains("needs more than 20 expression nodes")
    );
}
