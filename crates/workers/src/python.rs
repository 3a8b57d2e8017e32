//! The Python environment that runs the planner and Storm drivers.
//!
//! The drivers are compiled into the binary and written to a private temporary folder on first use
//! (removed at exit), so an installed `orchestrate` needs only the interpreter: `ORCHESTRATE_PYTHON` if set, else the
//! project's `.venv` (made by scripts/setup.sh) next to the binary's build folder or the source tree.

use orchestrate_core::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const PLAN_DRIVER: &str = include_str!("../../../scripts/plan.py");
const STORM_WORKER: &str = include_str!("../../../scripts/storm_worker.py");
const DRIVER_IO: &str = include_str!("../../../scripts/driver_io.py");
const ROUTING: &str = include_str!("../../../scripts/routing.py");

/// The command a user runs to install what is missing.
pub const SETUP_COMMAND: &str = "bash scripts/setup.sh";

pub fn interpreter() -> PathBuf {
    if let Some(p) = std::env::var_os("ORCHESTRATE_PYTHON").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let mut candidates = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        // target/{debug,release}/orchestrate -> the repository root is two folders up.
        for up in exe.ancestors().skip(1).take(4) {
            candidates.push(up.join(".venv/bin/python"));
        }
    }
    candidates.push(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join(".venv/bin/python"));
    candidates.into_iter().find(|p| p.exists()).unwrap_or_else(|| PathBuf::from("python3"))
}

#[derive(Debug, Clone, Copy)]
pub enum Driver {
    Plan,
    StormWorker,
}

impl Driver {
    /// A failure of the tool this driver serves.
    pub fn error(self, message: String) -> Error {
        match self {
            Driver::Plan => Error::Planner(message),
            Driver::StormWorker => Error::Checker(message),
        }
    }
}

/// The path of a driver script, written once per process.
pub fn driver(which: Driver) -> Result<PathBuf> {
    static DIR: OnceLock<std::result::Result<tempfile::TempDir, String>> = OnceLock::new();
    let dir = DIR
        .get_or_init(|| {
            let dir = tempfile::Builder::new().prefix("orchestrate-py").tempdir().map_err(|e| e.to_string())?;
            // A static is never dropped: the folder goes at exit or on a signal instead.
            crate::process::remove_at_exit(dir.path());
            for (name, text) in [
                ("plan.py", PLAN_DRIVER),
                ("storm_worker.py", STORM_WORKER),
                ("driver_io.py", DRIVER_IO),
                ("routing.py", ROUTING),
            ] {
                std::fs::write(dir.path().join(name), text).map_err(|e| e.to_string())?;
            }
            Ok(dir)
        })
        .as_ref()
        .map_err(|e| Error::Internal(format!("cannot write the Python drivers: {e}")))?;
    let name = match which {
        Driver::Plan => "plan.py",
        Driver::StormWorker => "storm_worker.py",
    };
    Ok(dir.path().join(name))
}

/// The error for an interpreter or package that cannot be started or imported, unless an address-space
/// limit is why.
pub fn missing(what: impl std::fmt::Display) -> Error {
    let what = what.to_string();
    if let Some(limited) = crate::process::address_space_limited("a Python worker", &what) {
        return limited;
    }
    Error::Environment {
        message: format!("the Python environment is not ready: {what} (interpreter {})", interpreter().display()),
        fix: SETUP_COMMAND.to_string(),
    }
}

/// The error for a driver that exited without its answer: an address-space limit that starved it is
/// named; the interpreter could not run it (not a Python with the packages, a missing file) is the
/// environment's fault; anything else is the tool's.
pub fn failed(driver: Driver, python: &Path, status: std::process::ExitStatus, stderr: &str) -> Error {
    let stderr = stderr.trim();
    let who = match driver {
        Driver::Plan => "the planner's worker",
        Driver::StormWorker => "the Storm worker",
    };
    if let Some(limited) = crate::process::address_space_limited(who, stderr) {
        return limited;
    }
    // Killed from outside (by a user, the OOM killer, a limit): the environment is not at fault.
    if let Some(signal) = std::os::unix::process::ExitStatusExt::signal(&status) {
        let said = if stderr.is_empty() { String::new() } else { format!("; it said {stderr:?}") };
        return driver.error(format!("the worker ({}) was ended by signal {signal}{said}", python.display()));
    }
    if stderr.is_empty() || stderr.contains("No module named") || stderr.contains("can't open file") {
        let said = if stderr.is_empty() { "nothing".to_string() } else { format!("{stderr:?}") };
        return Error::Environment {
            message: format!(
                "the Python interpreter {} exited ({status}) without an answer and said {said}; it must be the \
                 Python 3.11 of the project's virtual environment (ORCHESTRATE_PYTHON overrides it)",
                python.display()
            ),
            fix: SETUP_COMMAND.to_string(),
        };
    }
    driver.error(format!("the driver failed ({status}): {stderr}"))
}

/// Runs `code` under the project's interpreter, in a tree of its own, within `timeout` (`what` names
/// it in a time-out): its standard output, or why the environment could not run it.
pub fn run_code(code: &str, timeout: std::time::Duration, what: &str) -> Result<String> {
    let python = interpreter();
    let tree = crate::process::Tree::new();
    let mut command = tree.command(&python);
    command.arg("-c").arg(code).stdin(std::process::Stdio::null());
    let out = block_on(async {
        match tokio::time::timeout(timeout, command.output()).await {
            Ok(out) => out.map_err(|e| missing(format!("cannot start {}: {e}", python.display()))),
            Err(_) => Err(Error::Timeout { what: what.to_string(), seconds: timeout.as_secs_f64() }),
        }
    })?;
    if !out.status.success() {
        return Err(missing(String::from_utf8_lossy(&out.stderr).trim()));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs one subprocess exchange to completion on the one runtime (`process::runtime`).
pub fn block_on<T>(exchange: impl std::future::Future<Output = Result<T>>) -> Result<T> {
    crate::process::runtime()?.block_on(exchange)
}
