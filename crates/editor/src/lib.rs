//! `orchestrate edit`: one page on the loopback interface that edits a mission spec, checks it by S0
//! as the CLI does, saves it by the rules of orchestrate's outputs and runs it (S0-S4).
//!
//! Secure by default: the server binds 127.0.0.1 on a free port; every request carries the random
//! token of the printed URL (`?token=`, or the `x-orchestrate-token` header), names this server in
//! its Host, and comes from no other origin; bodies are bounded; the only files it reads or writes are
//! spec files in the spec's folder, named without a path; one run at a time.

use axum::Router;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use orchestrate::error::{Error, Result};
use orchestrate::mission::Mission;
use serde::{Deserialize, Serialize};
use std::net::{Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

const PAGE: &str = include_str!("../../../templates/editor/editor.html");
const SCRIPT: &str = include_str!("../../../templates/editor/editor.js");
const STYLE: &str = include_str!("../../../templates/editor/editor.css");

/// The largest request body: a spec is read up to orchestrate's input limit, far below this.
const MAX_BODY: usize = 4 << 20;

/// The editor of one spec file.
pub struct Editor {
    /// The spec's folder: the only one whose files the editor touches.
    folder: PathBuf,
    /// The spec's file name in it.
    file: String,
    token: String,
    /// The Host values that name this server, and the origins its page has.
    hosts: [String; 2],
    origins: [String; 2],
    run: Mutex<RunState>,
    /// Stops the run going on.
    cancel: Mutex<Option<tokio::sync::oneshot::Sender<()>>>,
}

/// What the page polls while a run goes on: its progress lines, then its outcome.
#[derive(Default, Clone, Serialize)]
struct RunState {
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

/// A server bound and ready: its URL (with the token), and the future that serves until dropped.
pub struct Bound {
    pub url: String,
    pub address: SocketAddr,
    listener: tokio::net::TcpListener,
    app: Router,
}

impl Bound {
    pub async fn serve(self) -> Result<()> {
        axum::serve(self.listener, self.app).await.map_err(|e| Error::io(Path::new("orchestrate edit"), e))
    }
}

/// Binds the editor of `spec` (a new file where none is there) to 127.0.0.1 on a free port.
pub async fn bind(spec: &Path) -> Result<Bound> {
    let name = spec.file_name().and_then(|n| n.to_str()).filter(|n| plain_name(n).is_some());
    let file = name.ok_or_else(|| Error::invalid(spec.display().to_string(), "is not a spec file name (NAME.json)"))?;
    let folder = match spec.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let folder = folder.canonicalize().map_err(|e| Error::io(&folder, e))?;
    let listener = tokio::net::TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .await
        .map_err(|e| Error::io(Path::new("127.0.0.1"), e))?;
    let address = listener.local_addr().map_err(|e| Error::io(Path::new("127.0.0.1"), e))?;
    let port = address.port();
    let token = format!("{:032x}", rand::random::<u128>());
    let editor = Arc::new(Editor {
        folder,
        file: file.to_string(),
        token: token.clone(),
        hosts: [format!("127.0.0.1:{port}"), format!("localhost:{port}")],
        origins: [format!("http://127.0.0.1:{port}"), format!("http://localhost:{port}")],
        run: Mutex::default(),
        cancel: Mutex::default(),
    });
    let app = Router::new()
        .route("/", get(page))
        .route("/editor.js", get(|| async { ([(header::CONTENT_TYPE, "text/javascript")], SCRIPT) }))
        .route("/editor.css", get(|| async { ([(header::CONTENT_TYPE, "text/css")], STYLE) }))
        .route("/api/spec", get(read_spec))
        .route("/api/check", post(check))
        .route("/api/save", post(save))
        .route("/api/run", post(start_run).get(poll_run))
        .route("/api/cancel", post(cancel))
        .route("/api/run/events", get(run_events))
        .route("/api/solution", get(solution))
        .route("/api/behaviortree", get(behaviour_tree))
        .route("/api/adapt", post(adapt))
        .layer(middleware::from_fn_with_state(editor.clone(), guard))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .with_state(editor);
    Ok(Bound { url: format!("http://127.0.0.1:{port}/?token={token}"), address, listener, app })
}

/// A bare file name NAME.json, no path: the only names the editor reads or writes.
fn plain_name(name: &str) -> Option<&str> {
    let ok = name.ends_with(".json")
        && name.len() > 5
        && !name.starts_with('.')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    ok.then_some(name)
}

/// Refuses a request without the token, naming another host, or sent from another origin (a page
/// elsewhere, or DNS rebinding to this port).
async fn guard(State(editor): State<Arc<Editor>>, request: Request, next: Next) -> Response {
    let headers = request.headers();
    let text = |name: header::HeaderName| headers.get(name).and_then(|v| v.to_str().ok());
    if !text(header::HOST).is_some_and(|h| editor.hosts.iter().any(|x| x == h)) {
        return refused("the Host does not name this server");
    }
    if text(header::ORIGIN).is_some_and(|o| !editor.origins.iter().any(|x| x == o)) {
        return refused("the request comes from another origin");
    }
    if headers.get("sec-fetch-site").is_some_and(|s| s == "cross-site") {
        return refused("the request comes from another site");
    }
    let query = request.uri().query().unwrap_or("");
    let given = query
        .split('&')
        .find_map(|kv| kv.strip_prefix("token="))
        .or_else(|| headers.get("x-orchestrate-token").and_then(|v| v.to_str().ok()));
    if !given.is_some_and(|t| same(t.as_bytes(), editor.token.as_bytes())) {
        return refused("no valid token: open the URL orchestrate edit printed");
    }
    next.run(request).await
}

/// Equal, in time independent of where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

fn refused(why: &str) -> Response {
    (StatusCode::FORBIDDEN, why.to_string()).into_response()
}

/// The page, its script and style named with the token (every request carries it).
async fn page(State(editor): State<Arc<Editor>>) -> Response {
    let headers = [
        (header::CONTENT_TYPE, "text/html; charset=utf-8"),
        // Nothing but this server: no CDN, no inline script, no frame around it.
        (
            header::CONTENT_SECURITY_POLICY,
            "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; \
             connect-src 'self'; frame-ancestors 'none'",
        ),
    ];
    (headers, PAGE.replace("{{token}}", &editor.token)).into_response()
}

/// An error as the page shows it: its place (a spec path such as `agents[1].tasks[0].cost`) where it
/// has one, the CLI's message, and its exit code.
#[derive(Serialize)]
struct Problem {
    place: Option<String>,
    message: String,
    exit_code: i32,
}

impl From<&Error> for Problem {
    fn from(e: &Error) -> Problem {
        let place = match e {
            Error::Invalid { place, .. } => Some(place.clone()),
            _ => None,
        };
        Problem { place, message: e.to_string(), exit_code: e.exit_code() }
    }
}

fn problem(status: StatusCode, e: &Error) -> Response {
    (status, axum::Json(Problem::from(e))).into_response()
}

impl Editor {
    fn path(&self, name: &str) -> Result<PathBuf> {
        let name = plain_name(name)
            .ok_or_else(|| Error::invalid("file", format!("{name} is not a spec file name in the spec's folder")))?;
        Ok(self.folder.join(name))
    }

    fn mission_name(&self) -> String {
        self.file.trim_end_matches(".json").to_string()
    }
}

#[derive(Serialize)]
struct SpecText {
    file: String,
    /// None for a new file.
    text: Option<String>,
}

async fn read_spec(State(editor): State<Arc<Editor>>) -> Response {
    let path = match editor.path(&editor.file) {
        Ok(p) => p,
        Err(e) => return problem(StatusCode::BAD_REQUEST, &e),
    };
    let text = match std::fs::symlink_metadata(&path) {
        Err(_) => None,
        Ok(_) => match orchestrate::files::read_record(&path) {
            Ok(t) => Some(t),
            Err(e) => return problem(StatusCode::UNPROCESSABLE_ENTITY, &e),
        },
    };
    axum::Json(SpecText { file: editor.file.clone(), text }).into_response()
}

/// What S0 says of a spec's text: its first error, and the fields it does not know.
#[derive(Serialize)]
struct Checked {
    error: Option<Problem>,
    warnings: Vec<String>,
}

fn s0(name: &str, text: &str) -> std::result::Result<(Mission, Vec<String>), Error> {
    let (mission, unknown) = Mission::read(name, text)?;
    Ok((mission, unknown.iter().map(ToString::to_string).collect()))
}

async fn check(State(editor): State<Arc<Editor>>, text: String) -> Response {
    let checked = match s0(&editor.mission_name(), &text) {
        Ok((_, warnings)) => Checked { error: None, warnings },
        Err(e) => Checked { error: Some(Problem::from(&e)), warnings: Vec::new() },
    };
    axum::Json(checked).into_response()
}

#[derive(Deserialize)]
struct SaveRequest {
    /// Another spec file of the folder to save as (default: the one edited).
    file: Option<String>,
    text: String,
    /// Replace a file there that is not a spec.
    #[serde(default)]
    replace: bool,
}

async fn save(State(editor): State<Arc<Editor>>, axum::Json(request): axum::Json<SaveRequest>) -> Response {
    match saved(&editor, &request) {
        Ok(file) => axum::Json(serde_json::json!({ "saved": file })).into_response(),
        Err((status, e)) => problem(status, &e),
    }
}

/// Writes a spec that S0 accepts, atomically and never through a link, over nothing but a spec
/// unless `replace`.
fn saved(editor: &Editor, request: &SaveRequest) -> std::result::Result<String, (StatusCode, Error)> {
    let file = request.file.clone().unwrap_or_else(|| editor.file.clone());
    let path = editor.path(&file).map_err(|e| (StatusCode::BAD_REQUEST, e))?;
    s0(&editor.mission_name(), &request.text).map_err(|e| (StatusCode::UNPROCESSABLE_ENTITY, e))?;
    if let Ok(meta) = std::fs::symlink_metadata(&path) {
        let a_spec =
            meta.is_file() && orchestrate::files::read_record(&path).is_ok_and(|t| Mission::read("spec", &t).is_ok());
        if meta.is_dir() || (!a_spec && !request.replace) {
            let why = "holds something that is not a mission spec; save it under another name, or replace it";
            return Err((StatusCode::CONFLICT, Error::invalid(file, why)));
        }
    }
    orchestrate::files::write_new(&path, &request.text).map_err(|e| (StatusCode::INTERNAL_SERVER_ERROR, e))?;
    Ok(file)
}

#[derive(Deserialize)]
struct RunRequest {
    text: String,
}

/// Saves the spec, then runs it (S0-S4, the CLI's defaults) into `out/<stem>` beside it, in a thread
/// of its own; the page polls GET /api/run. One run at a time.
async fn start_run(State(editor): State<Arc<Editor>>, axum::Json(request): axum::Json<RunRequest>) -> Response {
    {
        let mut state = editor.run.lock().unwrap_or_else(|e| e.into_inner());
        if state.running {
            return (StatusCode::CONFLICT, "a run is going on").into_response();
        }
        *state = RunState { running: true, out: state.out.take(), ..RunState::default() };
    }
    let save = SaveRequest { file: None, text: request.text, replace: false };
    let spec = match saved(&editor, &save) {
        Ok(file) => editor.folder.join(file),
        Err((status, e)) => {
            editor.run.lock().unwrap_or_else(|e| e.into_inner()).running = false;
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
const RUN_LIMIT: std::time::Duration = std::time::Duration::from_secs(3600);

/// `orchestrate run` on the spec, as a user runs it, in a process tree of its own: its progress lines
/// (stderr) go to the page. A cancel, or the limit, sends it SIGTERM, so that it ends its own
/// processes and removes its partial output as on a terminal's Ctrl-C, then ends what is left of the
/// tree.
async fn run(
    editor: &Arc<Editor>,
    spec: &Path,
    cancelled: tokio::sync::oneshot::Receiver<()>,
) -> std::result::Result<(PathBuf, serde_json::Value), Failed> {
    use tokio::io::AsyncBufReadExt;
    let out = editor.folder.join("out").join(editor.mission_name());
    let program = std::env::current_exe().map_err(|e| failed(Error::io(Path::new("orchestrate"), e)))?;
    let tree = orchestrate::workers::process::Tree::new();
    let mut child = tree
        .command(&program)
        .arg("run")
        .arg("--spec")
        .arg(spec)
        .arg("--out")
        .arg(&out)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| failed(Error::io(&program, e)))?;
    let stderr = child.stderr.take().expect("piped");
    let lines = editor.clone();
    let reader = tokio::spawn(async move {
        let mut stderr = tokio::io::BufReader::new(stderr).lines();
        while let Ok(Some(line)) = stderr.next_line().await {
            lines.run.lock().unwrap_or_else(|e| e.into_inner()).lines.push(line);
        }
    });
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
            let ended = tokio::time::timeout(std::time::Duration::from_secs(10), child.wait()).await;
            tree.kill();
            let _ = reader.await;
            let code = ended.ok().and_then(|s| s.ok()).and_then(|s| s.code()).unwrap_or(143);
            return Err((code, format!("the run was {why}")));
        }
    };
    let _ = reader.await;
    if !status.success() {
        let said = editor.run.lock().unwrap_or_else(|e| e.into_inner()).lines.clone();
        let message = said.iter().rev().find(|l| !l.starts_with('[')).cloned().unwrap_or_default();
        return Err((status.code().unwrap_or(1), message));
    }
    let report = orchestrate::files::read_report(&out.join("pareto.json")).map_err(failed)?;
    let read = |name: &str| orchestrate::files::read_record(&out.join(name)).map_err(failed);
    let result = serde_json::json!({
        "summary": orchestrate::report::summary_table(&report),
        "pareto": report,
        "plan": serde_json::from_str::<serde_json::Value>(&read("plan.json")?).unwrap_or_default(),
        "pareto_svg": read("pareto.svg")?,
        "out": out.strip_prefix(&editor.folder).unwrap_or(&out).display().to_string(),
    });
    Ok((out, result))
}

/// Stops the run going on (see `run`).
async fn cancel(State(editor): State<Arc<Editor>>) -> Response {
    let cancel = editor.cancel.lock().unwrap_or_else(|e| e.into_inner()).take();
    match cancel.map(|c| c.send(())) {
        Some(Ok(())) => axum::Json(serde_json::json!({ "cancelling": true })).into_response(),
        _ => (StatusCode::CONFLICT, "no run is going on").into_response(),
    }
}

#[derive(Deserialize)]
struct Pick {
    n: usize,
}

impl Editor {
    /// The last run's folder, once a run has made one.
    fn last_run(&self) -> std::result::Result<PathBuf, Error> {
        let state = self.run.lock().unwrap_or_else(|e| e.into_inner());
        state.out.clone().ok_or_else(|| Error::invalid("solution", "no run has finished yet"))
    }
}

/// A solution of the last run: its bounds, P and E, and its timeline.
async fn solution(
    State(editor): State<Arc<Editor>>,
    axum::extract::Query(pick): axum::extract::Query<Pick>,
) -> Response {
    let shown = editor.last_run().and_then(|out| {
        let report = orchestrate::files::read_report(&out.join("pareto.json"))?;
        let timeline = orchestrate::report::html::solution_timeline(&out, pick.n)?;
        Ok(serde_json::json!({ "solution": report.solutions[pick.n], "timeline": timeline }))
    });
    match shown {
        Ok(json) => axum::Json(json).into_response(),
        Err(e) => problem(StatusCode::BAD_REQUEST, &e),
    }
}

#[derive(Deserialize)]
struct AdaptRequest {
    /// The events so far, as `adapt --events` reads them; the session is replayed from the run's
    /// deployed plan each time.
    events: Vec<serde_json::Value>,
}

/// Algorithm 1 on the last run, as `orchestrate adapt --run out/<name> --events` decides it: the
/// decisions with their reasons (adaptation.json's and the table's), the run's report rendered anew.
async fn adapt(State(editor): State<Arc<Editor>>, axum::Json(request): axum::Json<AdaptRequest>) -> Response {
    let out = match editor.last_run() {
        Ok(out) => out,
        Err(e) => return problem(StatusCode::BAD_REQUEST, &e),
    };
    {
        let mut state = editor.run.lock().unwrap_or_else(|e| e.into_inner());
        if state.running {
            return (StatusCode::CONFLICT, "a run is going on").into_response();
        }
        state.running = true;
    }
    let worker = editor.clone();
    let decided = tokio::task::spawn_blocking(move || {
        let decided = adapted(&out, &request.events);
        worker.run.lock().unwrap_or_else(|e| e.into_inner()).running = false;
        decided
    })
    .await;
    match decided {
        Ok(Ok(json)) => axum::Json(json).into_response(),
        Ok(Err(e)) => problem(StatusCode::UNPROCESSABLE_ENTITY, &e),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response(),
    }
}

fn adapted(out: &Path, events: &[serde_json::Value]) -> Result<serde_json::Value> {
    let text = serde_json::to_string(events).map_err(|e| Error::invalid("events", e.to_string()))?;
    let sets = orchestrate::adapt::read_events(&text)?;
    let mut monitor = orchestrate::monitor::Monitor::open(out, orchestrate::adapt::AdaptConfig::default())?;
    let mut session = orchestrate::session::Session::default();
    let status = monitor.replay(sets, &mut session);
    orchestrate::report::html::write_report(out)?;
    Ok(serde_json::json!({
        "table": monitor.log().table(),
        "decisions": monitor.log().decisions,
        "error": status.err().map(|e| Problem::from(&e)),
    }))
}

/// The behaviour tree of a solution of the last run, as `orchestrate export --solution N` writes it.
async fn behaviour_tree(
    State(editor): State<Arc<Editor>>,
    axum::extract::Query(pick): axum::extract::Query<Pick>,
) -> Response {
    let tree = editor
        .last_run()
        .and_then(|out| orchestrate::export::behaviour_tree(&orchestrate::export::deployment(&out, Some(pick.n))?));
    match tree {
        Ok(xml) => {
            let name = format!("attachment; filename=\"behaviortree-{}.xml\"", pick.n);
            ([(header::CONTENT_TYPE, "application/xml".to_string()), (header::CONTENT_DISPOSITION, name)], xml)
                .into_response()
        }
        Err(e) => problem(StatusCode::BAD_REQUEST, &e),
    }
}

/// The run's progress as server-sent events: each new line (`line`), then its end (`done`, the
/// state as GET /api/run gives it). Looked at every 100 ms; a page that connects late gets every line.
async fn run_events(State(editor): State<Arc<Editor>>) -> Response {
    use axum::response::sse::{Event, KeepAlive, Sse};
    let stream = futures::stream::unfold((editor, 0usize, false), |(editor, sent, ended)| async move {
        if ended {
            return None;
        }
        loop {
            let state = editor.run.lock().unwrap_or_else(|e| e.into_inner()).clone();
            if let Some(line) = state.lines.get(sent) {
                // One line of the CLI's stderr is one event's data, which may hold no line break.
                let event = Event::default().event("line").data(line.replace(['\n', '\r'], " "));
                return Some((Ok::<_, std::convert::Infallible>(event), (editor, sent + 1, false)));
            }
            if !state.running {
                let event = Event::default().event("done").json_data(&state).unwrap_or_default();
                return Some((Ok(event), (editor, sent, true)));
            }
            tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::default()).into_response()
}

async fn poll_run(State(editor): State<Arc<Editor>>) -> Response {
    let state = editor.run.lock().unwrap_or_else(|e| e.into_inner()).clone();
    axum::Json(state).into_response()
}
