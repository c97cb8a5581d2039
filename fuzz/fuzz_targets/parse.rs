//! Any bytes through the parser and the generator: a model error or generated code, never a
//! panic (which the generator reports as an "internal error") or a crash.
#![no_main]

use dynsurf_codegen::{Error, Options, generate_str_with};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let options = Options {
        node_limit: Some(20_000),
        ..Options::default()
    };
    match generate_str_with(src, "fuzz.rs", options) {
        Ok(_) => {}
        Err(Error::Model {
            line,
            column,
            message,
            ..
        }) => {
            assert!(!message.starts_with("internal error"), "{message}");
            assert!(!message.is_empty());
            assert!(line >= 1 && column >= 1);
            assert!(line <= src.lines().count() + 1, "line {line}: {message}");
        }
        Err(Error::NodeLimit { line, column, .. } | Error::EntryLimit { line, column, .. }) => {
            assert!(line >= 1 && column >= 1);
            assert!(line <= src.lines().count() + 1, "line {line}");
        }
        Err(e) => panic!("not a model error: {e}"),
    }
});
