//! The binary never destroys what the user owns: each case of issue "Never destroy what the
//! user owns" through `dynsurf`, asserting the exit code, the message, and that nothing else
//! changed (every file of the folder, with its contents, before and after).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dynsurf(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("dynsurf runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynsurf-safe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

fn put(dir: &Path, rel: &str, text: &str) {
    let path = dir.join(rel);
    std::fs::create_dir_all(path.parent().expect("parent")).expect("folder");
    std::fs::write(path, text).expect("write");
}

/// Every entry under `dir` (symlinks not followed): its kind and, for files, its contents.
fn snapshot(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("list").filter_map(Result::ok) {
            let path = entry.path();
            let rel = path
                .strip_prefix(dir)
                .expect("inside")
                .display()
                .to_string();
            let t = entry.file_type().expect("type");
            let what = if t.is_symlink() {
                format!(
                    "link to {}",
                    std::fs::read_link(&path).expect("link").display()
                )
            } else if t.is_dir() {
                stack.push(path);
                "folder".into()
            } else if t.is_file() {
                String::from_utf8_lossy(&std::fs::read(&path).expect("read")).into_owned()
            } else {
                "special".into()
            };
            out.insert(rel, what);
        }
    }
    out
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts exit code 2 (bad input or usage) and that the message holds `needle`.
fn refused(out: &Output, needle: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
}

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../generated/models/winged_cone.rs"
);

#[test]
fn report_into_a_source_folder_is_refused_and_changes_nothing() {
    let dir = scratch("source");
    put(&dir, "verify/src/gains/mod.rs", "pub mod lp;");
    put(&dir, "verify/src/lib.rs", "//! lib");
    put(&dir, "runtime/scenarios/xu2004.toml", "name = \"xu2004\"");
    let before = snapshot(&dir);
    for out in ["verify/src", "runtime", "."] {
        let run = dynsurf(&["report", "--points", "5", "--out", out], &dir);
        refused(&run, "which dynsurf did not write");
        refused(&run, "choose a new or empty folder");
        assert_eq!(snapshot(&dir), before, "--out {out} changed the folder");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_output_folder_that_is_a_file_or_device_is_refused() {
    let dir = scratch("file");
    put(&dir, "notes.txt", "my notes");
    let fifo = dir.join("pipe");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo")
            .success()
    );
    let before = snapshot(&dir);
    for (out, kind) in [("notes.txt", "a regular file"), ("pipe", "a FIFO")] {
        for command in ["report", "simulate", "campaign", "verify"] {
            let mut args = vec![command, "--out", out];
            match command {
                "simulate" => args.extend(["--scenario", "xu2004"]),
                "campaign" => args.extend(["--scenario", "xu2004", "--runs", "2"]),
                _ => {}
            }
            let run = dynsurf(&args, &dir);
            refused(
                &run,
                &format!("error: refusing to write {out}: it is {kind}, not a folder"),
            );
            assert_eq!(snapshot(&dir), before, "{command} --out {out}");
        }
    }
    // A device: refused, never replaced (as root this was once replaced by a folder).
    let run = dynsurf(&["verify", "--points", "2", "--out", "/dev/null"], &dir);
    refused(
        &run,
        "refusing to write /dev/null: it is a device, not a folder",
    );
    assert!(!Path::new("/dev/null").is_dir());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_symlinked_output_folder_is_followed_and_stays_a_link() {
    let dir = scratch("symlink");
    let target = dir.join("results");
    let args = ["verify", "--points", "2", "--no-trajectory", "--out"];
    let mut first = args.to_vec();
    first.push("results");
    assert!(dynsurf(&first, &dir).status.success());
    put(&target, "mine.txt", "kept");
    std::os::unix::fs::symlink("results", dir.join("link")).expect("symlink");
    let mut again = args.to_vec();
    again.push("link");
    let run = dynsurf(&again, &dir);
    assert!(run.status.success(), "{}", stderr(&run));
    let meta = std::fs::symlink_metadata(dir.join("link")).expect("link");
    assert!(meta.file_type().is_symlink());
    assert_eq!(
        std::fs::read_to_string(target.join("mine.txt")).expect("kept"),
        "kept"
    );
    assert!(target.join("verify_winged_cone.md").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn leftovers_of_an_interrupted_run_are_cleaned_by_the_next() {
    let dir = scratch("leftovers");
    let args = ["verify", "--points", "2", "--no-trajectory", "--out", "out"];
    assert!(dynsurf(&args, &dir).status.success());
    let before = snapshot(&dir.join("out"));
    // A run killed while writing leaves its staging folder: the next run removes it.
    put(
        &dir,
        "out/.dynsurf-staging-4999999/verify_winged_cone.md",
        "half",
    );
    let run = dynsurf(&args, &dir);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(snapshot(&dir.join("out")), before);
    std::fs::remove_dir_all(&dir).ok();
}

/// `dynsurf report --out out` in `dir`, returned once its first section is under way (its
/// staging folder exists then), with its standard error still open (a closed one would end it
/// before the test's signal does).
fn report_under_way(dir: &Path) -> (std::process::Child, impl Iterator) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(["report", "--points", "5", "--out", "out"])
        .current_dir(dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut lines = std::io::BufReader::new(child.stderr.take().expect("stderr")).lines();
    let first = lines.next().expect("a progress line").expect("utf-8");
    assert!(first.starts_with("[1/"), "{first}");
    (child, lines)
}

#[test]
fn a_killed_report_leaves_the_previous_one_and_the_next_run_cleans_up() {
    let dir = scratch("killed");
    let out = dir.join("out");
    // A previous report (any files of dynsurf's with a manifest stand for one).
    put(&out, "index.md", "previous");
    put(&out, ".dynsurf-manifest", "index.md\n");
    let before = snapshot(&dir);
    // Kill without warning once the first section is under way.
    let (mut child, _stderr) = report_under_way(&dir);
    child.kill().expect("kill");
    child.wait().expect("wait");
    let after: BTreeMap<_, _> = snapshot(&dir)
        .into_iter()
        .filter(|(k, _)| !k.contains(".dynsurf-staging-") && !k.ends_with(".dynsurf-lock"))
        .collect();
    assert_eq!(after, before, "the previous report changed");
    // The next run into the folder removes the killed run's staging folder.
    let run = dynsurf(
        &["verify", "--points", "2", "--no-trajectory", "--out", "out"],
        &dir,
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let left: Vec<_> = snapshot(&dir)
        .into_keys()
        .filter(|k| k.contains(".dynsurf-staging-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sigterm_or_ctrl_c_removes_the_staging_folder_and_keeps_the_previous_report() {
    for signal in ["-TERM", "-INT"] {
        let dir = scratch(&format!("signal{signal}"));
        put(&dir, "out/index.md", "previous");
        put(&dir, "out/.dynsurf-manifest", "index.md\n");
        let before = snapshot(&dir);
        let (mut child, _stderr) = report_under_way(&dir);
        let kill = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .expect("kill");
        assert!(kill.success());
        let status = child.wait().expect("wait");
        assert_eq!(status.code(), Some(130), "{signal}");
        let after: BTreeMap<_, _> = snapshot(&dir)
            .into_iter()
            .filter(|(k, _)| !k.ends_with(".dynsurf-lock"))
            .collect();
        assert_eq!(after, before, "{signal}: staging left or report changed");
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn generate_never_overwrites_its_input_a_users_file_or_a_special_file() {
    let dir = scratch("generate");
    std::fs::copy(MODEL, dir.join("model.rs")).expect("copy");
    std::fs::copy(MODEL, dir.join("wc.h")).expect("copy");
    put(&dir, "notes.rs", "fn main() {}");
    let fifo = dir.join("pipe.rs");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo")
            .success()
    );
    let before = snapshot(&dir);
    let cases: [(&[&str], &str); 6] = [
        (
            &["generate", "model.rs", "-o", "model.rs"],
            "refusing to write model.rs: it is the input model.rs",
        ),
        (
            &["generate", "model.rs", "-o", "./model.rs"],
            "it is the input model.rs",
        ),
        (
            &["generate", "wc.h", "--lang", "c", "-o", "wc"],
            "refusing to write wc.h: it is the input wc.h",
        ),
        (
            &["generate", "model.rs", "-o", "notes.rs"],
            "refusing to write notes.rs: it exists and was not written by dynsurf",
        ),
        (
            &["generate", "model.rs", "-o", "pipe.rs"],
            "refusing to write pipe.rs: it is a FIFO, not a regular file",
        ),
        (
            &["generate", "model.rs", "-o", "/dev/null"],
            "refusing to write /dev/null: it is a device, not a regular file",
        ),
    ];
    for (args, message) in cases {
        let run = dynsurf(args, &dir);
        refused(&run, message);
        assert_eq!(snapshot(&dir), before, "{args:?}");
    }
    // Its own output it replaces, through a symlink too (the link stays).
    let run = dynsurf(&["generate", "model.rs", "-o", "out.rs"], &dir);
    assert!(run.status.success(), "{}", stderr(&run));
    std::os::unix::fs::symlink("out.rs", dir.join("link.rs")).expect("symlink");
    let run = dynsurf(&["generate", "model.rs", "-o", "link.rs"], &dir);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        std::fs::symlink_metadata(dir.join("link.rs"))
            .expect("link")
            .file_type()
            .is_symlink()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_campaign_keeps_only_its_own_worst_cases_and_checks_its_folder_first() {
    let dir = scratch("campaign");
    put(&dir, "short.toml", "duration = 0.05\n");
    let campaign = |worst: &str| {
        dynsurf(
            &[
                "campaign",
                "--scenario",
                "short.toml",
                "--runs",
                "6",
                "--worst",
                worst,
                "--out",
                "out",
            ],
            &dir,
        )
    };
    assert!(campaign("5").status.success());
    assert_eq!(
        std::fs::read_dir(dir.join("out/worst"))
            .expect("worst")
            .count(),
        5
    );
    let run = campaign("2");
    assert!(run.status.success(), "{}", stderr(&run));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/summary.json")).expect("summary"),
    )
    .expect("json");
    let listed = summary["worst"].as_array().expect("worst").len();
    assert_eq!(listed, 2);
    assert_eq!(
        std::fs::read_dir(dir.join("out/worst"))
            .expect("worst")
            .count(),
        listed,
        "files of the previous campaign are left"
    );
    // A folder that cannot take the output is refused before any run.
    put(&dir, "taken/notes.txt", "mine");
    let run = dynsurf(
        &[
            "campaign",
            "--scenario",
            "short.toml",
            "--runs",
            "6",
            "--out",
            "taken",
        ],
        &dir,
    );
    refused(
        &run,
        "refusing to write into taken: it holds taken/notes.txt",
    );
    assert!(!stderr(&run).contains("campaign: "), "runs were started");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_runs_into_one_folder_do_not_mix() {
    use std::io::BufRead;
    let dir = scratch("concurrent");
    put(&dir, "short.toml", "duration = 0.05\n");
    let mut first = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args([
            "campaign",
            "--scenario",
            "short.toml",
            "--runs",
            "20000",
            "--threads",
            "1",
            "--out",
            "out",
        ])
        .current_dir(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut lines = std::io::BufReader::new(first.stderr.take().expect("stderr")).lines();
    let line = lines.next().expect("a progress line").expect("utf-8");
    assert!(line.starts_with("campaign: "), "{line}");
    let second = dynsurf(
        &[
            "campaign",
            "--scenario",
            "short.toml",
            "--runs",
            "2",
            "--seed",
            "9",
            "--out",
            "out",
        ],
        &dir,
    );
    refused(&second, "another dynsurf run is writing into out");
    first.kill().expect("kill");
    first.wait().expect("wait");
    std::fs::remove_dir_all(&dir).ok();
}

/// A small file system of its own (tmpfs; needs root), unmounted when dropped.
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(dir: &Path, size: &str) -> Option<Self> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Self(dir.to_path_buf()))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_keeps_the_previous_output_whole() {
    let dir = scratch("full");
    let Some(disk) = SmallDisk::mount(&dir.join("disk"), "1200k") else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    put(&dir, "short.toml", "duration = 0.5\n");
    put(&dir, "long.toml", "name = \"short\"\nduration = 30\n");
    let simulate = |scenario: &str| {
        dynsurf(
            &["simulate", "--scenario", scenario, "--out", "disk/sim"],
            &dir,
        )
    };
    let run = simulate("short.toml");
    assert!(run.status.success(), "{}", stderr(&run));
    let before = snapshot(&disk.0);
    let run = simulate("long.toml");
    let err = stderr(&run);
    assert_eq!(run.status.code(), Some(3), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    let after: BTreeMap<_, _> = snapshot(&disk.0)
        .into_iter()
        .filter(|(k, _)| !k.ends_with(".dynsurf-lock"))
        .collect();
    let before: BTreeMap<_, _> = before
        .into_iter()
        .filter(|(k, _)| !k.ends_with(".dynsurf-lock"))
        .collect();
    assert_eq!(after, before, "the previous output changed");
    drop(disk);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exit_codes_and_standard_output() {
    let dir = scratch("codes");
    // A closed pipe ends the output quietly (it once panicked).
    let run = Command::new("sh")
        .arg("-c")
        .arg(format!("{} gains | true", env!("CARGO_BIN_EXE_dynsurf")))
        .output()
        .expect("sh");
    assert!(!stderr(&run).contains("panicked"), "{}", stderr(&run));
    // A full standard output is an error of the tool, said once.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let run = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(["trim", "--V", "15060", "--h", "110000"])
        .stdout(full)
        .output()
        .expect("dynsurf runs");
    assert_eq!(run.status.code(), Some(3), "{}", stderr(&run));
    assert_eq!(
        stderr(&run),
        "error: cannot write to standard output: No space left on device (os error 28)\n"
    );
    // Bad input is 2 in every command; a negative answer 1.
    put(&dir, "bad.toml", "durration = 1\n");
    for args in [
        vec!["simulate", "--scenario", "bad.toml", "--out", "o1"],
        vec![
            "campaign",
            "--scenario",
            "bad.toml",
            "--runs",
            "1",
            "--out",
            "o2",
        ],
        vec!["gains", "--check", "bad.toml"],
        vec!["verify", "--model", "nope", "--out", "o3"],
        vec!["generate", "bad.toml", "-o", "x.rs"],
        vec!["eval", "--x", "V=abc"],
    ] {
        let run = dynsurf(&args, &dir);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {}", stderr(&run));
    }
    let run = dynsurf(&["eval", "--x", "V=0"], &dir);
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    std::fs::remove_dir_all(&dir).ok();
}
