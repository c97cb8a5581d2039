//! The cli reads the user's scenario and spread files and hands the text to the runtime:
//! a missing file is named once, a file that is there but wrong keeps the runtime's message.

use dynsurf::inputs::{self, InputError};
use dynsurf_runtime::{ControlModel, ParameterWords, Scenario, Spread, WINGED_CONE_NX, WingedCone};
use std::path::Path;

fn words() -> ParameterWords {
    WingedCone::parameter_words()
}

#[test]
fn a_missing_spread_file_is_named_once() {
    let err = inputs::spread(
        Path::new("/nonexistent/spread.toml"),
        &Scenario::default(),
        &words(),
    )
    .expect_err("missing");
    assert_eq!(
        err.to_string(),
        "cannot read spread file /nonexistent/spread.toml: No such file or directory (os error 2)"
    );
    // The reason is in the message, so it is not also the error's source.
    assert!(std::error::Error::source(&err).is_none());
}

#[test]
fn a_missing_scenario_lists_the_builtins() {
    let err =
        inputs::scenario::<WingedCone, WINGED_CONE_NX>("no-such-scenario").expect_err("must fail");
    assert!(matches!(err, InputError::NoScenario { .. }), "{err:?}");
    assert!(err.to_string().contains("xu2004-dist-unc"), "{err}");
}

#[test]
fn files_read_here_equal_the_runtime_on_their_text() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime/scenarios");
    let path = Path::new(root).join("example.toml");
    let text = std::fs::read_to_string(&path).expect("example");
    let from_text = Scenario::from_file_text(&text, &path).expect("parses");
    let read = inputs::scenario::<WingedCone, WINGED_CONE_NX>(path.to_str().expect("utf-8"))
        .expect("loads");
    assert_eq!(read, from_text);
    assert_eq!(read.name, "example");

    let spread = Path::new(root).join("stress.toml");
    let text = std::fs::read_to_string(&spread).expect("stress");
    assert_eq!(
        inputs::spread(&spread, &read, &words()).expect("loads"),
        Spread::from_toml(&text, &spread.display().to_string(), &read, &words()).expect("parses")
    );
}

#[test]
fn a_builtin_name_wins_over_a_file() {
    assert_eq!(
        inputs::scenario::<WingedCone, WINGED_CONE_NX>("paper-dist").expect("built-in"),
        Scenario::builtin("paper-dist").expect("built-in")
    );
}

/// A scratch folder of this test process.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dynsurf-inputs-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

#[test]
fn an_uncertainty_key_the_model_lacks_names_the_file_and_the_valid_keys() {
    let dir = scratch("unknown-key");
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[uncertainty]\nk_L = 0.8\nlfit = 0.8\n").expect("write");
    let err = inputs::scenario::<WingedCone, WINGED_CONE_NX>(file.to_str().expect("utf-8"))
        .expect_err("unknown");
    assert!(matches!(err, InputError::Uncertainty { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        format!(
            "invalid scenario file {}: [uncertainty]: `lfit` is not a parameter of model \
             winged_cone (valid keys: {})",
            file.display(),
            words().valid_keys()
        )
    );
    // The older names are aliases of the model's parameters.
    std::fs::write(&file, "[uncertainty]\nlift = 0.8\ndrag = 1.2\n").expect("write");
    let old = inputs::scenario::<WingedCone, WINGED_CONE_NX>(file.to_str().expect("utf-8"))
        .expect("aliases read");
    let new = Scenario::builtin("xu2004-unc").expect("built-in");
    assert_eq!(
        old.uncertainty.resolve(&words()).expect("resolves"),
        new.uncertainty.resolve(&words()).expect("resolves")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_spread_file_in_the_older_words_draws_what_the_model_words_draw() {
    let dir = scratch("old-spread");
    let (old, new) = (dir.join("old.toml"), dir.join("new.toml"));
    std::fs::write(&old, "lift = { distribution = \"fixed\", value = 0.9 }\n").expect("write");
    std::fs::write(&new, "k_L = { distribution = \"fixed\", value = 0.9 }\n").expect("write");
    let s = Scenario::default();
    let old = inputs::spread(&old, &s, &words()).expect("old words");
    assert_eq!(
        old,
        inputs::spread(&new, &s, &words()).expect("model words")
    );
    assert_eq!(old.parameters[0].parameter, "k_L");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "lfit = { distribution = \"fixed\", value = 0.9 }\n").expect("write");
    let err = inputs::spread(&bad, &s, &words()).expect_err("unknown");
    assert_eq!(
        err.to_string(),
        format!(
            "invalid spread file {}: `lfit`: `lfit` is not a parameter of model winged_cone \
             (valid keys: {})",
            bad.display(),
            words().valid_keys()
        )
    );
    let _ = std::fs::remove_dir_all(&dir);
}
