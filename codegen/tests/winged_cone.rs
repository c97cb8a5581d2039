//! The generator on the project's own model: deterministic output and the operation budget.

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../generated/models/winged_cone.rs"
);

#[test]
fn generating_twice_gives_identical_bytes() {
    let a = dynsurf_codegen::generate_file(MODEL).expect("model generates");
    let b = dynsurf_codegen::generate_file(MODEL).expect("model generates");
    assert_eq!(a.code, b.code);
}

#[test]
fn every_function_of_the_spec_is_emitted_with_its_operation_count() {
    let g = dynsurf_codegen::generate_file(MODEL).expect("model generates");
    let names: Vec<&str> = g.functions.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "dynamics",
            "dynamics_jacobian",
            "w1",
            "omega2",
            "pi1",
            "pi2",
            "f_g",
            "f_g_transform",
            "appendix_f_g"
        ]
    );
    for (f, ops) in g.functions.iter().zip(&g.operations) {
        let line = format!("//   {:<24} {:>5}", f.name, ops.total());
        assert!(g.code.contains(&line), "header lacks `{line}`");
    }
}
