//! The Python environment that runs the planner and Storm drivers.
//!
//! The drivers are compiled into the binary and written to a private temporary folder on first use
//! (removed at exit), so an installed `orchestrate` needs only the interpreter: `ORCHESTRATE_PYTHON` if set, else the
//! project's `.venv` (made by scripts/setup.sh) next to the binary's build folder or the source tree.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const PLAN_DRIVER: &str = include_str!("../scripts/plan.py");
const STORM_WORKER: &str = include_str!("../scripts/storm_worker.py");
const DRIVER_IO: &str = include_str!("../scripts/driver_io.py");
const ROUTING: &str = include_str!("../scripts/routing.py");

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
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python"));
    candidates.into_iter().find(|p| p.exists()).unwrap_or_else(|| PathBuf::from("python3"))
}

#[derive(Debug, Clone, Copy)]
pub enum Driver {
    Plan,
    StormWorker,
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

/// A driver started as a JSON-lines worker in a process tree of its own: requests go to `stdin`,
/// replies come as `stdout`'s lines; dropping `tree` ends whatever the worker started.
pub struct Spawned {
    pub child: tokio::process::Child,
    pub tree: crate::process::Tree,
    pub stdin: tokio::process::ChildStdin,
    pub stdout: tokio::io::Lines<tokio::io::BufReader<tokio::process::ChildStdout>>,
}

/// Starts `which` under the project's interpreter, its stderr as given; `setup` adds what one
/// worker needs beyond that (the Storm worker's death signal).
pub fn spawn(
    which: Driver,
    stderr: std::process::Stdio,
    setup: impl FnOnce(&mut tokio::process::Command),
) -> Result<Spawned> {
    use tokio::io::AsyncBufReadExt;
    let python = interpreter();
    let script = driver(which)?;
    let tree = crate::process::Tree::new();
    let mut command = tree.command(&python);
    command.arg(&script).stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped()).stderr(stderr);
    setup(&mut command);
    let mut child = command.spawn().map_err(|e| match e.kind() {
        // No such interpreter, or not one that may run: the environment's fault.
        std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied => {
            missing(format!("cannot start {}: {e}", python.display()))
        }
        // Out of processes, descriptors or memory: this machine's limits, named as they are, and
        // blamed on the tool whose worker it is.
        _ => {
            let why = format!("cannot start the worker {}: {e}", python.display());
            match which {
                Driver::Plan => Error::Planner(why),
                Driver::StormWorker => Error::Checker(why),
            }
        }
    })?;
    let stdin = child.stdin.take().expect("piped stdin");
    let stdout = tokio::io::BufReader::new(child.stdout.take().expect("piped stdout")).lines();
    Ok(Spawned { child, tree, stdin, stdout })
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
pub fn failed(python: &Path, status: std::process::ExitStatus, stderr: &str) -> Error {
    let stderr = stderr.trim();
    if let Some(limited) = crate::process::address_space_limited("the planner's worker", stderr) {
        return limited;
    }
    // Killed from outside (by a user, the OOM killer, a limit): the environment is not at fault.
    if let Some(signal) = std::os::unix::process::ExitStatusExt::signal(&status) {
        let said = if stderr.is_empty() { String::new() } else { format!("; it said {stderr:?}") };
        return Error::Planner(format!("the worker ({}) was ended by signal {signal}{said}", python.display()));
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
    Error::Planner(format!("the driver failed ({status}): {stderr}"))
}

/// Runs one subprocess exchange to completion on the one runtime (`process::runtime`).
pub fn block_on<T>(exchange: impl std::future::Future<Output = Result<T>>) -> Result<T> {
    crate::process::runtime()?.block_on(exchange)
}
