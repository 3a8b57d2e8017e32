//! Output folders: written to a temporary folder beside the target and renamed into place whole, and
//! only ever replacing a folder that orchestrate wrote itself.
//!
//! Every folder orchestrate writes holds a marker file, [`MARKER`]. A target that exists must be such a
//! folder or empty; anything else is refused before any work starts (`--force` overrides that, never for
//! `/`, the home folder, the working folder or one above it, or a folder holding the run's own inputs).

use crate::error::{Error, Result};
use crate::files::write;
use std::path::{Path, PathBuf};

/// The file that marks a folder as orchestrate's own output.
pub const MARKER: &str = ".orchestrate-output";

/// The file of a folder being written that names the process writing it.
const WRITER: &str = ".orchestrate-writer";

/// The pid written in `file`, and whether that process still runs; none where no pid is written.
fn recorded_process(file: &Path) -> Option<(i32, bool)> {
    let pid = std::fs::read_to_string(file).ok()?.trim().parse::<i32>().ok()?;
    // SAFETY: kill(pid, 0) only asks whether the process exists; EPERM says it does, another user's.
    let running =
        unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
    Some((pid, pid == std::process::id() as i32 || running))
}

/// Removes the folders `<prefix>*` in `parent` whose writer process is gone.
fn remove_stale_partials(parent: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let ours = entry.file_name().to_str().is_some_and(|n| n.starts_with(prefix))
            && std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
        let gone = recorded_process(&path.join(WRITER)).is_some_and(|(_, running)| !running);
        if ours && gone {
            let _ = std::fs::remove_dir_all(&path);
        }
    }
}

/// A folder written in full or not at all.
pub struct OutputDir {
    temp: Option<tempfile::TempDir>,
    target: PathBuf,
    force: bool,
}

impl OutputDir {
    /// An output folder for `target`, which may exist only as orchestrate's own output (or empty).
    pub fn new(target: &Path) -> Result<OutputDir> {
        OutputDir::create(target, false, &[])
    }

    /// As [`OutputDir::new`]; `force` allows replacing a folder of someone else's, and `inputs` are
    /// files or folders the run reads, which the target may neither be nor hold.
    pub fn create(target: &Path, force: bool, inputs: &[&Path]) -> Result<OutputDir> {
        check_target(target, force, inputs)?;
        let parent = parent_of(target);
        std::fs::create_dir_all(&parent).map_err(|e| match parent.ancestors().find(|a| a.is_file()) {
            Some(file) => Error::invalid(
                target.display().to_string(),
                format!("cannot be made: {} is a file, not a folder", file.display()),
            ),
            None => Error::io(&parent, e),
        })?;
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
        let prefix = format!(".{name}.partial-");
        remove_stale_partials(&parent, &prefix);
        let temp = tempfile::Builder::new().prefix(&prefix).tempdir_in(&parent).map_err(|e| Error::io(&parent, e))?;
        crate::process::remove_at_exit(temp.path());
        // Whose folder this is while it is written: a later run removes it if this process is gone
        // (killed outright, or by a signal it could not handle).
        write(&temp.path().join(WRITER), std::process::id().to_string())?;
        let dir = OutputDir { temp: Some(temp), target: target.to_path_buf(), force };
        dir.write(
            MARKER,
            format!(
                "This folder was written by orchestrate {}. A later run writing to it replaces it whole.\n",
                env!("CARGO_PKG_VERSION")
            ),
        )?;
        Ok(dir)
    }

    pub fn path(&self) -> &Path {
        self.temp.as_ref().expect("an uncommitted folder").path()
    }

    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> Result<()> {
        write(&self.path().join(name), contents)
    }

    /// Replaces the target folder with the finished one: the old one is moved aside first, so that the
    /// target is at every moment either the old folder or the new one.
    pub fn commit(mut self) -> Result<PathBuf> {
        let temp = self.temp.take().expect("an uncommitted folder");
        let aside = if self.target.exists() {
            if !self.force && !is_ours(&self.target) && !is_empty_dir(&self.target) {
                return Err(Error::invalid(
                    self.target.display().to_string(),
                    "files that orchestrate did not write appeared in it during the run; it is left as it is",
                ));
            }
            let aside = tempfile::Builder::new()
                .prefix(".orchestrate-replaced-")
                .tempdir_in(parent_of(&self.target))
                .map_err(|e| Error::io(&self.target, e))?;
            // Dropped (removed) if the old folder cannot be moved into it.
            std::fs::rename(&self.target, aside.path().join("old")).map_err(|e| Error::io(&self.target, e))?;
            Some(aside.keep())
        } else {
            None
        };
        let path = temp.keep();
        crate::process::stop_removing(&path);
        let _ = std::fs::remove_file(path.join(WRITER));
        swap_in(&path, &self.target, aside.as_deref())?;
        if let Some(aside) = aside {
            std::fs::remove_dir_all(&aside).map_err(|e| Error::io(&aside, e))?;
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if let Some(temp) = &self.temp {
            crate::process::stop_removing(temp.path());
        }
    }
}

/// Renames the finished folder onto the target. If that fails, the finished folder is removed and the
/// old one (moved aside into `aside`) goes back, so that nothing is left beside the target; an old
/// folder that cannot go back stays where the error says.
fn swap_in(finished: &Path, target: &Path, aside: Option<&Path>) -> Result<()> {
    let Err(e) = std::fs::rename(finished, target) else { return Ok(()) };
    let _ = std::fs::remove_dir_all(finished);
    let failed = Error::io(target, e);
    let Some(aside) = aside else { return Err(failed) };
    match std::fs::rename(aside.join("old"), target) {
        Ok(()) => {
            let _ = std::fs::remove_dir_all(aside);
            Err(failed)
        }
        Err(_) => Err(Error::Internal(format!(
            "{failed}; the folder that was there is kept in {}",
            aside.join("old").display()
        ))),
    }
}

fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Refuses a folder that is not orchestrate's own output before anything is written into it.
pub fn check_ours(dir: &Path, writes: &str) -> Result<()> {
    if is_ours(dir) {
        return Ok(());
    }
    Err(Error::invalid(
        dir.display().to_string(),
        format!("is not an output folder of orchestrate (it has no {MARKER}); {writes} only into one"),
    ))
}

/// A lock on a folder for one process at a time: a folder `name` inside it holding the owner's pid,
/// taken over when that process is gone, removed when dropped (and on a signal).
pub struct FolderLock {
    path: PathBuf,
}

impl FolderLock {
    /// Takes the lock, or says which process holds it.
    pub fn take(dir: &Path, name: &str, what: &str) -> Result<FolderLock> {
        let path = dir.join(name);
        for _ in 0..2 {
            match std::fs::create_dir(&path) {
                Ok(()) => {
                    crate::process::remove_at_exit(&path);
                    write(&path.join("pid"), std::process::id().to_string())?;
                    return Ok(FolderLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    match recorded_process(&path.join("pid")) {
                        Some((pid, true)) => {
                            return Err(Error::invalid(
                                dir.display().to_string(),
                                format!("{what} (process {pid}) is using it; wait for it to end"),
                            ));
                        }
                        // Its owner is gone (or had not written its pid yet, a moment ago at most).
                        _ => {
                            let _ = std::fs::remove_dir_all(&path);
                        }
                    }
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::invalid(dir.display().to_string(), format!("{what} is starting on it; wait for it")))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
        crate::process::stop_removing(&self.path);
    }
}

/// Whether the folder is orchestrate's own output: it holds the marker, a plain file (a link to one is
/// anybody's).
pub fn is_ours(dir: &Path) -> bool {
    std::fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.file_type().is_file())
}

fn is_empty_dir(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_none())
}

/// The absolute, symlink-free form of a path that may not exist yet (its nearest existing ancestor
/// resolved, the rest appended; `..` after a missing folder is resolved by name).
fn resolve(path: &Path) -> PathBuf {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_else(|_| PathBuf::from("/")).join(path)
    };
    let mut existing = absolute.clone();
    let mut rest = Vec::new();
    while !existing.exists() {
        match (existing.file_name().map(|n| n.to_os_string()), existing.parent()) {
            (Some(name), Some(parent)) => {
                rest.push(name);
                existing = parent.to_path_buf();
            }
            _ => break,
        }
    }
    let mut out = existing.canonicalize().unwrap_or(existing);
    for name in rest.into_iter().rev() {
        if name == ".." {
            out.pop();
        } else if name != "." {
            out.push(name);
        }
    }
    out
}

/// The user's home folder, from HOME and from the passwd entry (HOME may be unset or changed).
fn home_folders() -> Vec<PathBuf> {
    let mut homes: Vec<PathBuf> =
        std::env::var_os("HOME").filter(|h| !h.is_empty()).map(PathBuf::from).into_iter().collect();
    // SAFETY: getpwuid returns a pointer into static storage or null; it is read at once.
    unsafe {
        let entry = libc::getpwuid(libc::getuid());
        if !entry.is_null() && !(*entry).pw_dir.is_null() {
            let dir = std::ffi::CStr::from_ptr((*entry).pw_dir);
            use std::os::unix::ffi::OsStrExt;
            homes.push(PathBuf::from(std::ffi::OsStr::from_bytes(dir.to_bytes())));
        }
    }
    homes
}

/// Whether `dir` is a folder on another file system than its parent's (a mount, a Docker bind mount).
fn is_mount_point(dir: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let parent = resolve(dir).parent().map(Path::to_path_buf);
    match (std::fs::metadata(dir), parent.map(std::fs::metadata)) {
        (Ok(d), Some(Ok(p))) => d.is_dir() && (d.dev() != p.dev() || d.ino() == p.ino()),
        _ => false,
    }
}

fn check_target(target: &Path, force: bool, inputs: &[&Path]) -> Result<()> {
    let place = target.display().to_string();
    let refuse = |why: String| Err(Error::invalid(&place, why));
    if std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink()) {
        return refuse("is a symbolic link; the output folder is replaced whole, so give the folder itself".into());
    }
    if target.exists() && !target.is_dir() {
        return refuse("is a file, not a folder; the output is a folder".into());
    }
    if is_mount_point(target) {
        return refuse(
            "is a mount point, which cannot be replaced whole; give a folder inside it (e.g. <mount>/out)".into(),
        );
    }
    let resolved = resolve(target);
    let cwd = resolve(Path::new("."));
    let homes: Vec<PathBuf> = home_folders().iter().map(|h| resolve(h)).collect();
    let what = if resolved.parent().is_none() {
        Some("the root folder")
    } else if homes.iter().any(|h| h.starts_with(&resolved)) {
        Some("the home folder or one above it")
    } else if cwd.starts_with(&resolved) {
        Some("the working folder or one above it")
    } else {
        None
    };
    if let Some(what) = what {
        return refuse(format!(
            "is {what}; the output folder is replaced whole, so it must be a folder of its own (e.g. out/<name>)"
        ));
    }
    for input in inputs {
        if resolve(input).starts_with(&resolved) {
            return refuse(format!("holds {}, which this run reads; choose another folder", input.display()));
        }
    }
    if target.exists() && !force && !is_ours(target) && !is_empty_dir(target) {
        return refuse(format!(
            "holds files that orchestrate did not write (it has no {MARKER}); choose another folder, or pass \
             --force to replace it"
        ));
    }
    Ok(())
}

/// A file or folder name made from a mission's name: no separator, no control character, no leading
/// dot, at most 100 bytes; the name itself where it is one.
pub fn file_name(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| if c.is_alphanumeric() || matches!(c, '-' | '_' | '.' | ' ' | '+') { c } else { '_' })
        .collect();
    out = out.trim_start_matches(['.', ' ']).trim_end().to_string();
    while out.len() > 100 {
        out.pop();
    }
    if out.is_empty() { "mission".to_string() } else { out }
}

/// The layout of the records this orchestrate writes and reads: raised when a field changes meaning or
/// goes, so that a record of another layout is refused by name rather than misread.
pub const SCHEMA_VERSION: u32 = 1;

/// A record's `schema_version`: this orchestrate's when written; on reading, any other is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(transparent)]
pub struct SchemaVersion(u32);

impl Default for SchemaVersion {
    fn default() -> Self {
        SchemaVersion(SCHEMA_VERSION)
    }
}

impl<'de> serde::Deserialize<'de> for SchemaVersion {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let version = <u32 as serde::Deserialize>::deserialize(deserializer)?;
        if version != SCHEMA_VERSION {
            return Err(serde::de::Error::custom(format!(
                "schema_version {version}: this orchestrate reads records of schema_version {SCHEMA_VERSION}; \
                 write the record again with it"
            )));
        }
        Ok(SchemaVersion(version))
    }
}

/// Reads one of our JSON files back (run.json, pareto.json, plan.json, ...); what does not parse is
/// the input error of that file, with serde's place in it.
pub fn from_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::files::read_record(path)?;
    serde_json::from_str(&text).map_err(|source| Error::Json { place: path.display().to_string(), source })
}

/// Pretty JSON with a final newline, as every output file is written.
pub fn to_json<T: serde::Serialize>(value: &T) -> Result<String> {
    Ok(serde_json::to_string_pretty(value)? + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_cannot_leave_the_folder() {
        assert_eq!(file_name("vineyard"), "vineyard");
        assert_eq!(file_name("../../x"), "_.._x");
        assert_eq!(file_name(".."), "mission");
        assert_eq!(file_name("a\nb/c"), "a_b_c");
        assert_eq!(file_name("Feld Ä"), "Feld Ä");
    }

    #[test]
    fn only_orchestrates_own_folders_are_replaced() {
        let root = tempfile::tempdir().unwrap();
        let theirs = root.path().join("theirs");
        std::fs::create_dir(&theirs).unwrap();
        std::fs::write(theirs.join("notes.txt"), "mine").unwrap();
        let e = OutputDir::new(&theirs).err().unwrap();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("holds files that orchestrate did not write"), "{e}");

        let ours = root.path().join("ours");
        let dir = OutputDir::new(&ours).unwrap();
        dir.write("a.txt", "1").unwrap();
        dir.commit().unwrap();
        let dir = OutputDir::new(&ours).unwrap();
        dir.write("b.txt", "2").unwrap();
        dir.commit().unwrap();
        assert!(!ours.join("a.txt").exists() && ours.join("b.txt").exists());

        // --force replaces theirs, but never a folder holding an input of the run.
        let input = theirs.join("notes.txt");
        assert!(OutputDir::create(&theirs, true, &[&input]).is_err());
        OutputDir::create(&theirs, true, &[]).unwrap().commit().unwrap();
        assert!(!input.exists());
        let leftovers: Vec<_> = std::fs::read_dir(root.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(leftovers.len(), 2, "{leftovers:?}");
    }

    #[test]
    fn a_failed_final_rename_leaves_the_old_folder_in_place_and_nothing_beside_it() {
        let root = tempfile::tempdir().unwrap();
        let (finished, target, aside) = (root.path().join("new"), root.path().join("out"), root.path().join("aside"));
        for (dir, file) in [(&finished, "new.txt"), (&aside.join("old"), "old.txt")] {
            std::fs::create_dir_all(dir).unwrap();
            std::fs::write(dir.join(file), "x").unwrap();
        }
        // A folder that appeared at the target meanwhile: the rename onto it fails.
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("theirs.txt"), "x").unwrap();
        let e = swap_in(&finished, &target, Some(&aside)).unwrap_err();
        assert!(e.to_string().contains("is kept in"), "{e}");
        assert!(!finished.exists() && aside.join("old/old.txt").exists() && target.join("theirs.txt").exists());
        // With nothing moved aside, the finished folder goes and the target stays as it is.
        std::fs::create_dir_all(&finished).unwrap();
        std::fs::write(finished.join("new.txt"), "x").unwrap();
        assert!(swap_in(&finished, &target, None).is_err());
        assert!(!finished.exists() && target.join("theirs.txt").exists());
    }
}

/// Where a run writes: the folder, and whether it may replace a folder orchestrate did not write.
#[derive(Debug, Clone)]
pub struct Target {
    pub out: PathBuf,
    pub force: bool,
}

impl<P: AsRef<Path>> From<P> for Target {
    /// A folder that only orchestrate's own output may occupy.
    fn from(out: P) -> Target {
        Target { out: out.as_ref().to_path_buf(), force: false }
    }
}
