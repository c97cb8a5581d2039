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

/// The operations of an expression, counted from the program text itself (of a piecewise
/// expression, the dearer branch).
fn count(e: &dynsurf_codegen::program::Ex) -> dynsurf_codegen::OpCount {
    use dynsurf_codegen::program::Ex;
    let mut n = dynsurf_codegen::OpCount::default();
    let mut add = |a: dynsurf_codegen::OpCount| {
        n.add += a.add;
        n.mul += a.mul;
        n.div += a.div;
        n.neg += a.neg;
        n.call += a.call;
        n.cmp += a.cmp;
    };
    match e {
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            add(count(a));
            add(count(b));
        }
        Ex::Neg(a) | Ex::Call(_, a) => add(count(a)),
        Ex::Select(_, parts) => {
            add(count(&parts[0]));
            add(count(&parts[1]));
            let (t, o) = (count(&parts[2]), count(&parts[3]));
            add(if t.total() >= o.total() { t } else { o });
        }
    }
    match e {
        Ex::Add(..) | Ex::Sub(..) => n.add += 1,
        Ex::Mul(..) => n.mul += 1,
        Ex::Div(..) => n.div += 1,
        Ex::Neg(_) => n.neg += 1,
        Ex::Call(..) | Ex::Call2(..) => n.call += 1,
        Ex::Select(..) => n.cmp += 1,
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) => {}
    }
    n
}

#[test]
fn the_header_counts_are_the_operations_the_programs_execute() {
    use dynsurf_codegen::compile::compile_function;
    use dynsurf_codegen::program::Stmt;
    let g = dynsurf_codegen::generate_file(MODEL).expect("model generates");
    for (f, ops) in g.functions.iter().zip(&g.operations) {
        let p = compile_function(&g.model.graph, f);
        let mut total = 0;
        for s in &p.stmts {
            total += match s {
                Stmt::Let(_, e) => count(e).total(),
                Stmt::SinCos(_, _, e) => 1 + count(e).total(),
            };
        }
        total += p.outputs.iter().map(|e| count(e).total()).sum::<usize>();
        assert_eq!(total, ops.total(), "{}", f.name);
        assert_eq!(p.ops, *ops, "{}", f.name);
    }
}

#[test]
fn f_and_g_take_fewer_operations_than_before_sign_folding() {
    let g = dynsurf_codegen::generate_file(MODEL).expect("model generates");
    let at = g.functions.iter().position(|f| f.name == "f_g");
    let ops = at.map(|i| g.operations[i].total());
    assert!(
        // 290 before negations were folded: 288 on the model without the pitching-moment
        // bias dC_M (CasADi 3.8.2 on that model: 363), whose term costs 2 (289 after); 288
        // once a temporary takes a sign together with the products it is a factor of.
        ops.is_some_and(|n| n < 289),
        "f_g takes {ops:?} operations"
    );
}
