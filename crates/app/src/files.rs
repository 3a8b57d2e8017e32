//! Reading the user's files and ours, and writing a file, each error naming the file.

use crate::error::{Error, Result};
use crate::mission::{Mission, UnknownField, mission_name};
use crate::record::{ParetoReport, parse_json};
use std::path::{Path, PathBuf};

/// A spec file's mission, its unknown keys ignored.
pub fn read_mission(path: &Path) -> Result<Mission> {
    SpecFile::from(path).read().map(|(_, mission, _)| mission)
}

/// A user's spec file, and whether a key its format does not know is an error (else a warning).
#[derive(Debug, Clone)]
pub struct SpecFile {
    pub path: PathBuf,
    pub strict: bool,
}

impl<P: AsRef<Path>> From<P> for SpecFile {
    /// A spec whose unknown keys are warnings.
    fn from(path: P) -> SpecFile {
        SpecFile { path: path.as_ref().to_path_buf(), strict: false }
    }
}

impl SpecFile {
    /// The spec's text and its mission, named after the file's stem, with the keys its format does
    /// not know (with `strict`, the first of them is the error).
    pub fn read(&self) -> Result<(String, Mission, Vec<UnknownField>)> {
        let text = read_text(&self.path, MAX_INPUT)?;
        let (mission, unknown) = Mission::read(&mission_name(&self.path), &text)?;
        match unknown.first() {
            Some(first) if self.strict => Err(first.refused()),
            _ => Ok((text, mission, unknown)),
        }
    }
}

/// Reads one of our JSON files back (run.json, plan.json, ...); what does not parse is the input error
/// of that file, with serde's place in it.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    parse_json(&read_record(path)?, &path.display().to_string())
}

/// pareto.json, checked as strictly as a spec (see [`ParetoReport::parse`]).
pub fn read_report(path: &Path) -> Result<ParetoReport> {
    ParetoReport::parse(&read_record(path)?, &path.display().to_string())
}

/// Reads an input file of ours (a run folder's JSON), naming it in the error; see [`read_text`].
pub fn read_record(path: &Path) -> Result<String> {
    read_text(path, MAX_INPUT)
}

/// The largest file orchestrate reads, its own or a user's (a spec, an events file): 64 MiB.
pub const MAX_INPUT: u64 = 64 << 20;

/// Reads a user's text file of at most `limit` bytes as UTF-8 (a UTF-8 byte order mark is dropped).
/// What is not such a file (missing, a folder, a device that never ends, UTF-16 or Latin-1 text) is the
/// user's input error (exit 2) with the reason.
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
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
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, contents).map_err(|e| Error::io(path, e))
}

/// Writes a file anew: into a temporary file beside it, renamed over the path, so that a reader (or
/// a kill) finds the old file or the new one, and a link at the path is replaced, never followed.
pub fn write_new(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut temp = tempfile::Builder::new().prefix(".orchestrate-").tempfile_in(dir).map_err(|e| Error::io(dir, e))?;
    temp.write_all(contents.as_ref()).map_err(|e| Error::io(temp.path(), e))?;
    temp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// Writes a spec of `orchestrate generate` to `path` anew (never through a link), refusing a file or folder there that
/// `generate` did not write unless `force`.
pub fn write_generated_spec(path: &Path, text: &str, force: bool) -> Result<()> {
    let place = path.display().to_string();
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        if meta.is_dir() {
            return Err(Error::invalid(place, "is a folder; --out names the spec file to write"));
        }
        let ours = meta.is_file()
            && std::fs::read(path)
                .is_ok_and(|bytes| bytes.split(|&b| b == b'\n').nth(1) == Some(crate::generate::WRITTEN_BY.as_bytes()));
        if !ours && !force {
            return Err(Error::invalid(
                place,
                "holds a file that orchestrate generate did not write; choose another file, or pass --force to \
                 replace it",
            ));
        }
    }
    write_new(path, text)
}
