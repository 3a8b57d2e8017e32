//! A run from the page (`orchestrate run` itself, one at a time, ending with the editor), its
//! progress, its solutions and the adaptation of its deployed plan.

use crate::requests::{Index, Parsed};
use crate::specs::{SaveRequest, saved};
use crate::{Editor, Problem, problem, refusal};
use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use orchestrate::error::{Error, Result};
use orchestrate::run_folder::{Reading, RunFolder};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// What the page polls while a run goes on: its progress lines, then its outcome.
#[derive(Default, Clone, Serialize)]
pub struct RunState {
    running: bool,
    lines: Vec<String>,
    /// The run's summary (the CLI's table), front, report and plan, once done.
    result: Option<serde_json::Value>,
    /// The run's error, as the CLI prints it, with its exit code.
    error: Option<Failed>,
    /// The last run's folder, which the solution views read.
    #[serde(skip)]
    out: Option<PathBuf>,
}

/// The event streams open at once: a page opens one per run; more is a flood.
pub const MAX_STREAMS: usize = 8;

/// How often a quiet event stream writes a comment: more often than a connection may wait
/// (`connections::IDLE`), so that a stream is never closed as idle.
const KEEP_ALIVE: Duration = Duration::from_secs(5);

fn busy() -> Response {
    refusal(StatusCode::CONFLICT, "run", "a run or an adaptation is going on; wait for it to end, or cancel it")
}

impl Editor {
    /// Marks a run or an adaptation as going on, unless one is (then the refusal).
    fn start(&self) -> std::result::Result<(), Response> {
        let mut state = self.run.lock().unwrap_or_else(|e| e.into_inner());
        if state.running {
            return Err(busy());
        }
        state.running = true;
        Ok(())
    }

    fn stop(&self) {
        self.run.lock().unwrap_or_else(|e| e.into_inner()).running = false;
    }

    /// The run's folder, `out/<name>` beside the spec. The name is the spec file's (a plain name, never
    /// the mission's), so the folder stays in `out`.
    fn out(&self) -> PathBuf {
        self.folder.join("out").join(self.mission_name())
    }
}

#[derive(Deserialize)]
pub struct RunRequest {
    text: String,
}

/// Saves the spec, then runs it (S0-S4, the CLI's defaults) into `out/<stem>` beside it, in a task of
/// its own; the page follows it by GET /api/run/events. One run at a time.
pub async fn start_run(
    State(editor): State<Arc<Editor>>,
    Parsed(axum::Json(request)): Parsed<axum::Json<RunRequest>>,
) -> Response {
    if let Err(refused) = editor.start() {
        return refused;
    }
    {
        let mut state = editor.run.lock().unwrap_or_else(|e| e.into_inner());
        *state = RunState { running: true, out: state.out.take(), ..RunState::default() };
    }
    let save = SaveRequest { file: None, text: request.text, replace: false };
    let spec = match saved(&editor, &save) {
        Ok(file) => editor.folder.join(file),
        Err((status, e)) => {
            editor.stop();
            return problem(status, &e);
        }
    };
    let (cancel, cancelled) = tokio::sync::oneshot::channel();
    *editor.cancel.lock().unwrap_or_else(|e| e.into_inner()) = Some(cancel);
    let worker = editor.clone();
    tokio::spawn(async move {
        let outcome = run(&worker, &spec, cancelled).await;
        let mut state = worker.run.lock().unwrap_or_else(|e| e.into_inner());
        state.running = false;
        match outcome {
            Ok((out, result)) => {
                state.out = Some(out);
                state.result = Some(result);
            }
            Err(e) => state.error = Some(e),
        }
    });
    (StatusCode::ACCEPTED, axum::Json(serde_json::json!({ "started": true }))).into_response()
}

/// How a run failed: the exit code, and what it said (the CLI's message, or why it was stopped).
type Failed = (i32, String);

fn failed(e: Error) -> Failed {
    (e.exit_code(), e.to_string())
}

/// The longest a run from the page may take before it is stopped as a cancel stops it.
const RUN_LIMIT: Duration = Duration::from_secs(3600);

/// How long a stopped run may take to end its processes and remove its partial output.
const GRACE: Duration = Duration::from_secs(10);

/// `orchestrate run` on the spec, as a user runs it: its progress lines (stderr) go to the page. A
/// cancel, or the limit, sends it SIGTERM, so that it ends its own processes and removes its partial
/// output as on a terminal's Ctrl-C; what has not ended after [`GRACE`] is killed.
async fn run(
    editor: &Arc<Editor>,
    spec: &Path,
    cancelled: tokio::sync::oneshot::Receiver<()>,
) -> std::result::Result<(PathBuf, serde_json::Value), Failed> {
    let out = editor.out();
    runs_folder(&editor.folder).map_err(failed)?;
    let program = std::env::current_exe().map_err(|e| failed(Error::io(Path::new("orchestrate"), e)))?;
    let temp = std::env::temp_dir();
    let said = progress_file(&temp).map_err(|e| failed(Error::io(&temp, e)))?;
    let stderr = said.try_clone().map_err(|e| failed(Error::io(&temp, e)))?;
    let mut child = command(&program, spec, &out).stderr(stderr).spawn().map_err(|e| failed(Error::io(&program, e)))?;
    let (ended, follower) = follow(editor.clone(), said);
    let stop = tokio::select! {
        status = child.wait() => Ok(status.map_err(|e| failed(Error::io(&program, e)))?),
        _ = cancelled => Err("cancelled"),
        _ = tokio::time::sleep(RUN_LIMIT) => Err("stopped at the editor's limit of an hour"),
    };
    let status = match stop {
        Ok(status) => status,
        Err(why) => {
            if let Some(pid) = child.id() {
                // SAFETY: kill(2) on the child this task started and has not reaped.
                unsafe {
                    libc::kill(pid as libc::pid_t, libc::SIGTERM);
                }
            }
            let status = match tokio::time::timeout(GRACE, child.wait()).await {
                Ok(status) => status.ok(),
                Err(_) => {
                    // Its drivers end their own processes when their standard input closes.
                    let _ = child.kill().await;
                    None
                }
            };
            let _ = ended.send(());
            let _ = follower.await;
            let code = status.and_then(|s| s.code()).unwrap_or(143);
            return Err((code, format!("the run was {why}")));
        }
    };
    let _ = ended.send(());
    let _ = follower.await;
    if !status.success() {
        let said = editor.run.lock().unwrap_or_else(|e| e.into_inner()).lines.clone();
        let message = said.iter().rev().find(|l| !l.starts_with('[')).cloned().unwrap_or_default();
        return Err((status.code().unwrap_or(1), message));
    }
    // The run folder read back as every command reads it (RunFolder), then its figure.
    let folder = RunFolder::read(&out, Reading::Run).map_err(failed)?;
    let svg = orchestrate::files::read_record(&out.join("pareto.svg")).map_err(failed)?;
    let result = serde_json::json!({
        "summary": orchestrate::report::summary_table(&folder.run.report),
        "pareto": folder.run.report,
        "plan": folder.run.plan,
        "pareto_svg": svg,
        "out": out.strip_prefix(&editor.folder).unwrap_or(&out).display().to_string(),
    });
    Ok((out, result))
}

/// The run's stderr: a file of its own in `temp`, removed from the folder at once, that the editor
/// reads as it grows (see [`follow`]). Not a pipe: the editor's end would break a pipe, and the run,
/// which says on stderr that it stops, would then fail to stop on the SIGTERM it gets (see
/// [`command`]) and run on to its end.
fn progress_file(temp: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let path = temp.join(format!(".orchestrate-edit-{:032x}", rand::random::<u128>()));
    let file = std::fs::OpenOptions::new().read(true).append(true).create_new(true).mode(0o600).open(&path)?;
    std::fs::remove_file(&path)?;
    Ok(file)
}

/// Moves the run's lines from its stderr file into the page's state every 100 ms, and the last ones
/// once told that the run has ended.
fn follow(editor: Arc<Editor>, said: std::fs::File) -> (tokio::sync::oneshot::Sender<()>, tokio::task::JoinHandle<()>) {
    let (ended, mut end) = tokio::sync::oneshot::channel();
    let follower = tokio::spawn(async move {
        let (mut read, mut partial) = (0, Vec::new());
        loop {
            let last = tokio::select! {
                _ = &mut end => true,
                _ = tokio::time::sleep(Duration::from_millis(100)) => false,
            };
            let lines = new_lines(&said, &mut read, &mut partial, last);
            editor.run.lock().unwrap_or_else(|e| e.into_inner()).lines.extend(lines);
            if last {
                return;
            }
        }
    });
    (ended, follower)
}

/// The lines of `file` past `read` bytes, whole (the rest of a line waits in `partial`, unless `last`).
fn new_lines(file: &std::fs::File, read: &mut u64, partial: &mut Vec<u8>, last: bool) -> Vec<String> {
    use std::os::unix::fs::FileExt;
    let mut buffer = [0u8; 8192];
    while let Ok(n @ 1..) = file.read_at(&mut buffer, *read) {
        *read += n as u64;
        partial.extend_from_slice(&buffer[..n]);
    }
    let whole = if last { partial.len() } else { partial.iter().rposition(|&b| b == b'\n').map_or(0, |at| at + 1) };
    let text = String::from_utf8_lossy(&partial[..whole]).into_owned();
    partial.drain(..whole);
    text.lines().map(str::to_string).collect()
}

/// `out` beside the spec, where the runs go, may be missing or a folder, never a link: through one,
/// the run's folder would be elsewhere than the page says. (`orchestrate run --out` itself refuses
/// what is at `out/<name>`: a link, a file, a folder it did not write, one an adapt session holds.)
fn runs_folder(folder: &Path) -> Result<()> {
    let out = folder.join("out");
    match std::fs::symlink_metadata(&out) {
        Ok(m) if m.file_type().is_symlink() => Err(Error::invalid(
            out.display().to_string(),
            "is a symbolic link; the editor's runs go into out/<name> beside the spec, so make it a folder",
        )),
        _ => Ok(()),
    }
}

/// The run's command: in a process group of its own (a terminal's Ctrl-C reaches the editor, which
/// ends the run), and sent SIGTERM when the editor ends, however it ends (even by SIGKILL), so that it
/// ends its processes and removes its partial output as on a cancel.
fn command(program: &Path, spec: &Path, out: &Path) -> tokio::process::Command {
    let mut command = tokio::process::Command::new(program);
    command
        .arg("run")
        .arg("--spec")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .process_group(0);
    let editor = std::process::id() as libc::pid_t;
    // SAFETY: prctl(2) and getppid(2) are async-signal-safe, as a hook between fork and exec must be.
    // The death signal comes when the thread that spawned the child ends: a worker thread of the
    // editor's runtime, which lasts as long as the editor.
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The editor ended before the death signal was asked for: no run.
            if libc::getppid() != editor {
                return Err(std::io::Error::other("the editor has ended"));
            }
            Ok(())
        });
    }
    command
}

/// Stops the run going on (see `run`).
pub async fn cancel(State(editor): State<Arc<Editor>>) -> Response {
    let cancel = editor.cancel.lock().unwrap_or_else(|e| e.into_inner()).take();
    match cancel.map(|c| c.send(())) {
        Some(Ok(())) => axum::Json(serde_json::json!({ "cancelling": true })).into_response(),
        _ => refusal(StatusCode::CONFLICT, "run", "no run is going on"),
    }
}

impl Editor {
    /// The last run's folder, once a run has made one, and while it is still that folder: one
    /// replaced since by a link (to another run's folder, say) is neither read nor adapted (written).
    fn last_run(&self) -> std::result::Result<PathBuf, Response> {
        let out = self.run.lock().unwrap_or_else(|e| e.into_inner()).out.clone();
        let out = out.ok_or_else(|| refusal(StatusCode::CONFLICT, "run", "no run has finished yet"))?;
        let a_folder = std::fs::symlink_metadata(&out).is_ok_and(|m| m.is_dir());
        if !a_folder || runs_folder(&self.folder).is_err() {
            let shown = out.strip_prefix(&self.folder).unwrap_or(&out).display().to_string();
            return Err(refusal(
                StatusCode::CONFLICT,
                "run",
                format!("{shown} is no longer the run's folder; run again"),
            ));
        }
        Ok(out)
    }
}

/// A solution of the last run: its bounds, P and E, and its timeline.
pub async fn solution(State(editor): State<Arc<Editor>>, Index(n): Index) -> Response {
    let out = match editor.last_run() {
        Ok(out) => out,
        Err(refused) => return refused,
    };
    let shown = RunFolder::read(&out, Reading::Run).and_then(|folder| {
        let timeline = orchestrate::report::html::solution_timeline(&folder, n)?;
        Ok(serde_json::json!({ "solution": folder.run.report.solutions[n], "timeline": timeline }))
    });
    match shown {
        Ok(json) => axum::Json(json).into_response(),
        Err(e) => problem(StatusCode::BAD_REQUEST, &e),
    }
}

/// The behaviour tree of a solution of the last run, as `orchestrate export --solution N` writes it.
pub async fn behaviour_tree(State(editor): State<Arc<Editor>>, Index(n): Index) -> Response {
    let out = match editor.last_run() {
        Ok(out) => out,
        Err(refused) => return refused,
    };
    let tree = orchestrate::export::deployment(&out, Some(n)).and_then(|d| orchestrate::export::behaviour_tree(&d));
    match tree {
        Ok(xml) => {
            let name = format!("attachment; filename=\"behaviortree-{n}.xml\"");
            ([(header::CONTENT_TYPE, "application/xml".to_string()), (header::CONTENT_DISPOSITION, name)], xml)
                .into_response()
        }
        Err(e) => problem(StatusCode::BAD_REQUEST, &e),
    }
}

#[derive(Deserialize)]
pub struct AdaptRequest {
    /// The events so far, as `adapt --events` reads them; the session is replayed from the run's
    /// deployed plan each time.
    events: Vec<serde_json::Value>,
}

/// Algorithm 1 on the last run, as `orchestrate adapt --run out/<name> --events` decides it: the
/// decisions with their reasons (adaptation.json's and the table's), the run's report rendered anew.
/// An event refused (422) comes with the decisions before it and the error at its place
/// (`events[3].value`), as the CLI decides and says it.
pub async fn adapt(
    State(editor): State<Arc<Editor>>,
    Parsed(axum::Json(request)): Parsed<axum::Json<AdaptRequest>>,
) -> Response {
    let out = match editor.last_run() {
        Ok(out) => out,
        Err(refused) => return refused,
    };
    if let Err(refused) = editor.start() {
        return refused;
    }
    let worker = editor.clone();
    let decided = tokio::task::spawn_blocking(move || {
        let decided = adapted(&out, &request.events);
        worker.stop();
        decided
    })
    .await;
    match decided {
        Ok(Ok((json, refused))) => {
            let status = if refused { StatusCode::UNPROCESSABLE_ENTITY } else { StatusCode::OK };
            (status, axum::Json(json)).into_response()
        }
        Ok(Err(e)) => problem(StatusCode::UNPROCESSABLE_ENTITY, &e),
        Err(e) => problem(StatusCode::INTERNAL_SERVER_ERROR, &Error::Internal(e.to_string())),
    }
}

/// The decisions on `events` (and whether one was refused).
fn adapted(out: &Path, events: &[serde_json::Value]) -> Result<(serde_json::Value, bool)> {
    let text = serde_json::to_string(events).map_err(|e| Error::invalid("events", e.to_string()))?;
    let sets = orchestrate::adapt::read_events(&text)?;
    let mut monitor = orchestrate::monitor::Monitor::open(out, orchestrate::adapt::AdaptConfig::default())?;
    let mut session = orchestrate::session::Session::default();
    let status = monitor.replay(sets, &mut session);
    orchestrate::report::html::write_report(out)?;
    let error = status.err().map(|e| Problem::from(&e));
    let refused = error.is_some();
    let json = serde_json::json!({
        "table": monitor.log().table(),
        "decisions": monitor.log().decisions,
        "error": error,
    });
    Ok((json, refused))
}

/// What an event stream sends next.
enum Next {
    Line(String),
    Done(RunState),
    Wait,
}

/// The run's progress as server-sent events: each new line (`line`), then its end (`done`, the
/// state as GET /api/run gives it). Looked at every 100 ms; a page that connects late gets every line.
/// At most [`MAX_STREAMS`] at once (429 past them).
pub async fn run_events(State(editor): State<Arc<Editor>>) -> Response {
    use axum::response::sse::{Event, KeepAlive, Sse};
    let Ok(slot) = editor.streams.clone().try_acquire_owned() else {
        let why = format!("{MAX_STREAMS} event streams are open already; close another page of the editor");
        return refusal(StatusCode::TOO_MANY_REQUESTS, "/api/run/events", why);
    };
    let start = (editor, slot, 0usize, false);
    let stream = futures::stream::unfold(start, |(editor, slot, sent, ended)| async move {
        if ended {
            return None;
        }
        loop {
            let next = {
                let state = editor.run.lock().unwrap_or_else(|e| e.into_inner());
                match state.lines.get(sent) {
                    Some(line) => Next::Line(line.clone()),
                    None if !state.running => Next::Done(state.clone()),
                    None => Next::Wait,
                }
            };
            match next {
                // One line of the CLI's stderr is one event's data, which may hold no line break.
                Next::Line(line) => {
                    let event = Event::default().event("line").data(line.replace(['\n', '\r'], " "));
                    return Some((Ok::<_, std::convert::Infallible>(event), (editor, slot, sent + 1, false)));
                }
                Next::Done(state) => {
                    let event = Event::default().event("done").json_data(&state).unwrap_or_default();
                    return Some((Ok(event), (editor, slot, sent, true)));
                }
                Next::Wait => tokio::time::sleep(Duration::from_millis(100)).await,
            }
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::new().interval(KEEP_ALIVE)).into_response()
}

pub async fn poll_run(State(editor): State<Arc<Editor>>) -> Response {
    let state = editor.run.lock().unwrap_or_else(|e| e.into_inner()).clone();
    axum::Json(state).into_response()
}
