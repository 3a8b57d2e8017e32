//! The one error type of the library, and the exit code each kind maps to.
//!
//! Exit codes (documented in the README):
//! 1 internal or I/O error, 2 invalid input or missing environment, 3 planning problem unsolvable,
//! 4 a subprocess timed out, 5 no feasible solution, 6 the model checker failed.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The mission spec (or an events file) is malformed or violates a rule; `place` names where.
    #[error("{place}: {message}")]
    Invalid { place: String, message: String },

    /// Python, Java or a package is missing; `fix` is the command that installs it.
    #[error("{message}\n  fix: {fix}")]
    Environment { message: String, fix: String },

    #[error("the planner found no plan: {reason}")]
    Unsolvable { reason: String },

    #[error("{what} timed out after {seconds} s")]
    Timeout { what: String, seconds: f64 },

    #[error("{0}")]
    NoFeasible(String),

    #[error("model checker: {0}")]
    Checker(String),

    #[error("planner: {0}")]
    Planner(String),

    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    #[error("{0}")]
    Internal(String),
}

impl Error {
    pub fn invalid(place: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid { place: place.into(), message: message.into() }
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io { .. } | Error::Internal(_) => 1,
            Error::Invalid { .. } | Error::Environment { .. } => 2,
            Error::Unsolvable { .. } => 3,
            Error::Timeout { .. } => 4,
            Error::NoFeasible(_) => 5,
            Error::Checker(_) | Error::Planner(_) => 6,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// Reads an input file, naming it in the error; a missing one is the user's input error (exit 2).
pub fn read_to_string(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => Error::invalid(path.display().to_string(), "no such file"),
        _ => Error::io(path, e),
    })
}

/// Writes a file, naming it in the error.
pub fn write(path: &std::path::Path, contents: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, contents).map_err(|e| Error::io(path, e))
}
