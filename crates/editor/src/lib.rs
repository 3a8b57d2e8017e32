//! `orchestrate edit`: one page on the loopback interface that edits a mission spec, checks it by S0
//! as the CLI does, saves it by the rules of orchestrate's outputs and runs it (S0-S4).
//!
//! Secure by default: the server binds 127.0.0.1 on a free port; every request carries the random
//! token of the printed URL (`?token=`, or the `x-orchestrate-token` header), names this server in
//! its Host, and comes from no other origin (`requests`); bodies, connections and event streams are
//! bounded (`requests`, `connections`); the only files it reads or writes are regular spec files in
//! the spec's folder, named without a path (`specs`); one run at a time, which ends with the editor
//! (`runs`). Every refusal is a [`Problem`]: its place, the message and a fitting HTTP status.

mod connections;
mod requests;
mod runs;
mod specs;

use axum::Router;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{StatusCode, header};
use axum::middleware;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use orchestrate::error::{Error, Result};
use serde::Serialize;
use std::net::{Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

const PAGE: &str = include_str!("../../../templates/editor/editor.html");
const SCRIPT: &str = include_str!("../../../templates/editor/editor.js");
const STYLE: &str = include_str!("../../../templates/editor/editor.css");

/// The editor of one spec file.
pub(crate) struct Editor {
    /// The spec's folder: the only one whose files the editor touches.
    folder: PathBuf,
    /// The spec's file name in it.
    file: String,
    token: String,
    /// The Host values that name this server, and the origins its page has.
    hosts: [String; 2],
    origins: [String; 2],
    run: Mutex<runs::RunState>,
    /// Stops the run going on.
    cancel: Mutex<Option<tokio::sync::oneshot::Sender<()>>>,
    /// The event streams that may be open at once (see `runs::run_events`).
    streams: Arc<tokio::sync::Semaphore>,
}

/// A server bound and ready: its URL (with the token), and the future that serves until dropped.
pub struct Bound {
    pub url: String,
    pub address: SocketAddr,
    listener: connections::Listener,
    app: Router,
}

impl Bound {
    pub async fn serve(self) -> Result<()> {
        let app = self.app.into_make_service_with_connect_info::<connections::Activity>();
        axum::serve(self.listener, app).await.map_err(|e| Error::io(Path::new("orchestrate edit"), e))
    }
}

/// Binds the editor of `spec` (a new file where none is there) to 127.0.0.1 on a free port.
pub async fn bind(spec: &Path) -> Result<Bound> {
    let name = spec.file_name().and_then(|n| n.to_str()).filter(|n| specs::plain_name(n).is_some());
    let file = name.ok_or_else(|| Error::invalid(spec.display().to_string(), "is not a spec file name (NAME.json)"))?;
    let folder = match spec.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let folder = folder.canonicalize().map_err(|e| Error::io(&folder, e))?;
    // What the page could neither read nor save (a link, a FIFO, a folder) is refused before serving.
    specs::entry(&folder, file)?.readable(file)?;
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
        streams: Arc::new(tokio::sync::Semaphore::new(runs::MAX_STREAMS)),
    });
    let app = Router::new()
        .route("/", get(page))
        .route("/editor.js", get(|| async { ([(header::CONTENT_TYPE, "text/javascript")], SCRIPT) }))
        .route("/editor.css", get(|| async { ([(header::CONTENT_TYPE, "text/css")], STYLE) }))
        .route("/api/spec", get(specs::read_spec))
        .route("/api/check", post(specs::check))
        .route("/api/save", post(specs::save))
        .route("/api/run", post(runs::start_run).get(runs::poll_run))
        .route("/api/cancel", post(runs::cancel))
        .route("/api/run/events", get(runs::run_events))
        .route("/api/solution", get(runs::solution))
        .route("/api/behaviortree", get(runs::behaviour_tree))
        .route("/api/adapt", post(runs::adapt))
        .fallback(requests::no_such_page)
        .method_not_allowed_fallback(requests::no_such_method)
        // The last layer added is the first to see a request: the guard, then the body, then the handler.
        .layer(middleware::from_fn(requests::handling))
        .layer(middleware::from_fn(requests::bounded_body))
        .layer(middleware::from_fn_with_state(editor.clone(), requests::guard))
        .layer(DefaultBodyLimit::max(requests::MAX_BODY))
        .with_state(editor);
    let listener = connections::Listener::new(listener);
    Ok(Bound { url: format!("http://127.0.0.1:{port}/?token={token}"), address, listener, app })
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

/// An error as the page shows it: its place (a spec path such as `agents[1].tasks[0].cost`, a request's
/// header or parameter, a file) where it has one, the CLI's message, and its exit code.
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

/// Every error response of the editor: a [`Problem`] as JSON, with its HTTP status.
fn problem(status: StatusCode, e: &Error) -> Response {
    (status, axum::Json(Problem::from(e))).into_response()
}

/// A refusal at `place` with this status.
fn refusal(status: StatusCode, place: &str, why: impl Into<String>) -> Response {
    problem(status, &Error::invalid(place, why))
}
