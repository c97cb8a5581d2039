//! The examples of `docs/model-language.md` generate, so the page stays true.

const PAGE: &str = include_str!("../../docs/model-language.md");

/// Every ```` ```rust ```` block of the page.
fn examples() -> Vec<&'static str> {
    let mut out = Vec::new();
    let mut rest = PAGE;
    while let Some(i) = rest.find("```rust\n") {
        let start = i + "```rust\n".len();
        let len = rest[start..].find("```").expect("its end");
        out.push(&rest[start..start + len]);
        rest = &rest[start + len + 3..];
    }
    out
}

#[test]
fn the_model_language_examples_generate() {
    let examples = examples();
    assert_eq!(examples.len(), 4);
    let generate = |src| {
        dynsurf_codegen::generate_str(src, "model-language.md")
            .expect("the documented example is a valid model")
    };
    let g = generate(examples[0]);
    assert_eq!(g.model.name, "pendulum");
    let names: Vec<&str> = g.functions.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["f_g", "f_g_transform"]);

    let g = generate(examples[1]);
    assert_eq!(g.model.name, "fall");
    let params: Vec<&str> = g.model.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        params,
        ["mass", "rho0", "V0", "cd_a"],
        "qbar_ref is derived"
    );
    // v' = (T - cd_a 0.5 rho0 v^2 / qbar_ref) / m - g0 sin(gamma) at the nominal point.
    let at = g.model.nominal_point();
    let v = dynsurf_codegen::eval::evaluate(&g.model.graph, &g.model.field, &at);
    let (speed, gamma) = (10.0f64, -0.5f64);
    let qbar_ref = 0.5 * 1.225 * 50.0 * 50.0;
    let drag = 60.0 * 0.5 * 1.225 * (speed * speed) / qbar_ref;
    let want = (0.0 - drag) / 80.0 - 9.80665 * gamma.sin();
    assert!(
        (v[0] - want).abs() <= 1e-15 * want.abs(),
        "{} vs {want}",
        v[0]
    );
}
