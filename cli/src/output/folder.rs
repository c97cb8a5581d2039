//! A folder of outputs that dynsurf owns: its manifest, its lock, and the staging folder in
//! which a run builds its files before they replace the previous run's.
//!
//! Conventions (the README states them to users):
//! - The folder's `.dynsurf-manifest` lists, one relative path per line (`/`-separated),
//!   the files the last run wrote. Only those are ever replaced or deleted.
//! - A folder may be used when it does not exist, is empty, holds a manifest, or holds only
//!   folders that may be used themselves (for example `report/` holding `simulate/NAME/`,
//!   each with its own manifest). Anything else is refused before any work is done.
//! - While a run writes, it holds an advisory lock on `.dynsurf-lock`; a second run into
//!   the same folder is refused.
//! - A run writes into `.dynsurf-staging-PID/` inside the folder. At commit it checks that
//!   no new file would land on a file that is not the previous run's, writes the new
//!   manifest and a `.dynsurf-commit` mark into the staging folder, then renames every file
//!   into place, deletes the previous run's files that the new run did not write, and moves
//!   the manifest in. A staging folder left by an interrupted run is finished by the next
//!   run when it carries the mark (all new) and deleted when it does not (all old).

use super::OutputError;
use super::file::{kind_of, sync_dir};
use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// The manifest's file name.
pub const MANIFEST: &str = ".dynsurf-manifest";
/// The lock file's name.
const LOCK: &str = ".dynsurf-lock";
/// The prefix of staging folders.
const STAGING: &str = ".dynsurf-staging-";
/// The mark of a staging folder whose files are complete and checked.
const COMMIT: &str = ".dynsurf-commit";
/// The first line of a manifest.
const MANIFEST_HEADER: &str = "# Written by dynsurf: the files below are its output and are \
                               replaced by its next run into this folder. Other files are kept.";

/// Staging folders of this process, removed on Ctrl-C or SIGTERM by [`remove_staging`].
static LIVE_STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the staging folders of this process (for a signal handler before it exits).
pub fn remove_staging() {
    let live = match LIVE_STAGING.lock() {
        Ok(l) => l.clone(),
        Err(p) => p.into_inner().clone(),
    };
    for dir in live {
        let _ = std::fs::remove_dir_all(dir);
    }
}

fn forget_staging(dir: &Path) {
    if let Ok(mut live) = LIVE_STAGING.lock() {
        live.retain(|d| d != dir);
    }
}

/// An output folder opened for one run: locked, checked, with an empty staging folder.
/// Dropping it without [`OutputDir::commit`] removes the staging folder and leaves the
/// folder as it was.
#[derive(Debug)]
pub struct OutputDir {
    /// The folder as the user named it, for messages.
    shown: PathBuf,
    /// The folder itself (symlinks followed).
    root: PathBuf,
    staging: PathBuf,
    /// The folder this run created (the topmost), removed again when nothing is committed.
    created: Option<PathBuf>,
    /// Held for the life of the run: the advisory lock is released when it closes.
    _lock: File,
    /// The staging folder carries the commit mark: from then on it is finished, by this run
    /// or the next, never removed.
    marked: bool,
}

impl OutputDir {
    /// Opens `path` for a run: refuses a path that is not a folder, a folder holding files
    /// dynsurf did not write, or a folder another run is writing; finishes or removes what
    /// an interrupted run left; creates the staging folder (which also proves the folder
    /// writable before any work is done).
    pub fn open(path: &Path) -> Result<Self, OutputError> {
        let shown = path.to_path_buf();
        let (root, created) = prepare_root(path)?;
        let fail = |e: OutputError| {
            if let Some(c) = &created {
                remove_empty_chain(c, &root);
            }
            e
        };
        // Checked before the lock file is made (a refused folder gains nothing), and again
        // once the lock is held and what an interrupted run left is settled.
        check_usable(&root, &shown).map_err(fail)?;
        let lock = lock(&root, &shown).map_err(fail)?;
        finish_interrupted(&root).map_err(fail)?;
        check_usable(&root, &shown).map_err(fail)?;
        let staging = root.join(format!("{STAGING}{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| fail(OutputError::io(&staging, e)))?;
        if let Ok(mut live) = LIVE_STAGING.lock() {
            live.push(staging.clone());
        }
        Ok(Self {
            shown,
            root,
            staging,
            created,
            _lock: lock,
            marked: false,
        })
    }

    /// The folder into which the run writes its files (with ordinary writes: nothing there
    /// is seen until [`OutputDir::commit`]).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Moves the staged files into place (see the module's conventions). On an error
    /// before the first rename nothing has changed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let new = list_files(&self.staging, &self.staging)?;
        let old = read_manifest(&self.root)?;
        for rel in &new {
            if rel.contains('\n') {
                return Err(OutputError::Refused {
                    path: self.shown.join(rel),
                    reason: "its name holds a line break".into(),
                });
            }
            check_destination(&self.root, &self.shown, rel, old.contains(rel))?;
        }
        let mut text = String::from(MANIFEST_HEADER);
        text.push('\n');
        for rel in &new {
            text.push_str(rel);
            text.push('\n');
        }
        write_synced(&self.staging.join(MANIFEST), text.as_bytes())?;
        write_synced(&self.staging.join(COMMIT), b"")?;
        sync_dir(&self.staging);
        self.marked = true;
        forget_staging(&self.staging);
        roll_forward(&self.root, &self.staging, &old)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.marked {
            let _ = std::fs::remove_dir_all(&self.staging);
            forget_staging(&self.staging);
            if let Some(c) = &self.created {
                remove_empty_chain(c, &self.root);
            }
        }
    }
}

/// Resolves `path` to a folder, creating it (and missing parents) when nothing is there.
/// Returns the folder and the topmost folder created.
fn prepare_root(path: &Path) -> Result<(PathBuf, Option<PathBuf>), OutputError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            let root = std::fs::canonicalize(path).map_err(|e| OutputError::io(path, e))?;
            Ok((root, None))
        }
        Ok(m) => Err(OutputError::Refused {
            path: path.to_path_buf(),
            reason: format!("it is {}, not a folder", kind_of(&m)),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if std::fs::symlink_metadata(path).is_ok() {
                return Err(OutputError::Refused {
                    path: path.to_path_buf(),
                    reason: "it is a symbolic link to nothing".into(),
                });
            }
            // The topmost missing ancestor is what this run creates.
            let mut top = path.to_path_buf();
            while let Some(parent) = top.parent() {
                if parent.as_os_str().is_empty() || parent.exists() {
                    break;
                }
                top = parent.to_path_buf();
            }
            if let Some(parent) = top.parent().filter(|p| !p.as_os_str().is_empty())
                && !parent.is_dir()
            {
                return Err(OutputError::Refused {
                    path: path.to_path_buf(),
                    reason: format!("{} is not a folder", parent.display()),
                });
            }
            std::fs::create_dir_all(path).map_err(|e| OutputError::io(path, e))?;
            let root = std::fs::canonicalize(path).map_err(|e| OutputError::io(path, e))?;
            let top = std::fs::canonicalize(&top).map_err(|e| OutputError::io(&top, e))?;
            Ok((root, Some(top)))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotADirectory => Err(OutputError::Refused {
            path: path.to_path_buf(),
            reason: "a part of the path before it is not a folder".into(),
        }),
        Err(e) => Err(OutputError::io(path, e)),
    }
}

/// Removes `root` and its parents up to and including `top`, as long as they are empty.
fn remove_empty_chain(top: &Path, root: &Path) {
    let _ = std::fs::remove_file(root.join(LOCK));
    let mut dir = Some(root);
    while let Some(d) = dir {
        if std::fs::remove_dir(d).is_err() || d == top {
            break;
        }
        dir = d.parent();
    }
}

fn lock(root: &Path, shown: &Path) -> Result<File, OutputError> {
    let path = root.join(LOCK);
    if let Ok(m) = std::fs::symlink_metadata(&path)
        && !m.is_file()
    {
        return Err(OutputError::Refused {
            path: shown.join(LOCK),
            reason: format!("it is {}, not dynsurf's lock file", kind_of(&m)),
        });
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| OutputError::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(OutputError::Busy(shown.to_path_buf())),
        Err(std::fs::TryLockError::Error(e)) => Err(OutputError::io(&path, e)),
    }
}

/// Finishes (marked complete) or removes (not) every staging folder in `root`. Called with
/// the lock held, so none of them belongs to a live run.
fn finish_interrupted(root: &Path) -> Result<(), OutputError> {
    let entries = std::fs::read_dir(root).map_err(|e| OutputError::io(root, e))?;
    let mut leftovers = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| OutputError::io(root, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && name.starts_with(STAGING) {
            leftovers.push(entry.path());
        }
    }
    leftovers.sort();
    for staging in leftovers {
        if staging.join(COMMIT).is_file() {
            let old = read_manifest(root)?;
            roll_forward(root, &staging, &old)?;
        } else {
            std::fs::remove_dir_all(&staging).map_err(|e| OutputError::io(&staging, e))?;
        }
    }
    Ok(())
}

/// Refuses a folder that holds anything dynsurf did not write (module conventions).
fn check_usable(root: &Path, shown: &Path) -> Result<(), OutputError> {
    match foreign_entry(root, true)? {
        None => Ok(()),
        Some(found) => {
            let rel = found.strip_prefix(root).unwrap_or(&found);
            Err(OutputError::Foreign {
                dir: shown.to_path_buf(),
                found: shown.join(rel),
            })
        }
    }
}

/// The first entry of `dir` that shows it is not dynsurf's: `None` when the folder is
/// empty, holds a manifest, or holds only folders of which the same is true.
fn foreign_entry(dir: &Path, top: bool) -> Result<Option<PathBuf>, OutputError> {
    if dir.join(MANIFEST).is_file() {
        return Ok(None);
    }
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| OutputError::io(dir, e))?
        .filter_map(Result::ok)
        .collect();
    entries.sort_by_key(|e| e.file_name());
    for entry in entries {
        let name = entry.file_name();
        let path = entry.path();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if top && (name == LOCK || (is_dir && name.to_string_lossy().starts_with(STAGING))) {
            continue;
        }
        if !is_dir {
            return Ok(Some(path));
        }
        if let Some(found) = foreign_entry(&path, false)? {
            return Ok(Some(found));
        }
    }
    Ok(None)
}

/// The manifest's list; empty when there is none.
fn read_manifest(dir: &Path) -> Result<BTreeSet<String>, OutputError> {
    let path = dir.join(MANIFEST);
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok(text
            .lines()
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .filter(|l| is_plain_relative(l))
            .map(str::to_string)
            .collect()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(BTreeSet::new()),
        Err(e) => Err(OutputError::io(&path, e)),
    }
}

/// A path of plain names only (no `..`, no root): the only kind a manifest may list, so
/// an edited manifest cannot make dynsurf touch anything outside its folder.
fn is_plain_relative(rel: &str) -> bool {
    let p = Path::new(rel);
    !rel.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// Every regular file under `dir`, as a `/`-separated path relative to `base`, sorted;
/// the staging folder's own marks are left out.
fn list_files(dir: &Path, base: &Path) -> Result<BTreeSet<String>, OutputError> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).map_err(|e| OutputError::io(&d, e))? {
            let entry = entry.map_err(|e| OutputError::io(&d, e))?;
            let path = entry.path();
            let t = entry.file_type().map_err(|e| OutputError::io(&path, e))?;
            if t.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(base).unwrap_or(&path);
                let rel: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                let rel = rel.join("/");
                if rel != MANIFEST && rel != COMMIT {
                    out.insert(rel);
                }
            }
        }
    }
    Ok(out)
}

/// Checks that the new file `rel` may land in `root`: nothing is there, or the previous
/// run's regular file; every folder on the way is a folder (or missing).
fn check_destination(root: &Path, shown: &Path, rel: &str, ours: bool) -> Result<(), OutputError> {
    let mut at = root.to_path_buf();
    let parts: Vec<&str> = rel.split('/').collect();
    for (k, part) in parts.iter().enumerate() {
        at.push(part);
        let last = k + 1 == parts.len();
        match std::fs::symlink_metadata(&at) {
            Err(_) => return Ok(()), // missing: created at commit
            Ok(m) if !last && m.is_dir() => {}
            Ok(m) if last && m.is_file() && ours => {}
            Ok(m) => {
                let reason = if last && m.is_file() {
                    "dynsurf would write a file there, and this one is not from its last run \
                     (not in the folder's manifest); move it away or choose another folder"
                        .to_string()
                } else {
                    format!("dynsurf would write there, and it is {}", kind_of(&m))
                };
                let rel_at = at.strip_prefix(root).unwrap_or(&at);
                return Err(OutputError::Refused {
                    path: shown.join(rel_at),
                    reason,
                });
            }
        }
    }
    Ok(())
}

fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    use std::io::Write;
    let mut f = File::create(path).map_err(|e| OutputError::io(path, e))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| OutputError::io(path, e))
}

/// Moves a checked, marked staging folder into `root`; idempotent, so an interrupted roll
/// forward is finished by the next one. `old` is the previous run's manifest.
fn roll_forward(root: &Path, staging: &Path, old: &BTreeSet<String>) -> Result<(), OutputError> {
    let new = list_files(staging, staging)?;
    let manifest = staging.join(MANIFEST);
    // Missing when an earlier roll forward already moved it in (and deleted the stale files).
    let listed = manifest
        .is_file()
        .then(|| read_manifest(staging))
        .transpose()?;
    for rel in &new {
        let from = staging.join(rel);
        let to = root.join(rel);
        if let Some(dir) = to.parent() {
            std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        }
        std::fs::rename(&from, &to).map_err(|e| OutputError::io(&to, e))?;
    }
    let Some(listed) = listed else {
        return std::fs::remove_dir_all(staging).map_err(|e| OutputError::io(staging, e));
    };
    // The previous run's files that this run did not write.
    for rel in old.difference(&listed) {
        let path = root.join(rel);
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
            std::fs::remove_file(&path).map_err(|e| OutputError::io(&path, e))?;
            // Folders the stale file leaves empty go with it, up to the root.
            let mut dir = path.parent();
            while let Some(d) = dir {
                if d == root || std::fs::remove_dir(d).is_err() {
                    break;
                }
                dir = d.parent();
            }
        }
    }
    std::fs::rename(&manifest, root.join(MANIFEST))
        .map_err(|e| OutputError::io(&root.join(MANIFEST), e))?;
    sync_dir(root);
    std::fs::remove_dir_all(staging).map_err(|e| OutputError::io(staging, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A fresh scratch folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("dynsurf-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch");
        dir
    }

    /// Every file under `dir` with its contents (the lock file aside).
    fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
        list_files(dir, dir)
            .expect("list")
            .into_iter()
            .chain([MANIFEST.to_string()])
            .filter(|rel| !rel.ends_with(LOCK))
            .filter_map(|rel| std::fs::read(dir.join(&rel)).ok().map(|b| (rel, b)))
            .collect()
    }

    fn put(dir: &Path, rel: &str, text: &str) {
        let path = dir.join(rel);
        std::fs::create_dir_all(path.parent().expect("parent")).expect("folder");
        std::fs::write(path, text).expect("write");
    }

    /// One run that writes `files` into `dir`.
    fn run(dir: &Path, files: &[(&str, &str)]) -> Result<(), OutputError> {
        let out = OutputDir::open(dir)?;
        for (rel, text) in files {
            put(out.staging(), rel, text);
        }
        out.commit()
    }

    fn read(dir: &Path, rel: &str) -> String {
        std::fs::read_to_string(dir.join(rel)).expect("read")
    }

    #[test]
    fn a_new_folder_gets_the_files_and_a_manifest_of_them() {
        let dir = scratch("new").join("a").join("b");
        run(&dir, &[("x.txt", "1"), ("sub/y.txt", "2")]).expect("run");
        assert_eq!(read(&dir, "x.txt"), "1");
        assert_eq!(read(&dir, "sub/y.txt"), "2");
        let listed: Vec<String> = read_manifest(&dir).expect("manifest").into_iter().collect();
        assert_eq!(listed, ["sub/y.txt", "x.txt"]);
        let left: Vec<_> = std::fs::read_dir(&dir)
            .expect("list")
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(STAGING))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_folder_of_the_users_is_refused_and_unchanged() {
        let dir = scratch("foreign");
        put(&dir, "src/gains/mod.rs", "mine");
        let before = snapshot(&dir);
        let e = run(&dir.join("src"), &[("gains/x.md", "new")]).expect_err("refused");
        assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
        assert!(e.to_string().contains("src/gains/mod.rs"), "{e}");
        assert_eq!(snapshot(&dir), before);
        assert!(!dir.join("src").join(LOCK).exists());
    }

    #[test]
    fn the_users_files_in_an_output_folder_are_kept() {
        let dir = scratch("keep");
        run(&dir, &[("scenarios/a/s.json", "1"), ("index.md", "1")]).expect("first");
        put(&dir, "scenarios/mine/x.txt", "mine");
        put(&dir, "gains/gains.md.bak", "mine");
        put(&dir, "scenarios/a/extra.txt", "mine");
        run(&dir, &[("scenarios/a/s.json", "2"), ("index.md", "2")]).expect("second");
        assert_eq!(read(&dir, "scenarios/a/s.json"), "2");
        for kept in [
            "scenarios/mine/x.txt",
            "gains/gains.md.bak",
            "scenarios/a/extra.txt",
        ] {
            assert_eq!(read(&dir, kept), "mine", "{kept}");
        }
    }

    #[test]
    fn a_new_file_onto_one_of_the_users_is_refused_and_nothing_changes() {
        let dir = scratch("clash");
        run(&dir, &[("index.md", "1")]).expect("first");
        put(&dir, "notes.md", "mine");
        let before = snapshot(&dir);
        let e = run(&dir, &[("index.md", "2"), ("notes.md", "theirs")]).expect_err("refused");
        assert!(e.to_string().contains("notes.md"), "{e}");
        assert!(
            e.to_string().contains("not in the folder's manifest"),
            "{e}"
        );
        assert_eq!(snapshot(&dir), before);
    }

    #[test]
    fn files_of_the_last_run_that_this_run_does_not_write_are_deleted() {
        let dir = scratch("stale");
        run(
            &dir,
            &[
                ("worst/run-1.toml", "1"),
                ("worst/run-2.toml", "2"),
                ("s.json", "a"),
            ],
        )
        .expect("first");
        run(&dir, &[("worst/run-3.toml", "3"), ("s.json", "b")]).expect("second");
        assert!(!dir.join("worst/run-1.toml").exists());
        assert!(!dir.join("worst/run-2.toml").exists());
        assert_eq!(read(&dir, "worst/run-3.toml"), "3");
        run(&dir, &[("s.json", "c")]).expect("third");
        assert!(!dir.join("worst").exists(), "the emptied folder goes too");
    }

    #[test]
    fn a_manifest_cannot_point_outside_its_folder() {
        let dir = scratch("escape");
        put(&dir, "victim.txt", "mine");
        let out = dir.join("out");
        run(&out, &[("a.txt", "1")]).expect("first");
        put(&out, MANIFEST, "../victim.txt\n/etc/passwd\na.txt\n");
        run(&out, &[("b.txt", "1")]).expect("second");
        assert_eq!(read(&dir, "victim.txt"), "mine");
        assert!(!out.join("a.txt").exists());
    }

    #[test]
    fn an_unmarked_staging_folder_is_removed_and_a_marked_one_finished() {
        let dir = scratch("interrupted");
        run(&dir, &[("a.txt", "old"), ("b.txt", "old")]).expect("first");
        // Killed while writing: not marked, so all old.
        put(&dir, &format!("{STAGING}1/a.txt"), "half");
        run(&dir.join("other"), &[]).ok();
        let out = OutputDir::open(&dir).expect("open");
        drop(out);
        assert_eq!(read(&dir, "a.txt"), "old");
        assert!(!dir.join(format!("{STAGING}1")).exists());
        // Killed while renaming: marked, so the next run makes it all new.
        let staging = dir.join(format!("{STAGING}2"));
        put(&staging, "a.txt", "new");
        put(&staging, MANIFEST, "a.txt\n");
        put(&staging, COMMIT, "");
        let out = OutputDir::open(&dir).expect("open");
        drop(out);
        assert_eq!(read(&dir, "a.txt"), "new");
        assert!(!dir.join("b.txt").exists(), "b.txt was not in the new run");
        assert!(!staging.exists());
    }

    #[test]
    fn a_second_run_into_a_busy_folder_is_refused() {
        let dir = scratch("busy");
        let first = OutputDir::open(&dir).expect("first");
        let e = OutputDir::open(&dir).expect_err("busy");
        assert!(matches!(e, OutputError::Busy(_)), "{e}");
        drop(first);
        OutputDir::open(&dir).expect("free again");
    }

    #[test]
    fn a_symlinked_folder_is_followed_not_replaced() {
        let dir = scratch("symlink");
        let target = dir.join("target");
        run(&target, &[("a.txt", "1")]).expect("first");
        let link = dir.join("link");
        std::os::unix::fs::symlink(&target, &link).expect("symlink");
        run(&link, &[("a.txt", "2")]).expect("through the link");
        assert!(
            std::fs::symlink_metadata(&link)
                .expect("link")
                .file_type()
                .is_symlink()
        );
        assert_eq!(read(&target, "a.txt"), "2");
    }

    #[test]
    fn a_path_that_is_no_folder_is_refused() {
        let dir = scratch("notdir");
        put(&dir, "notes.txt", "mine");
        let e = OutputDir::open(&dir.join("notes.txt")).expect_err("file");
        assert_eq!(
            e.to_string(),
            format!(
                "refusing to write {}: it is a regular file, not a folder",
                dir.join("notes.txt").display()
            )
        );
        let e = OutputDir::open(Path::new("/dev/null")).expect_err("device");
        assert_eq!(
            e.to_string(),
            "refusing to write /dev/null: it is a device, not a folder"
        );
        let e = OutputDir::open(&dir.join("notes.txt").join("sub")).expect_err("under a file");
        assert!(e.to_string().contains("is not a folder"), "{e}");
        let e = OutputDir::open(&dir.join("notes.txt").join("a").join("b")).expect_err("deeper");
        assert!(e.to_string().contains("is not a folder"), "{e}");
        assert_eq!(read(&dir, "notes.txt"), "mine");
    }

    #[test]
    fn folders_holding_only_output_folders_may_be_used() {
        let dir = scratch("nested");
        let report = dir.join("report");
        run(&report.join("simulate").join("x"), &[("t.csv", "1")]).expect("simulate");
        run(&report, &[("index.md", "1")]).expect("report beside simulate/");
        assert_eq!(read(&report, "simulate/x/t.csv"), "1");
        // A report whose files would land in the simulation's folder is refused there.
        let e = run(&report, &[("simulate/x/t.csv", "2")]).expect_err("clash");
        assert!(e.to_string().contains("simulate/x/t.csv"), "{e}");
    }

    #[test]
    fn a_failed_run_leaves_no_folder_it_created() {
        let dir = scratch("failed");
        let out = dir.join("a").join("b");
        let opened = OutputDir::open(&out).expect("open");
        put(opened.staging(), "x.txt", "1");
        drop(opened);
        assert!(!dir.join("a").exists());
    }
}
