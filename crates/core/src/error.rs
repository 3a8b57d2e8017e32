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
    /// A subprocess timed out, or a search gave up at its budget with no answer.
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
    Objective,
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
            Setting::Objective => "objective",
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

/// A setting's error, its name behind `dashes`: "" in the library's terms, "--" as the command line
/// says it ("--search exhaustive: ...; use --search exact or nsga2").
fn setting_text(
    setting: &Setting,
    value: &Option<String>,
    message: &str,
    instead: &Option<String>,
    dashes: &str,
) -> String {
    let name = format!("{dashes}{}", setting.name());
    let set = value.as_ref().map_or(name.clone(), |v| format!("{name} {v}"));
    let instead = instead.as_ref().map_or(String::new(), |i| format!("; use {name} {i}"));
    format!("{set}: {message}{instead}")
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The mission spec (or an events file) is malformed or violates a rule; `place` names where.
    #[error("{place}: {message}")]
    Invalid { place: String, message: String },

    /// A setting (with its value, where one is at fault) that cannot serve this mission; `instead` is
    /// the value of the same setting that can.
    #[error("{}", setting_text(setting, value, message, instead, ""))]
    Setting { setting: Setting, value: Option<String>, message: String, instead: Option<String> },

    /// Python, Java or a package is missing; `fix` is the command that installs it.
    #[error("{message}\n  fix: {fix}")]
    Environment { message: String, fix: String },

    #[error("the planner found no plan: {reason}")]
    Unsolvable { reason: String },

    #[error("{what} timed out after {seconds} s")]
    Timeout { what: String, seconds: f64 },

    /// A search stopped at its bound of time or work with no answer: nothing is proven either way.
    #[error("{what} gave up: {reason}")]
    GaveUp { what: String, reason: String },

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

    #[error("cannot write JSON: {0}")]
    Serialize(#[from] serde_json::Error),

    #[error("template {name}: {source}")]
    Template { name: String, source: minijinja::Error },

    #[error("tokio runtime: {0}")]
    Runtime(#[source] std::io::Error),

    #[error("{0}")]
    Internal(String),

    /// An error whose output folder was kept for what it holds (the spec and the engines' log).
    #[error("{source} (the engines' log: {})", log.display())]
    Logged { source: Box<Error>, log: PathBuf },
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

    /// The same error, its place within the file `file` (a spec's field, a record's line).
    pub fn in_file(self, file: &str) -> Self {
        match self {
            Error::Invalid { place, message } if !place.starts_with(file) => {
                Error::Invalid { place: format!("{file}: {place}"), message }
            }
            other => other,
        }
    }

    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// The error as the command line says it: a setting by its flag.
    pub fn for_command_line(&self) -> String {
        match self {
            Error::Setting { setting, value, message, instead } => setting_text(setting, value, message, instead, "--"),
            e => e.to_string(),
        }
    }

    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io { .. }
            | Error::Internal(_)
            | Error::Serialize(_)
            | Error::Template { .. }
            | Error::Runtime(_) => exit::INTERNAL,
            Error::Invalid { .. } | Error::Setting { .. } | Error::Environment { .. } | Error::TooLarge(_) => {
                exit::INVALID
            }
            Error::Unsolvable { .. } => exit::UNSOLVABLE,
            Error::Timeout { .. } | Error::GaveUp { .. } => exit::TIMEOUT,
            Error::NoFeasible(_) => exit::NO_FEASIBLE,
            Error::Checker(_) | Error::CheckerRefused(_) | Error::Planner(_) => exit::TOOL_FAILED,
            Error::Logged { source, .. } => source.exit_code(),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
