//! The one error type of the library, and the exit code each kind maps to.

use std::path::PathBuf;

/// The exit codes, documented in the README's table: the one place that numbers them.
pub mod exit {
    pub const SUCCESS: i32 = 0;
    /// An internal or I/O error.
    pub const INTERNAL: i32 = 1;
    /// Invalid input (the message names the place), a bad flag, a missing environment.
    pub const INVALID: i32 = 2;
    /// The planner proved the problem unsolvable.
    pub const UNSOLVABLE: i32 = 3;
    /// A subprocess timed out.
    pub const TIMEOUT: i32 = 4;
    /// No solution (or, planning p_succ-aware, no allocation) reaches p_succ.
    pub const NO_FEASIBLE: i32 = 5;
    /// The planner or the model checker failed.
    pub const TOOL_FAILED: i32 = 6;
    /// Stopped by a signal: 128 + the signal (129 SIGHUP, 130 SIGINT, 143 SIGTERM).
    pub const SIGNALLED: i32 = 128;
}

/// A setting of a run, in the library's terms; the command line sets each with the flag of its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    Checker,
    Planner,
    Search,
    Population,
    Runs,
    Confidence,
    Agents,
    MaxDistance,
    Events,
}

impl Setting {
    /// The setting's name, which is its flag's without the dashes.
    pub fn name(self) -> &'static str {
        match self {
            Setting::Checker => "checker",
            Setting::Planner => "planner",
            Setting::Search => "search",
            Setting::Population => "population",
            Setting::Runs => "runs",
            Setting::Confidence => "confidence",
            Setting::Agents => "agents",
            Setting::MaxDistance => "max-distance",
            Setting::Events => "events",
        }
    }
}

/// "name value" of a setting, as `Error::Setting` shows it; the command line writes "--name value".
fn setting_with(setting: &Setting, value: &Option<String>) -> String {
    match value {
        Some(v) => format!("{} {v}", setting.name()),
        None => setting.name().to_string(),
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The mission spec (or an events file) is malformed or violates a rule; `place` names where.
    #[error("{place}: {message}")]
    Invalid { place: String, message: String },

    /// A setting (with its value, where one is at fault) that cannot serve this mission; `instead` is
    /// the value of the same setting that can.
    #[error("{}: {message}{}", setting_with(setting, value), instead.as_ref().map_or(String::new(), |i| format!("; use {} {i}", setting.name())))]
    Setting { setting: Setting, value: Option<String>, message: String, instead: Option<String> },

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

    /// The model checker refused a request for good (malformed, or naming what the program lacks): a
    /// fresh worker would refuse it too.
    #[error("model checker refused the request: {0}")]
    CheckerRefused(String),

    /// Storm stopped building a model past its state limit.
    #[error("model checker: {0}")]
    TooLarge(String),

    #[error("planner: {0}")]
    Planner(String),

    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    /// One of our JSON files (run.json, pareto.json, ...) that does not read back.
    #[error("{place}: {source}")]
    Json { place: String, source: serde_json::Error },

    #[error("cannot write JSON: {0}")]
    Serialize(#[from] serde_json::Error),

    #[error("template {name}: {source}")]
    Template { name: String, source: minijinja::Error },

    /// A pipe to a worker (Storm's) broke.
    #[error("{what}: {source}")]
    Pipe { what: String, source: std::io::Error },

    #[error("tokio runtime: {0}")]
    Runtime(#[source] std::io::Error),

    #[error("{0}")]
    Internal(String),
}

impl Error {
    pub fn invalid(place: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid { place: place.into(), message: message.into() }
    }

    /// The setting `setting` (at `value`, if given) cannot serve: `message` says why.
    pub fn setting(setting: Setting, value: Option<&str>, message: impl Into<String>) -> Self {
        Error::Setting { setting, value: value.map(str::to_string), message: message.into(), instead: None }
    }

    /// The same error, with the value of its setting that would serve.
    pub fn instead(self, value: impl Into<String>) -> Self {
        match self {
            Error::Setting { setting, value: v, message, .. } => {
                Error::Setting { setting, value: v, message, instead: Some(value.into()) }
            }
            other => other,
        }
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io { .. }
            | Error::Internal(_)
            | Error::Serialize(_)
            | Error::Template { .. }
            | Error::Runtime(_) => exit::INTERNAL,
            Error::Invalid { .. }
            | Error::Setting { .. }
            | Error::Json { .. }
            | Error::Environment { .. }
            | Error::TooLarge(_) => exit::INVALID,
            Error::Unsolvable { .. } => exit::UNSOLVABLE,
            Error::Timeout { .. } => exit::TIMEOUT,
            Error::NoFeasible(_) => exit::NO_FEASIBLE,
            Error::Checker(_) | Error::CheckerRefused(_) | Error::Planner(_) | Error::Pipe { .. } => exit::TOOL_FAILED,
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
