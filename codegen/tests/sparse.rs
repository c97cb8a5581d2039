//! The sparse output on a model small enough to check by hand: the exact pattern of its
//! Jacobian and of its Hessian's upper triangle, as the derivation holds it and as the Rust
//! and C constants print it; the companion's values are the dense program's at the pattern;
//! past the size limit the dense function is the scatter wrapper; the output is
//! deterministic.

use dynsurf_codegen::sparse::{SPARSE_ONLY_ENTRIES, Sparsity, Triangle};

/// a' = b, b' = -k sin a + w, c' = a c (J does not read w: its column is 1); H of a b + c^3
/// over [a, b, c].
const THREE: &str = r#"model! {
    name = three;
    state a: "1" = 0.1;
    state b: "1" = 0.2;
    state c: "1" = 0.3;
    input w: "1" = 0.0;
    param k: "1" = 2.0;
    der a = b;
    der b = -k * a.sin() + w;
    der c = a * c;
    fn jac = jacobian(vector_field, [x, u]);
    fn hess = hessian(a * b + c.powi(3), [x]);
}"#;

fn generated() -> dynsurf_codegen::Generated {
    dynsurf_codegen::generate_str(THREE, "three.rs").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_pattern_of_a_small_model_is_the_one_written_by_hand() {
    let g = generated();
    // J over [a, b, c, w]: (a', b), (b', a), (b', w), (c', a), (c', c); column by column.
    let jac = Sparsity {
        rows: 3,
        cols: 4,
        triangle: Triangle::Full,
        colptr: vec![0, 2, 3, 4, 5],
        rowind: vec![1, 2, 0, 2, 1],
        row: vec![1, 2, 0, 2, 1],
        col: vec![0, 0, 1, 2, 3],
    };
    // H: d2/da db = 1 and d2/dc2 = 6 c; the upper triangle holds (a, b) and (c, c).
    let hess = Sparsity {
        rows: 3,
        cols: 3,
        triangle: Triangle::Upper,
        colptr: vec![0, 0, 1, 2],
        rowind: vec![0, 2],
        row: vec![0, 2],
        col: vec![1, 2],
    };
    assert_eq!(g.functions[0].sparsity.as_ref(), Some(&jac));
    assert_eq!(g.functions[1].sparsity.as_ref(), Some(&hess));
    for line in [
        "pub const JAC_NNZ: usize = 5;",
        "pub const JAC_COLPTR: [usize; 5] = [0, 2, 3, 4, 5];",
        "pub const JAC_ROWIND: [usize; JAC_NNZ] = [1, 2, 0, 2, 1];",
        "pub const JAC_ROWS: [usize; JAC_NNZ] = [1, 2, 0, 2, 1];",
        "pub const JAC_COLS: [usize; JAC_NNZ] = [0, 0, 1, 2, 3];",
        "pub fn jac_sparse(x: &[f64; NX], p: &Params) -> [f64; 5] {",
        "pub const HESS_NNZ: usize = 2;",
        "pub const HESS_COLPTR: [usize; 4] = [0, 0, 1, 2];",
        "pub const HESS_ROWIND: [usize; HESS_NNZ] = [0, 2];",
        "pub const HESS_COLS: [usize; HESS_NNZ] = [1, 2];",
        "pub fn hess_sparse(x: &[f64; NX], p: &Params) -> [f64; 2] {",
    ] {
        assert!(g.code.contains(line), "no `{line}` in\n{}", g.code);
    }
    let c = dynsurf_codegen::generate_c_str(THREE, "three.rs", &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    for line in [
        "#define THREE_JAC_NNZ 5\n",
        "extern const int THREE_JAC_COLPTR[5];\n",
        "extern const int THREE_JAC_ROWIND[THREE_JAC_NNZ];\n",
        "void three_jac_sparse(const double *x, const three_params *p, double *J_nz);\n",
        "#define THREE_HESS_NNZ 2\n",
        "void three_hess_sparse(const double *x, const three_params *p, double *H_nz);\n",
    ] {
        assert!(c.header.contains(line), "no `{line}` in\n{}", c.header);
    }
    for line in [
        "const int THREE_JAC_COLPTR[5] = {\n    0, 2, 3, 4, 5\n};\n",
        "const int THREE_JAC_ROWS[THREE_JAC_NNZ] = {\n    1, 2, 0, 2, 1\n};\n",
        "const int THREE_JAC_COLS[THREE_JAC_NNZ] = {\n    0, 0, 1, 2, 3\n};\n",
        "const int THREE_HESS_ROWIND[THREE_HESS_NNZ] = {\n    0, 2\n};\n",
        // The values: b' = -k sin a + w by a, then w; H[0][1] = 1, H[2][2] = 6 c.
        "    J_nz[4] = 1.0;\n",
        "    H_nz[0] = 1.0;\n",
    ] {
        assert!(c.source.contains(line), "no `{line}` in\n{}", c.source);
    }
}

#[test]
fn the_sparse_values_are_the_dense_program_s_at_the_pattern() {
    let g = generated();
    let model = &g.model;
    let mut at = model.nominal_point();
    at.x = vec![0.7, -0.4, 1.3];
    at.u = vec![0.25];
    for f in &g.functions {
        let s = f
            .sparsity
            .as_ref()
            .unwrap_or_else(|| panic!("{} has no pattern", f.name));
        let dense = dynsurf_codegen::eval::evaluate(&model.graph, &f.blocks[0].nodes, &at);
        for (e, v) in dense.iter().enumerate() {
            let (i, j) = (e / s.cols, e % s.cols);
            let listed = (0..s.nnz()).any(|k| {
                (s.row[k], s.col[k]) == (i, j)
                    || (s.triangle == Triangle::Upper && (s.row[k], s.col[k]) == (j, i))
            });
            assert_eq!(listed, *v != 0.0, "{}[{i}][{j}] = {v}", f.name);
        }
    }
}

#[test]
fn past_the_size_limit_the_dense_function_assigns_only_the_nonzeros() {
    // A chain of `n` states, each driven by its neighbours: J is n x n, tridiagonal.
    let n = 40;
    assert!(n * n > SPARSE_ONLY_ENTRIES);
    let mut src = String::from("model! { name = ring;");
    for i in 0..n {
        src += &format!(" state s{i}: \"1\" = 0.0;");
    }
    for i in 0..n {
        let (l, r) = ((i + n - 1) % n, (i + 1) % n);
        src += &format!(" der s{i} = (s{l} - s{i}).sin() + (s{r} - s{i}).sin();");
    }
    src += " fn jac = jacobian(vector_field, [x]); }";
    let g = dynsurf_codegen::generate_str(&src, "ring.rs").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        g.functions[0].sparsity.as_ref().map(|s| s.nnz()),
        Some(3 * n)
    );
    // The dense function: a zeroed array and one assignment a nonzero, at constant indices.
    let start = g.code.find("pub fn jac(").expect("jac");
    let end = start + g.code[start..].find("\n}\n").expect("its end");
    let jac = &g.code[start..end];
    assert!(
        jac.contains(&format!("    let mut m = [[0.0; {n}]; {n}];\n")),
        "{jac}"
    );
    assert!(
        jac.contains("    m[1][0] = ") && jac.contains(&format!("    m[{}][{}] = ", n - 1, n - 1)),
        "{jac}"
    );
    assert_eq!(jac.matches("\n    m[").count(), 3 * n, "{jac}");
    assert!(jac.ends_with("\n    m"), "{jac}");
    let c = dynsurf_codegen::generate_c_str(&src, "ring.rs", &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let start = c.source.find("void ring_jac(").expect("ring_jac");
    let end = start + c.source[start..].find("\n}\n").expect("its end");
    let jac = &c.source[start..end];
    assert!(
        jac.contains(&format!(
            "    for (int k = 0; k < {}; ++k) {{\n        J[k] = 0.0;\n    }}\n    J[0] = ",
            n * n
        )),
        "{jac}"
    );
    assert_eq!(jac.matches("\n    J[").count(), 3 * n, "{jac}");
    // Deterministic: the same bytes again.
    let again = dynsurf_codegen::generate_str(&src, "ring.rs").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(g.code, again.code);
    let c_again = dynsurf_codegen::generate_c_str(&src, "ring.rs", &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((c.header, c.source), (c_again.header, c_again.source));
}

#[test]
fn a_function_name_taken_by_a_sparse_form_is_an_error() {
    let src = r#"model! { name = m; state a: "1" = 0.0; der a = -a;
        fn jac = jacobian(vector_field, [x]);
        fn jac_sparse = vector_field(); }"#;
    let err = dynsurf_codegen::generate_str(src, "m.rs")
        .map(|_| ())
        .expect_err("a name clash");
    assert_eq!(
        err.to_string(),
        "m.rs:3:12: the name `jac_sparse` is taken by `jac_sparse`, the sparse form of `jac` (line 2)"
    );
}

#[test]
fn a_function_named_like_a_pattern_constant_is_an_error_and_a_lower_case_one_is_not() {
    let src = r#"model! { name = m; state a: "1" = 0.0; der a = -a;
        fn jac = jacobian(vector_field, [x]);
        fn JAC_ROWS = vector_field(); }"#;
    let err = dynsurf_codegen::generate_str(src, "m.rs")
        .map(|_| ())
        .expect_err("a name clash");
    assert_eq!(
        err.to_string(),
        "m.rs:2:12: `JAC_ROWS`, a pattern constant of `jac`, is taken by the function `JAC_ROWS` (line 3)"
    );
    // `jac_rows` is `m_jac_rows` in C, apart from the table `M_JAC_ROWS`; both outputs compile
    // (tests/tests/corpus.rs compiles such a model).
    let ok = src.replace("JAC_ROWS", "jac_rows");
    let c = dynsurf_codegen::generate_c_str(&ok, "m.rs", &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(c.header.contains("extern const int M_JAC_ROWS[M_JAC_NNZ];"));
    assert!(c.header.contains("void m_jac_rows("));
}
