//! `--help`, shell completions and the manual page: what a user finds without the README.

use std::process::Command;

fn dynsurf(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(args)
        .output()
        .expect("dynsurf runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn help_states_the_exit_codes() {
    let (code, text) = dynsurf(&["--help"]);
    assert_eq!(code, Some(0));
    assert!(
        text.contains("Exit codes: 0 success; 1 the job ran and its answer is negative"),
        "{text}"
    );
}

#[test]
fn completions_and_the_manual_cover_every_command() {
    let (code, bash) = dynsurf(&["completions", "bash"]);
    assert_eq!(code, Some(0));
    let (code, man) = dynsurf(&["man"]);
    assert_eq!(code, Some(0));
    assert!(
        man.starts_with(".ie \\n(.g .ds Aq"),
        "{}",
        &man[..80.min(man.len())]
    );
    assert!(man.contains(".TH dynsurf 1"), "{man}");
    for command in [
        "report", "generate", "eval", "gains", "verify", "trim", "simulate", "campaign",
    ] {
        assert!(bash.contains(command), "completions lack {command}");
        assert!(man.contains(command), "the manual lacks {command}");
    }
    let (code, _) = dynsurf(&["completions", "tcsh"]);
    assert_eq!(code, Some(2), "an unknown shell is a usage error");
}
