//! The comparison tables in docs/gains.md are the code's output.

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/gains.md");
const BEGIN: &str = "<!-- tables:begin -->\n";
const END: &str = "<!-- tables:end -->";

#[test]
fn docs_tables_are_current() {
    let doc = std::fs::read_to_string(DOC).expect("docs/gains.md");
    let tables = dynsurf_verify::gains::comparison_tables().expect("solver");
    let start = doc.find(BEGIN).expect("tables:begin marker") + BEGIN.len();
    let end = doc.find(END).expect("tables:end marker");
    if doc[start..end] != tables {
        if std::env::var_os("DYNSURF_UPDATE_DOCS").is_some() {
            let updated = format!("{}{}{}", &doc[..start], tables, &doc[end..]);
            std::fs::write(DOC, updated).expect("rewrite docs/gains.md");
        } else {
            panic!(
                "docs/gains.md tables are stale; rerun with DYNSURF_UPDATE_DOCS=1. Now:\n{tables}"
            );
        }
    }
}
