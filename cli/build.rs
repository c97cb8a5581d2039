//! Records the commit the binary is built from (when the source is a git checkout), for the
//! provenance line of `dynsurf report`: `DYNSURF_COMMIT` at compile time, empty elsewhere.

fn main() {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let dirty = std::process::Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty());
    let commit = if dirty && !commit.is_empty() {
        format!("{commit} (with uncommitted changes)")
    } else {
        commit
    };
    println!("cargo::rustc-env=DYNSURF_COMMIT={commit}");
    // A new commit or checkout changes HEAD or the ref it names.
    for path in ["../.git/HEAD", "../.git/index", "../.git/logs/HEAD"] {
        if std::path::Path::new(path).exists() {
            println!("cargo::rerun-if-changed={path}");
        }
    }
    println!("cargo::rerun-if-changed=build.rs");
}
