//! What a request must be before a handler sees it, and how what it sends is read: every refusal a
//! [`Problem`](crate::Problem) naming the header, parameter or body at fault.

use crate::connections::Activity;
use crate::{Editor, refusal};
use axum::body::{Body, Bytes};
use axum::extract::{ConnectInfo, FromRequest, FromRequestParts, Request, State};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderName, Method, StatusCode, Uri, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use futures::StreamExt;
use std::sync::Arc;
use std::time::Duration;

/// The largest request body: a spec is read up to orchestrate's input limit, far below this.
pub const MAX_BODY: usize = 4 << 20;

/// How long a request's body may take to arrive whole (on the loopback, 4 MiB take milliseconds):
/// less than a connection may wait on its client (`connections::IDLE`), so that the refusal says why.
pub const BODY_TIME: Duration = Duration::from_secs(5);

/// The value of `key` in a query string (`a=1&key=value`), as sent (no percent-decoding).
pub fn query_value<'a>(query: Option<&'a str>, key: &str) -> Option<&'a str> {
    query?.split('&').find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
}

/// Refuses a request without the token, naming another host, or sent from another origin or site (a
/// page elsewhere, or DNS rebinding to this port), before its body is read.
pub async fn guard(State(editor): State<Arc<Editor>>, request: Request, next: Next) -> Response {
    match admitted(&editor, request.headers(), request.uri()) {
        Ok(()) => next.run(request).await,
        Err(mut refused) => {
            // Its connection goes too: it holds one of the few (`connections::MAX_CONNECTIONS`).
            refused.headers_mut().insert(header::CONNECTION, header::HeaderValue::from_static("close"));
            refused
        }
    }
}

/// The checks of [`guard`], each refusal naming the header at fault.
fn admitted(editor: &Editor, headers: &HeaderMap, uri: &Uri) -> Result<(), Response> {
    // Two of a header the checks read would let a check read one and a proxy or browser the other.
    let checked = [header::HOST, header::ORIGIN, HeaderName::from_static("sec-fetch-site"), token_header()];
    if let Some(twice) = checked.iter().find(|h| headers.get_all(*h).iter().count() > 1) {
        return Err(refusal(StatusCode::BAD_REQUEST, twice.as_str(), "is given twice; send it once"));
    }
    let text = |name: &HeaderName| headers.get(name).and_then(|v| v.to_str().ok());
    let ours = |host: &str| editor.hosts.iter().any(|x| x == host);
    // An absolute request target (`GET http://evil.example/`) names its host too.
    if !text(&header::HOST).is_some_and(ours) || uri.authority().is_some_and(|a| !ours(a.as_str())) {
        return Err(forbidden("Host", "does not name this server (127.0.0.1:PORT or localhost:PORT)"));
    }
    // Compared as bytes: an Origin that is no text is another origin too, not none.
    if headers.get(header::ORIGIN).is_some_and(|o| !editor.origins.iter().any(|x| o == x.as_str())) {
        return Err(forbidden("Origin", "is another origin than this server's"));
    }
    // Only the page itself (same-origin) or the user opening the URL (none): a page of another port
    // of this machine is `same-site`, and is refused as any other site is.
    if headers.get("sec-fetch-site").is_some_and(|s| s != "same-origin" && s != "none") {
        return Err(forbidden("Sec-Fetch-Site", "says the request comes from another site"));
    }
    let given = query_value(uri.query(), "token").or_else(|| text(&token_header()));
    if !given.is_some_and(|t| same(t.as_bytes(), editor.token.as_bytes())) {
        return Err(forbidden("token", "is missing or wrong: open the URL orchestrate edit printed"));
    }
    Ok(())
}

fn token_header() -> HeaderName {
    HeaderName::from_static("x-orchestrate-token")
}

fn forbidden(place: &str, why: &str) -> Response {
    refusal(StatusCode::FORBIDDEN, place, why)
}

/// Equal, in time independent of where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// How much of a body past [`MAX_BODY`] is read (and dropped) before the refusal is sent: a client
/// sends its whole body before it reads the answer, and one closed on it would see no answer at all.
const DRAINED: usize = 16 * MAX_BODY;

/// Reads the request's body whole before its handler runs: at most [`MAX_BODY`] bytes, refused past
/// them (413; at once where its Content-Length is past what is drained), chunked or not, within
/// [`BODY_TIME`] (408).
pub async fn bounded_body(request: Request, next: Next) -> Response {
    let (parts, body) = request.into_parts();
    let declared = parts.headers.get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    if declared.is_some_and(|n| n > DRAINED as u64) {
        return too_large();
    }
    match tokio::time::timeout(BODY_TIME, read_bounded(body)).await {
        Err(_) => refusal(
            StatusCode::REQUEST_TIMEOUT,
            "request body",
            format!("did not arrive whole within {} s", BODY_TIME.as_secs()),
        ),
        Ok(Err(response)) => response,
        Ok(Ok(bytes)) => next.run(Request::from_parts(parts, Body::from(bytes))).await,
    }
}

/// A body's bytes, or its refusal once past [`MAX_BODY`] (what follows, up to [`DRAINED`], is read and
/// dropped).
async fn read_bounded(body: Body) -> Result<Bytes, Response> {
    let mut stream = body.into_data_stream();
    let mut bytes = Vec::new();
    let mut seen = 0;
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|e| refusal(StatusCode::BAD_REQUEST, "request body", e.to_string()))?;
        seen += chunk.len();
        if seen > DRAINED {
            break;
        }
        if seen <= MAX_BODY {
            bytes.extend_from_slice(&chunk);
        }
    }
    if seen > MAX_BODY { Err(too_large()) } else { Ok(bytes.into()) }
}

fn too_large() -> Response {
    refusal(StatusCode::PAYLOAD_TOO_LARGE, "request body", format!("is larger than {MAX_BODY} bytes"))
}

/// Marks the request's connection as waiting on the editor while the handler runs (see
/// `connections`): its body has been read by then.
pub async fn handling(request: Request, next: Next) -> Response {
    let _handling = request.extensions().get::<ConnectInfo<Activity>>().map(|c| c.0.handling());
    next.run(request).await
}

/// One of axum's body extractors (JSON, text) whose refusal is a Problem at `request body`, with the
/// status axum gives it (400 for what does not parse, 415 without the JSON content type, 422 for JSON
/// of another shape); axum's own is plain text.
pub struct Parsed<T>(pub T);

impl<S: Send + Sync, T: FromRequest<S>> FromRequest<S> for Parsed<T>
where
    T::Rejection: IntoResponse,
{
    type Rejection = Response;

    async fn from_request(request: Request, state: &S) -> Result<Self, Response> {
        let response = match T::from_request(request, state).await {
            Ok(value) => return Ok(Parsed(value)),
            Err(rejection) => rejection.into_response(),
        };
        let status = response.status();
        let said = axum::body::to_bytes(response.into_body(), 64 << 10).await.unwrap_or_default();
        Err(refusal(status, "request body", String::from_utf8_lossy(&said)))
    }
}

/// The `n` of `?n=N`: the index of a solution of the last run (refused, 400 at `n`, when it is no
/// whole number from 0).
pub struct Index(pub usize);

impl<S: Send + Sync> FromRequestParts<S> for Index {
    type Rejection = Response;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Response> {
        let Some(given) = query_value(parts.uri.query(), "n") else {
            return Err(refusal(StatusCode::BAD_REQUEST, "n", "is missing: ask for ?n=INDEX"));
        };
        given.parse().map(Index).map_err(|_| {
            // What was sent, shortened: the message is for the page, not an echo of any length.
            let shown: String = given.chars().take(24).collect();
            refusal(StatusCode::BAD_REQUEST, "n", format!("{shown:?} is not the index of a solution (0, 1, 2, ...)"))
        })
    }
}

pub async fn no_such_page(uri: Uri) -> Response {
    refusal(StatusCode::NOT_FOUND, uri.path(), "is no page of the editor")
}

pub async fn no_such_method(method: Method, uri: Uri) -> Response {
    refusal(StatusCode::METHOD_NOT_ALLOWED, uri.path(), format!("does not take {method}"))
}
