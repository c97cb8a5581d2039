//! The comparison tables in docs/gains.md are the code's output.

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/gains.md");

/// Fails when the block between `<!-- NAME:begin -->` and `<!-- NAME:end -->` differs from
/// `now`; rewrites it instead with `DYNSURF_UPDATE_DOCS=1`.
fn check_block(name: &str, now: &str) {
    let doc = std::fs::read_to_string(DOC).expect("docs/gains.md");
    let begin = format!("<!-- {name}:begin -->\n");
    let end = format!("<!-- {name}:end -->");
    let start = doc.find(&begin).expect("begin marker") + begin.len();
    let stop = doc.find(&end).expect("end marker");
    if doc[start..stop] != *now {
        if std::env::var_os("DYNSURF_UPDATE_DOCS").is_some() {
            let updated = format!("{}{}{}", &doc[..start], now, &doc[stop..]);
            std::fs::write(DOC, updated).expect("rewrite docs/gains.md");
        } else {
            panic!(
                "docs/gains.md block {name} is stale; rerun with DYNSURF_UPDATE_DOCS=1. Now:\n{now}"
            );
        }
    }
}

#[test]
fn docs_tables_are_current() {
    check_block(
        "tables",
        &dynsurf_verify::gains::comparison_tables().expect("solver"),
    );
}

#[test]
fn docs_paper_settings_are_current() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/gains/paper-settings.toml"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(["gains", "--check", file])
        .output()
        .expect("run dynsurf");
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    check_block("paper", &format!("```text\n{text}```\n"));
}
