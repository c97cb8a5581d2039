//! Results on disk, under one rule: dynsurf replaces or deletes only what it wrote itself.
//!
//! - [`write_atomic`] writes one file whole or not at all (a temporary file in the same
//!   folder, synced, renamed). A symlink is followed; a folder, device, FIFO or socket in
//!   the way is refused.
//! - [`OutputDir`] is a folder of outputs (a report, a simulation, a campaign): built in a
//!   staging folder, checked against the folder's manifest, then moved into place; see
//!   [`folder`] for the conventions.
//! - [`print_stdout`] prints, ending quietly on a closed pipe.
//!
//! ```
//! use dynsurf::output::OutputDir;
//! let dir = std::env::temp_dir().join(format!("dynsurf-doc-output-{}", std::process::id()));
//! let out = OutputDir::open(&dir)?;
//! std::fs::write(out.staging().join("summary.json"), "{}\n").expect("staging is writable");
//! out.commit()?;
//! assert_eq!(std::fs::read_to_string(dir.join("summary.json")).expect("written"), "{}\n");
//! // A file of the user's in the folder is kept; one where a new output would land is an error.
//! std::fs::write(dir.join("notes.txt"), "mine").expect("write");
//! let again = OutputDir::open(&dir)?;
//! std::fs::write(again.staging().join("notes.txt"), "theirs").expect("staging is writable");
//! assert!(again.commit().is_err());
//! assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).expect("kept"), "mine");
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), dynsurf::output::OutputError>(())
//! ```

mod file;
pub mod folder;

pub use file::{
    GENERATED_MARK, check_file_target, check_not_input, check_ours, parent_of, print_stdout,
    write_atomic,
};
pub use folder::{MANIFEST, OutputDir, remove_staging};

use std::path::{Path, PathBuf};

/// What can go wrong writing results.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The path cannot take the output without destroying something that is not dynsurf's.
    #[error("refusing to write {}: {reason}", path.display())]
    Refused {
        /// The path in the way.
        path: PathBuf,
        /// Why, in words.
        reason: String,
    },
    /// The folder holds files dynsurf did not write.
    #[error(
        "refusing to write into {}: it holds {}, which dynsurf did not write (the folder has no \
         {MANIFEST}); choose a new or empty folder",
        dir.display(),
        found.display()
    )]
    Foreign {
        /// The folder.
        dir: PathBuf,
        /// The first file found that is not dynsurf's.
        found: PathBuf,
    },
    /// Another run holds the folder's lock.
    #[error("another dynsurf run is writing into {}; wait for it or choose another folder", .0.display())]
    Busy(PathBuf),
    /// The file system refused a read or write.
    #[error("cannot write {}: {cause}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The underlying error (not a `source`: the message already says it).
        cause: std::io::Error,
    },
    /// Standard output cannot be written (a full device).
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
}

/// A result file that cannot be written or drawn (always a failure of the machine or of the
/// plotting, never of the input).
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Writing failed.
    #[error("cannot write {path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// Drawing a plot failed.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl OutputError {
    pub(crate) fn io(path: &Path, cause: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            cause,
        }
    }

    /// True when the user asked for something that cannot be done (the path is in the way),
    /// false when the machine failed (a full disk, a refused write).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::Refused { .. } | Self::Foreign { .. } | Self::Busy(_)
        )
    }
}
