//! The committed copy of the emitted winged-cone code must match what the build emits, so
//! every change to the derivatives shows in review.
//!
//! To refresh it after an intended change: `DYNSURF_BLESS=1 cargo test -p dynsurf-generated --test golden`.

const EMITTED: &str = include_str!(concat!(env!("OUT_DIR"), "/winged_cone.rs"));
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/golden/winged_cone.rs");

#[test]
fn golden_copy_is_fresh() {
    let committed = std::fs::read_to_string(GOLDEN).unwrap_or_default();
    if committed == EMITTED {
        return;
    }
    if std::env::var_os("DYNSURF_BLESS").is_some() {
        std::fs::write(GOLDEN, EMITTED).expect("write the golden copy");
        return;
    }
    let first = committed
        .lines()
        .zip(EMITTED.lines())
        .position(|(a, b)| a != b)
        .unwrap_or(committed.lines().count().min(EMITTED.lines().count()));
    panic!(
        "generated/golden/winged_cone.rs is stale (first difference at line {}).\n\
         Review the change, then refresh it with:\n    \
         DYNSURF_BLESS=1 cargo test -p dynsurf-generated --test golden",
        first + 1
    );
}
