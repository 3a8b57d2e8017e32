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

/// Reads an input file of ours (a run folder's JSON), naming it in the error; see [`read_text`].
pub fn read_to_string(path: &std::path::Path) -> Result<String> {
    read_text(path, 1 << 30)
}

/// Reads a user's text file of at most `limit` bytes as UTF-8 (a UTF-8 byte order mark is dropped).
/// What is not such a file (missing, a folder, a device that never ends, UTF-16 or Latin-1 text) is the
/// user's input error (exit 2) with the reason.
pub fn read_text(path: &std::path::Path, limit: u64) -> Result<String> {
    use std::io::Read;
    let place = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => Error::invalid(&place, "no such file"),
        _ => Error::io(path, e),
    })?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(Error::invalid(place, "is a folder, not a file"));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| match e.raw_os_error() {
        Some(21) => Error::invalid(&place, "is a folder, not a file"), // EISDIR
        _ => Error::io(path, e),
    })?;
    if bytes.len() as u64 > limit {
        return Err(Error::invalid(place, format!("is larger than {limit} bytes")));
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(Error::invalid(place, "is UTF-16 text; save it as UTF-8"));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::invalid(
            &place,
            format!(
                "is not UTF-8 text: byte 0x{:02X} at line {line} (offset {at}) is not UTF-8 (Latin-1 or UTF-16?); save it as UTF-8",
                e.as_bytes()[at]
            ),
        )
    })?;
    Ok(text.strip_prefix('\u{feff}').map(str::to_string).unwrap_or(text))
}

/// Writes a file, naming it in the error.
pub fn write(path: &std::path::Path, contents: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, contents).map_err(|e| Error::io(path, e))
}
