//! `dynsurf generate`: the files it writes for each language.

mod common;
use std::path::Path;

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../generated/models/winged_cone.rs"
);

use common::{dynsurf, scratch as dir};

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn c_writes_the_source_and_the_header_beside_it() {
    let d = dir("generate_c");
    for out in ["wc.c", "stem"] {
        let target = d.join(out);
        let o = dynsurf(&[
            "generate",
            MODEL,
            "--lang",
            "c",
            "-o",
            &target.to_string_lossy(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stem = out.trim_end_matches(".c");
        let (c, h) = (d.join(format!("{stem}.c")), d.join(format!("{stem}.h")));
        let expected = dynsurf_codegen::generate_c_file(
            MODEL,
            &dynsurf_codegen::COptions {
                header_name: Some(format!("{stem}.h")),
                ..Default::default()
            },
        )
        .expect("generate");
        assert_eq!(read(&c), expected.source);
        assert_eq!(read(&h), expected.header);
        assert!(read(&c).contains(&format!("#include \"{stem}.h\"")));
    }
}

#[test]
fn f32_writes_float_code_and_is_refused_for_rust() {
    let d = dir("generate_f32");
    let target = d.join("wc.c");
    let o = dynsurf(&[
        "generate",
        MODEL,
        "--lang",
        "c",
        "--float",
        "f32",
        "-o",
        &target.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(read(&d.join("wc.h")).contains(
        "void winged_cone_f_g(const float *x, const winged_cone_params *p, float *f, float *G);"
    ));
    let rs = d.join("wc.rs");
    let o = dynsurf(&[
        "generate",
        MODEL,
        "--float",
        "f32",
        "-o",
        &rs.to_string_lossy(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--float f32 is for --lang c only"));
    assert!(!rs.exists());
}

#[test]
fn rust_is_the_default() {
    let d = dir("generate_rust");
    let rs = d.join("wc.rs");
    let o = dynsurf(&["generate", MODEL, "-o", &rs.to_string_lossy()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let expected = dynsurf_codegen::generate_file(MODEL)
        .expect("generate")
        .code;
    assert_eq!(read(&rs), expected);
}

#[test]
fn the_limits_are_flags_and_their_errors_say_how_to_raise_them() {
    let d = dir("generate_limits");
    let rs = d.join("wc.rs");
    let out = rs.to_string_lossy();
    // `dynamics_jacobian` (line 96) is 7 x 9 = 63 entries.
    let o = dynsurf(&["generate", MODEL, "--max-entries", "62", "-o", &out]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        format!(
            "error: {MODEL}:96:8: `dynamics_jacobian` would have 63 entries, more than the 62 of \
             one generated function (its code holds every entry, and generating it takes about \
             500 bytes of memory an entry); raise the limit with `dynsurf generate --max-entries \
             N` or `Options::max_entries`\n"
        )
    );
    assert!(!rs.exists(), "nothing is written on an error");
    let o = dynsurf(&["generate", MODEL, "--max-entries", "63", "-o", &out]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_file(&rs).expect("written");
    let o = dynsurf(&["generate", MODEL, "--node-limit", "100", "-o", &out]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with(&format!("error: {MODEL}:")) && err.ends_with(
            " needs more than 100 expression nodes, the size limit of one generation (about 150 \
             bytes a node); raise it with `dynsurf generate --node-limit N` or \
             `Options::node_limit`\n"
        ),
        "{err}"
    );
    assert!(!rs.exists(), "nothing is written on an error");
}
