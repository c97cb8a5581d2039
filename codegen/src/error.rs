//! Errors: every problem with a model names its file, line and column.

use proc_macro2::Span;
use std::fmt;

/// An error of the generator.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem in a model file, at a position (line and column start at 1).
    #[error("{path}:{line}:{column}: {message}")]
    Model {
        /// The model file as given.
        path: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What is wrong, in plain words.
        message: String,
    },
    /// A model (or its derivation) that needs more expression nodes than the budget allows,
    /// at the item that blew up.
    #[error(
        "{path}:{line}:{column}: {what} needs more than {limit} expression nodes, the size limit \
         of one generation (about 150 bytes a node); raise it with `dynsurf generate \
         --node-limit N` or `Options::node_limit`"
    )]
    NodeLimit {
        /// The model file as given.
        path: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What needed them: `the model`, ``deriving `jac` ``.
        what: String,
        /// The budget ([`crate::Options::node_limit`]).
        limit: usize,
    },
    /// A Jacobian or Hessian with more entries than one generated function may hold, at its
    /// `fn` item, before it is derived.
    #[error(
        "{path}:{line}:{column}: `{function}` would have {entries} entries, more than the \
         {limit} of one generated function (its code holds every entry, and generating it \
         takes about 500 bytes of memory an entry); raise the limit with `dynsurf \
         generate --max-entries N` or `Options::max_entries`"
    )]
    EntryLimit {
        /// The model file as given.
        path: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// The function.
        function: String,
        /// Its entries (rows times columns).
        entries: usize,
        /// The limit ([`crate::Options::max_entries`]).
        limit: usize,
    },
    /// A bug in the generator itself: a panic, emitted code that does not parse, or its
    /// threads that could not start.
    #[error("internal error of the generator: {0}")]
    Internal(String),
    /// A model the chosen output cannot express (a constant past the range of `float`).
    #[error("{0}")]
    Unsupported(String),
    /// A model file that could not be read.
    #[error("{path}: cannot read the model file: {error}")]
    Read {
        /// The model file as given.
        path: String,
        /// The underlying error (in the message, so not also a `source`).
        error: std::io::Error,
    },
}

impl Error {
    /// The plain message without the position, for model errors.
    pub fn message(&self) -> String {
        match self {
            Error::Model { message, .. } => message.clone(),
            Error::NodeLimit { what, limit, .. } => node_limit_message(what, *limit),
            Error::EntryLimit {
                function,
                entries,
                limit,
                ..
            } => entry_limit_message(function, *entries, *limit),
            other => other.to_string(),
        }
    }

    /// True when the model file is at fault (a model error, an unreadable file, a model the
    /// output cannot express), false for a bug of the generator.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Error::Internal(_))
    }

    /// `(line, column)` of a model error.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            Error::Model { line, column, .. }
            | Error::NodeLimit { line, column, .. }
            | Error::EntryLimit { line, column, .. } => Some((*line, *column)),
            Error::Read { .. } | Error::Internal(_) | Error::Unsupported(_) => None,
        }
    }
}

/// The message when `what` (`deriving \`f\``, `the model`) needs more
/// expression nodes than the budget `limit` allows.
fn node_limit_message(what: &str, limit: usize) -> String {
    format!(
        "{what} needs more than {limit} expression nodes, the size limit of one generation \
         (about 150 bytes a node); raise it with `dynsurf generate --node-limit N` or \
         `Options::node_limit`"
    )
}

/// The message when the function `function` would have `entries` entries, more than the
/// `limit` of one generated function.
fn entry_limit_message(function: &str, entries: usize, limit: usize) -> String {
    format!(
        "`{function}` would have {entries} entries, more than the {limit} of one generated \
         function (its code holds every entry, and generating it takes about 500 bytes of \
         memory an entry); raise the limit with `dynsurf generate --max-entries N` or \
         `Options::max_entries`"
    )
}

/// A position in a model file (line and column from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pos {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

impl From<Span> for Pos {
    fn from(span: Span) -> Self {
        let start = span.start();
        Pos {
            line: start.line.max(1),
            column: start.column + 1,
        }
    }
}

/// A positioned message before it knows its file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diag {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// Which [`Error`] it becomes.
    kind: Kind,
}

/// What a [`Diag`] reports.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Kind {
    /// A problem of the model ([`Error::Model`]).
    Model,
    /// The node budget ([`Error::NodeLimit`]).
    NodeLimit { what: String, limit: usize },
    /// The entries of one function ([`Error::EntryLimit`]).
    EntryLimit {
        function: String,
        entries: usize,
        limit: usize,
    },
    /// A bug of the generator ([`Error::Internal`]).
    Internal,
}

impl Diag {
    /// A message at a line and column (both from 1).
    pub fn new(line: usize, column: usize, message: impl Into<String>) -> Self {
        Diag {
            line,
            column,
            message: message.into(),
            kind: Kind::Model,
        }
    }

    /// The node budget `limit` exceeded by `what` (`the model`, ``deriving `f` ``), at
    /// the item that asked for the nodes.
    pub fn node_limit(at: impl Into<Pos>, what: impl Into<String>, limit: usize) -> Self {
        let what = what.into();
        let mut d = Diag::at(at, node_limit_message(&what, limit));
        d.kind = Kind::NodeLimit { what, limit };
        d
    }

    /// The function `function` would have `entries` entries, more than `limit`, at its item.
    pub fn entry_limit(at: impl Into<Pos>, function: &str, entries: usize, limit: usize) -> Self {
        let mut d = Diag::at(at, entry_limit_message(function, entries, limit));
        d.kind = Kind::EntryLimit {
            function: function.into(),
            entries,
            limit,
        };
        d
    }

    /// A bug of the generator (a panic, threads that could not start): no position.
    pub fn internal(message: impl Into<String>) -> Self {
        let mut d = Diag::new(1, 1, message);
        d.kind = Kind::Internal;
        d
    }

    /// A message at the start of a span (or a [`Pos`]).
    pub fn at(at: impl Into<Pos>, message: impl Into<String>) -> Self {
        let pos = at.into();
        Diag::new(pos.line, pos.column, message)
    }

    /// The first message of a syn error.
    pub fn from_syn(err: syn::Error) -> Self {
        Diag::at(err.span(), err.to_string())
    }

    /// Attaches the file name.
    pub fn in_file(self, path: &str) -> Error {
        let path = path.to_string();
        match self.kind {
            Kind::Model => Error::Model {
                path,
                line: self.line,
                column: self.column,
                message: self.message,
            },
            Kind::NodeLimit { what, limit } => Error::NodeLimit {
                path,
                line: self.line,
                column: self.column,
                what,
                limit,
            },
            Kind::EntryLimit {
                function,
                entries,
                limit,
            } => Error::EntryLimit {
                path,
                line: self.line,
                column: self.column,
                function,
                entries,
                limit,
            },
            Kind::Internal => Error::Internal(self.message),
        }
    }
}

impl fmt::Display for Diag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}
