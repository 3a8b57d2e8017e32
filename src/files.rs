//! Reading the user's files and ours, and writing a file, each error naming the file.

use crate::error::{Error, Result};

/// Reads an input file of ours (a run folder's JSON), naming it in the error; see [`read_text`].
pub fn read_record(path: &std::path::Path) -> Result<String> {
    read_text(path, MAX_INPUT)
}

/// The largest file orchestrate reads, its own or a user's (a spec, an events file): 64 MiB.
pub const MAX_INPUT: u64 = 64 << 20;

/// Reads a user's text file of at most `limit` bytes as UTF-8 (a UTF-8 byte order mark is dropped).
/// What is not such a file (missing, a folder, a device that never ends, UTF-16 or Latin-1 text) is the
/// user's input error (exit 2) with the reason.
pub fn read_text(path: &std::path::Path, limit: u64) -> Result<String> {
    use std::io::Read;
    let place = path.display().to_string();
    // Opening a FIFO without a writer would block for ever: only a regular file is read.
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(Error::invalid(place, "is a folder, not a file")),
        Ok(m) if !m.is_file() => {
            return Err(Error::invalid(place, "is not a regular file (a pipe, a socket or a device); give a file"));
        }
        _ => {}
    }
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

/// Writes a file anew: into a temporary file beside it, renamed over the path, so that a reader (or
/// a kill) finds the old file or the new one, and a link at the path is replaced, never followed.
pub fn write_new(path: &std::path::Path, contents: impl AsRef<[u8]>) -> Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    let mut temp = tempfile::Builder::new().prefix(".orchestrate-").tempfile_in(dir).map_err(|e| Error::io(dir, e))?;
    temp.write_all(contents.as_ref()).map_err(|e| Error::io(temp.path(), e))?;
    temp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}
