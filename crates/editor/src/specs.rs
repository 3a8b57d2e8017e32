//! The spec files of the spec's folder: the only files the editor reads or writes. Each is named
//! NAME.json without a path, is read only when it is a regular file of the folder (never through a
//! link, nor a FIFO that would block), and is written atomically, never through a link nor into a
//! FIFO, socket or device.

use crate::requests::{MAX_BODY, Parsed};
use crate::{Editor, Problem, problem};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use orchestrate::error::{Error, Result};
use orchestrate::mission::Mission;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// A bare file name NAME.json, no path, that the file system takes (at most 255 bytes): the only
/// names the editor reads or writes.
pub fn plain_name(name: &str) -> Option<&str> {
    let ok = name.ends_with(".json")
        && name.len() > 5
        && name.len() <= 255
        && !name.starts_with('.')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    ok.then_some(name)
}

/// What a name of the folder holds, not following a link.
pub enum Entry {
    Absent,
    File,
    Link,
    /// A folder, a FIFO, a socket or a device, named.
    Other(&'static str),
}

pub fn entry(folder: &Path, name: &str) -> Result<Entry> {
    let path = folder.join(name);
    let meta = match std::fs::symlink_metadata(&path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Entry::Absent),
        Err(e) => return Err(Error::io(&path, e)),
    };
    let kind = meta.file_type();
    Ok(match orchestrate::files::not_a_file(kind) {
        Some(what) => Entry::Other(what),
        None if kind.is_symlink() => Entry::Link,
        None => Entry::File,
    })
}

impl Entry {
    /// Whether there is a file to read (none: a new spec), or why what is there is not read.
    pub fn readable(&self, name: &str) -> Result<bool> {
        let why = match self {
            Entry::Absent => return Ok(false),
            Entry::File => return Ok(true),
            Entry::Link => {
                "is a symbolic link; the editor reads only its folder's files: edit the file it names".into()
            }
            Entry::Other(what) => format!("is {what}, not a file; give a spec file"),
        };
        Err(Error::invalid(name, why))
    }
}

impl Editor {
    fn path(&self, name: &str) -> Result<std::path::PathBuf> {
        let name = plain_name(name)
            .ok_or_else(|| Error::invalid("file", format!("{name} is not a spec file name in the spec's folder")))?;
        Ok(self.folder.join(name))
    }

    pub fn mission_name(&self) -> String {
        self.file.trim_end_matches(".json").to_string()
    }
}

#[derive(Serialize)]
struct SpecText {
    file: String,
    /// None for a new file.
    text: Option<String>,
}

/// The spec's text, read as `orchestrate run` reads it, up to what the page can send back.
pub async fn read_spec(State(editor): State<Arc<Editor>>) -> Response {
    let path = editor.folder.join(&editor.file);
    let text = entry(&editor.folder, &editor.file)
        .and_then(|e| e.readable(&editor.file))
        .and_then(|there| there.then(|| orchestrate::files::read_text(&path, MAX_BODY as u64)).transpose());
    match text {
        Ok(text) => axum::Json(SpecText { file: editor.file.clone(), text }).into_response(),
        Err(e) => problem(StatusCode::UNPROCESSABLE_ENTITY, &e),
    }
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

pub async fn check(State(editor): State<Arc<Editor>>, Parsed(text): Parsed<String>) -> Response {
    let checked = match s0(&editor.mission_name(), &text) {
        Ok((_, warnings)) => Checked { error: None, warnings },
        Err(e) => Checked { error: Some(Problem::from(&e)), warnings: Vec::new() },
    };
    axum::Json(checked).into_response()
}

#[derive(Deserialize)]
pub struct SaveRequest {
    /// Another spec file of the folder to save as (default: the one edited).
    pub file: Option<String>,
    pub text: String,
    /// Replace a file there that is not a spec, or a link (the link itself).
    #[serde(default)]
    pub replace: bool,
}

pub async fn save(
    State(editor): State<Arc<Editor>>,
    Parsed(axum::Json(request)): Parsed<axum::Json<SaveRequest>>,
) -> Response {
    match saved(&editor, &request) {
        Ok(file) => axum::Json(serde_json::json!({ "saved": file })).into_response(),
        Err((status, e)) => problem(status, &e),
    }
}

/// Writes a spec that S0 accepts, atomically (a temporary file renamed over the path, so that a link
/// there is replaced, never followed), over nothing but a spec unless `replace`, and never over a
/// folder, a FIFO, a socket or a device (renamed over, a FIFO's reader would get nothing and a
/// device node would become a plain file).
pub fn saved(editor: &Editor, request: &SaveRequest) -> std::result::Result<String, (StatusCode, Error)> {
    let file = request.file.clone().unwrap_or_else(|| editor.file.clone());
    let path = editor.path(&file).map_err(|e| (StatusCode::BAD_REQUEST, e))?;
    s0(&editor.mission_name(), &request.text).map_err(|e| (StatusCode::UNPROCESSABLE_ENTITY, e))?;
    let why = match entry(&editor.folder, &file).map_err(|e| (StatusCode::INTERNAL_SERVER_ERROR, e))? {
        Entry::Absent => None,
        Entry::File if request.replace || is_spec(&path) => None,
        Entry::File => {
            Some("holds something that is not a mission spec; save it under another name, or replace it".into())
        }
        Entry::Link if request.replace => None,
        Entry::Link => {
            Some("is a symbolic link; save it under another name, or replace the link (never what it names)".into())
        }
        Entry::Other(what) => Some(format!("is {what}, not a file; save it under another name")),
    };
    if let Some(why) = why {
        return Err((StatusCode::CONFLICT, Error::invalid(file, why)));
    }
    orchestrate::files::write_new(&path, &request.text).map_err(|e| (StatusCode::INTERNAL_SERVER_ERROR, e))?;
    Ok(file)
}

/// A regular file that S0 reads as a mission.
fn is_spec(path: &Path) -> bool {
    orchestrate::files::read_record(path).is_ok_and(|t| Mission::read("spec", &t).is_ok())
}
