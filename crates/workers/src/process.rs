//! The one harness for the subprocesses orchestrate starts (the planner driver, Storm workers): each
//! runs as a process tree that ends with orchestrate, on success, timeout, error and signal.
//!
//! unified-planning starts ENHSP's JVM in a session of its own, so neither a process group nor the
//! parent link finds it. Every process a driver starts inherits its environment, though, so each tree
//! carries a unique token there (`ORCHESTRATE_TREE`), and ending the tree is ending every process
//! whose environment holds that token (Linux's /proc). When orchestrate itself is killed outright, the
//! drivers see their standard input close and end their own trees (scripts/driver_io.py).
//!
//! Files that must not outlive orchestrate (the temporary output folder, the drivers' folder) are
//! registered here too: removed on SIGINT, SIGTERM, SIGHUP, SIGQUIT and SIGXFSZ (exit 128 + the
//! signal: 130, 143, 129, 131, 153) and at exit. What SIGKILL leaves, a later run removes (output.rs).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};

/// The environment variable that marks the processes of one tree.
pub const TREE_VARIABLE: &str = "ORCHESTRATE_TREE";

#[derive(Default)]
struct Registry {
    trees: BTreeSet<String>,
    paths: BTreeSet<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry { trees: BTreeSet::new(), paths: BTreeSet::new() });

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    // A panic elsewhere must not stop the clean-up.
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// A process tree: the command it makes carries the tree's token; dropping the tree ends every
/// process that still carries it.
pub struct Tree {
    token: String,
    /// The tree's temporary folder (its TMPDIR): unified-planning leaves its files there when killed.
    temp: Option<PathBuf>,
}

impl Tree {
    pub fn new() -> Tree {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let token = format!("{}.{}", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed));
        registry().trees.insert(token.clone());
        at_exit_and_signals();
        let temp = tempfile::Builder::new().prefix("orchestrate-tree-").tempdir().ok().map(|d| d.keep());
        if let Some(t) = &temp {
            remove_at_exit(t);
        }
        Tree { token, temp }
    }

    /// A command in this tree, in a process group of its own (so a terminal's Ctrl-C reaches
    /// orchestrate, which ends the tree, and not the drivers behind its back). No death signal here:
    /// the planner driver must outlive orchestrate's death long enough to end its JVM (driver_io.py);
    /// only a process with no children of its own, a Storm worker, asks for one.
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> tokio::process::Command {
        let mut command = tokio::process::Command::new(program);
        command.env(TREE_VARIABLE, &self.token).process_group(0).kill_on_drop(true);
        if let Some(t) = &self.temp {
            command.env("TMPDIR", t);
        }
        command
    }

    /// Ends every process of the tree.
    pub fn kill(&self) {
        kill_tree(&self.token);
    }
}

impl Default for Tree {
    fn default() -> Self {
        Tree::new()
    }
}

impl Drop for Tree {
    fn drop(&mut self) {
        self.kill();
        registry().trees.remove(&self.token);
        if let Some(t) = &self.temp {
            let _ = std::fs::remove_dir_all(t);
            stop_removing(t);
        }
    }
}

/// SIGKILLs every process (but this one) whose environment holds `TREE_VARIABLE=token`, until none is
/// left (a process may start another while the first scan runs).
fn kill_tree(token: &str) {
    let needle = format!("{TREE_VARIABLE}={token}\0").into_bytes();
    let me = std::process::id();
    for _ in 0..50 {
        let Ok(entries) = std::fs::read_dir("/proc") else { return };
        let mut found = false;
        for entry in entries.flatten() {
            let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
            if pid == me {
                continue;
            }
            let Ok(environ) = std::fs::read(entry.path().join("environ")) else { continue };
            if environ.windows(needle.len()).any(|w| w == needle.as_slice()) && !is_zombie(&entry.path()) {
                found = true;
                // SAFETY: kill(2) with a pid read from /proc; at worst the process is already gone.
                unsafe {
                    libc::kill(pid as libc::pid_t, libc::SIGKILL);
                }
            }
        }
        if !found {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// A zombie has ended already; only its parent's wait can remove it.
fn is_zombie(proc_dir: &Path) -> bool {
    std::fs::read_to_string(proc_dir.join("stat"))
        .ok()
        .and_then(|stat| stat.rsplit_once(')').map(|(_, rest)| rest.trim_start().starts_with('Z')))
        .unwrap_or(false)
}

/// Removes `path` (a folder or a file) on a signal and at exit, unless [`stop_removing`] is called first.
pub fn remove_at_exit(path: &Path) {
    registry().paths.insert(path.to_path_buf());
    at_exit_and_signals();
}

/// Stops removing `path` (it has been renamed into place, or removed already).
pub fn stop_removing(path: &Path) {
    registry().paths.remove(path);
}

/// Ends every tree and removes every registered folder.
fn clean_up() {
    let (trees, paths) = {
        let mut r = registry();
        (std::mem::take(&mut r.trees), std::mem::take(&mut r.paths))
    };
    for token in &trees {
        kill_tree(token);
    }
    for path in &paths {
        match std::fs::symlink_metadata(path) {
            Ok(m) if m.is_dir() => drop(std::fs::remove_dir_all(path)),
            Ok(_) => drop(std::fs::remove_file(path)),
            Err(_) => {}
        }
    }
}

extern "C" fn clean_up_at_exit() {
    clean_up();
}

/// Installs, once, the exit hook and a thread that turns SIGINT, SIGTERM and SIGHUP into a clean-up
/// and exit 128 + the signal.
fn at_exit_and_signals() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // SAFETY: registers a plain function, called once by libc's exit().
        unsafe {
            libc::atexit(clean_up_at_exit);
        }
        use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGXFSZ};
        match signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGXFSZ]) {
            Ok(mut signals) => {
                std::thread::spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        STOPPING.store(true, Ordering::SeqCst);
                        // A closed stderr must not stop the clean-up (eprintln! would panic).
                        use std::io::Write;
                        let _ = writeln!(
                            std::io::stderr(),
                            "orchestrate: stopped by signal {signal}; ending the subprocesses"
                        );
                        clean_up();
                        std::process::exit(orchestrate_core::error::exit::SIGNALLED + signal);
                    }
                });
            }
            Err(e) => eprintln!("warning: no clean-up on signals: {e}"),
        }
    });
}

static STOPPING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The one tokio runtime of every exchange with a subprocess (the planner worker, the Storm pool, a
/// one-off Storm call), built on first use. Its threads drive the pipes (a worker's stderr is drained
/// between requests too); each caller blocks on its own exchange.
pub fn runtime() -> orchestrate_core::error::Result<&'static tokio::runtime::Runtime> {
    static RUNTIME: std::sync::OnceLock<std::result::Result<tokio::runtime::Runtime, String>> =
        std::sync::OnceLock::new();
    RUNTIME
        .get_or_init(|| {
            tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .thread_name("orchestrate-io")
                .enable_all()
                .build()
                .map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| orchestrate_core::error::Error::Runtime(std::io::Error::other(e.clone())))
}

/// How often a long wait on a subprocess says that it goes on.
const HEARTBEAT: std::time::Duration = std::time::Duration::from_secs(10);

/// Runs `work`, telling `progress` every ten seconds that `what` is still running.
pub async fn with_heartbeat<T>(
    work: impl std::future::Future<Output = T>,
    progress: &orchestrate_core::progress::Progress,
    what: &str,
) -> T {
    let start = tokio::time::Instant::now();
    let mut beats = tokio::time::interval_at(start + HEARTBEAT, HEARTBEAT);
    tokio::pin!(work);
    loop {
        tokio::select! {
            out = &mut work => return out,
            _ = beats.tick() => progress.send(orchestrate_core::progress::Event::Working {
                what: what.to_string(),
                seconds: start.elapsed().as_secs(),
            }),
        }
    }
}

/// Drops `value` (a worker, whose process tree's end scans /proc and waits) off the runtime's threads,
/// so that the other exchanges go on meanwhile.
pub async fn drop_blocking<T: Send + 'static>(value: T) {
    let _ = tokio::task::spawn_blocking(move || drop(value)).await;
}

/// The fewest open files orchestrate works with: each worker takes pipes, and tokio's child handling
/// a few descriptors of its own (below that it panics instead of failing).
const MIN_OPEN_FILES: u64 = 64;

/// Raises the soft limit of open files toward the hard one where it is below what the workers need, or
/// says that the limit (`ulimit -n`) is too low.
pub fn ensure_open_files() -> orchestrate_core::error::Result<()> {
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit and setrlimit with a struct of our own.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) != 0 || limit.rlim_cur >= 1024 {
            return Ok(());
        }
        let wanted = libc::rlimit { rlim_cur: limit.rlim_max.min(1024), rlim_max: limit.rlim_max };
        if libc::setrlimit(libc::RLIMIT_NOFILE, &wanted) == 0 {
            limit = wanted;
        }
    }
    if limit.rlim_cur < MIN_OPEN_FILES {
        return Err(orchestrate_core::error::Error::invalid(
            "ulimit -n",
            format!(
                "{} open files are allowed (hard limit {}); orchestrate's workers need {MIN_OPEN_FILES}",
                limit.rlim_cur, limit.rlim_max
            ),
        ));
    }
    Ok(())
}

/// What a program says when it cannot get memory: Python, C++, glibc, the dynamic loader (a library
/// it cannot map), the JVM and OpenBLAS.
const OUT_OF_MEMORY: [&str; 7] = [
    "MemoryError",
    "std::bad_alloc",
    "Cannot allocate memory",
    "failed to map segment",
    "Could not reserve enough space",
    "Memory allocation still failed",
    // OpenBLAS, whose threads' stacks do not fit (it then ends by SIGINT).
    "pthread_create failed",
];

/// Whether a program's words say it could not get memory.
pub fn tells_of_memory(said: &str) -> bool {
    OUT_OF_MEMORY.iter().any(|m| said.contains(m))
}

/// The error for `who`, which failed saying `said`, when that tells of memory it could not get and an
/// address-space limit (`ulimit -v`) is in force: the limit is at fault, not the environment.
pub fn address_space_limited(who: &str, said: &str) -> Option<orchestrate_core::error::Error> {
    if !tells_of_memory(said) {
        return None;
    }
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit with a struct of our own.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } != 0 || limit.rlim_cur == libc::RLIM_INFINITY {
        return None;
    }
    Some(orchestrate_core::error::Error::invalid(
        "ulimit -v",
        format!(
            "the address-space limit of {} KiB is too small for {who}, which said {:?}; raise or lift it",
            limit.rlim_cur / 1024,
            said.trim()
        ),
    ))
}

/// Installs the signal handling now, for a process that starts no tree yet but writes an output folder.
pub fn handle_signals() {
    at_exit_and_signals();
}

/// Whether a signal is ending orchestrate: what fails meanwhile (a driver killed by the clean-up) is
/// no error to report, and the exit code is the signal's. A write past `ulimit -f` fails (EFBIG) as its
/// SIGXFSZ arrives: for such an error this waits a moment for the signal's clean-up, so that the exit
/// is the signal's (153) whichever comes first.
pub fn stopping_for(error: &orchestrate_core::error::Error) -> bool {
    let too_large = matches!(error, orchestrate_core::error::Error::Io { source, .. }
        if source.raw_os_error() == Some(libc::EFBIG) || source.kind() == std::io::ErrorKind::FileTooLarge);
    let wait = if too_large { 200 } else { 0 };
    for _ in 0..wait {
        if stopping() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    stopping()
}

pub fn stopping() -> bool {
    STOPPING.load(Ordering::SeqCst)
}
