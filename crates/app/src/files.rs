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
        let (mission, unknown) =
            Mission::read(&mission_name(&self.path), &text).map_err(|e| e.in_file(&self.path.display().to_string()))?;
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
    read_text_under(path, limit, None)
}

/// adaptation.json, read under a shared lock of the file: a live session grows it in place under an
/// exclusive one (see `adaptation_log`), so a reader never finds a decision half-written.
pub fn read_log(path: &Path) -> Result<String> {
    read_text_under(path, MAX_INPUT, Some(FileLock::Shared))
}

/// An advisory lock (`flock`) of an open file, held while `work` runs.
#[derive(Debug, Clone, Copy)]
pub enum FileLock {
    Shared,
    Exclusive,
}

impl FileLock {
    pub fn hold<T>(self, file: &std::fs::File, work: impl FnOnce() -> std::io::Result<T>) -> std::io::Result<T> {
        use std::os::fd::AsRawFd;
        let how = match self {
            FileLock::Shared => libc::LOCK_SH,
            FileLock::Exclusive => libc::LOCK_EX,
        };
        // SAFETY: flock on a descriptor this function borrows for its whole call.
        if unsafe { libc::flock(file.as_raw_fd(), how) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        let result = work();
        // SAFETY: as above; closing the file would release it too.
        unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_UN) };
        result
    }
}

/// [`read_text`], the file read under `lock` where one is given.
fn read_text_under(path: &Path, limit: u64, lock: Option<FileLock>) -> Result<String> {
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
    let read = |bytes: &mut Vec<u8>| (&file).take(limit + 1).read_to_end(bytes);
    let read = match lock {
        Some(lock) => lock.hold(&file, || read(&mut bytes)),
        None => read(&mut bytes),
    };
    read.map_err(|e| match e.raw_os_error() {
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
/// a kill) finds the old file or the new one, and a link at the path is replaced, never followed. The
/// file's mode is the umask's, as any other file orchestrate writes (a temporary file's own is 0600);
/// the temporary file goes on a signal too (SIGXFSZ under `ulimit -f`).
pub fn write_new(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    use std::io::Write;
    use std::os::unix::fs::PermissionsExt;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut temp = tempfile::Builder::new()
        .prefix(".orchestrate-")
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
        .map_err(|e| Error::io(dir, e))?;
    let registered = temp.path().to_path_buf();
    orchestrate_workers::process::remove_at_exit(&registered);
    let written = temp.write_all(contents.as_ref()).map_err(|e| Error::io(temp.path(), e));
    let persisted = written.and_then(|()| temp.persist(path).map(drop).map_err(|e| Error::io(path, e.error)));
    orchestrate_workers::process::stop_removing(&registered);
    persisted
}

/// A file that orchestrate writes where the user or its own folder says, and the one rule for what may
/// be there already: nothing, a file orchestrate wrote, or (with `force`) a user's file. Never a folder,
/// a device, a FIFO or a socket (renamed over, a device node would become a plain file and a FIFO's
/// reader would get nothing), nor a file the command reads (the same file, by any path or hard link).
pub struct FileTarget<'a> {
    pub path: &'a Path,
    /// Whose the name is: the user's (a flag), or orchestrate's in an output folder of its own.
    pub owner: Owner,
    /// The files the command read, which it must not replace.
    pub inputs: &'a [PathBuf],
}

/// Who decides what may be replaced at a [`FileTarget`].
#[derive(Debug, Clone, Copy)]
pub enum Owner {
    /// A name of orchestrate's own in a folder orchestrate wrote (report.html in a run folder): a file
    /// or a link planted there is replaced (the link itself, never what it names).
    Folder,
    /// A path the user named (`--out`): a file there is replaced only where `written_by` recognises its
    /// first bytes as orchestrate's, or with `force`; `what` names the writer in the refusal.
    User { force: bool, written_by: fn(&[u8]) -> bool, what: &'static str },
}

impl FileTarget<'_> {
    /// Whether the path may be written by the rule above, else the user's input error (exit 2).
    pub fn check(&self) -> Result<()> {
        use std::os::unix::fs::MetadataExt;
        let place = self.path.display().to_string();
        let Ok(meta) = std::fs::symlink_metadata(self.path) else { return Ok(()) };
        let kind = meta.file_type();
        if let Some(what) = not_a_file(kind) {
            return Err(Error::invalid(place, format!("is {what}, not a file; give the path of a file to write")));
        }
        let same =
            |input: &PathBuf| std::fs::metadata(input).is_ok_and(|i| i.dev() == meta.dev() && i.ino() == meta.ino());
        if kind.is_file()
            && let Some(input) = self.inputs.iter().find(|i| same(i))
        {
            return Err(Error::invalid(
                place,
                format!("is {}, which this command reads; choose another file", input.display()),
            ));
        }
        match self.owner {
            Owner::Folder => Ok(()),
            Owner::User { force: true, .. } => Ok(()),
            Owner::User { force: false, written_by, what } => {
                if kind.is_file() && head(self.path).is_some_and(|bytes| written_by(&bytes)) {
                    return Ok(());
                }
                Err(Error::invalid(
                    place,
                    format!(
                        "holds a file that {what} did not write; choose another file, or pass --force to replace it"
                    ),
                ))
            }
        }
    }

    /// Writes `contents` anew (see [`write_new`]) where [`FileTarget::check`] allows it.
    pub fn write(&self, contents: impl AsRef<[u8]>) -> Result<()> {
        self.check()?;
        write_new(self.path, contents)
    }
}

/// What an entry that is neither a file nor a link is, in words ("a FIFO"); none for a file or a link.
pub fn not_a_file(kind: std::fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        Some("a folder")
    } else if kind.is_fifo() {
        Some("a FIFO")
    } else if kind.is_socket() {
        Some("a socket")
    } else if kind.is_block_device() || kind.is_char_device() {
        Some("a device")
    } else {
        None
    }
}

/// The first bytes of a regular file, enough to recognise whose it is.
fn head(path: &Path) -> Option<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path).ok()?.take(4096).read_to_end(&mut bytes).ok()?;
    Some(bytes)
}

/// Writes one of orchestrate's own files of a folder it wrote (see [`Owner::Folder`]).
pub fn write_own(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    FileTarget { path, owner: Owner::Folder, inputs: &[] }.write(contents)
}

/// Whether a spec's first bytes are those `orchestrate generate` writes (its second line).
pub fn generated_spec(bytes: &[u8]) -> bool {
    bytes.split(|&b| b == b'\n').nth(1) == Some(crate::generate::WRITTEN_BY.as_bytes())
}

/// Writes a spec of `orchestrate generate` to `path` (see [`FileTarget`]).
pub fn write_generated_spec(path: &Path, text: &str, force: bool) -> Result<()> {
    let owner = Owner::User { force, written_by: generated_spec, what: "orchestrate generate" };
    FileTarget { path, owner, inputs: &[] }.write(text)
}
