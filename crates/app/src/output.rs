//! Output folders: written to a temporary folder beside the target and renamed into place whole, and
//! only ever replacing a folder that orchestrate wrote itself.
//!
//! Every folder orchestrate writes holds a marker file, [`MARKER`]. A target that exists must be such a
//! folder or empty; anything else is refused before any work starts (`--force` overrides that, never for
//! `/`, the home folder, the working folder or one above it, or a folder holding the run's own inputs).
//!
//! A mount point (a Docker bind mount) cannot be renamed: the folder is written in a hidden folder
//! inside it and its entries renamed into place one by one. Its marker lists those entries, and a later
//! run replaces only them, so a mount point must be empty or hold orchestrate's output; `--force`
//! cannot lift that, since nothing tells which of a mount's files are whose.

use crate::error::{Error, Result};
use crate::files::write;
use std::path::{Path, PathBuf};

/// The file that marks a folder as orchestrate's own output.
pub const MARKER: &str = ".orchestrate-output";

/// The file of a folder being written that names the process writing it.
const WRITER: &str = ".orchestrate-writer";

/// Inside a mount point: the folder being written, and the entries it replaces, moved aside.
const STAGING: &str = ".orchestrate-partial-";
const REPLACED: &str = ".orchestrate-replaced-";

/// What `adapt` and `export` add to a run folder afterwards; in a mount point they are replaced with
/// the entries its marker lists, as they are with a folder replaced whole (A3's folders carry a marker).
const WRITTEN_AFTER: [&str; 2] = ["adaptation.json", "behaviortree.xml"];

/// The first line of a mount point's marker; the lines after it name the entries the run wrote.
const MOUNT_MARKER: &str =
    "This mount point holds output of orchestrate; a later run writing to it replaces these entries, and only these:";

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
    /// The target is a mount point, written into (see the module's comment).
    inside: bool,
}

impl OutputDir {
    /// An output folder for `target`, which may exist only as orchestrate's own output (or empty).
    pub fn new(target: &Path) -> Result<OutputDir> {
        OutputDir::create(target, false, &[])
    }

    /// As [`OutputDir::new`]; `force` allows replacing a folder of someone else's, and `inputs` are
    /// files or folders the run reads, which the target may neither be nor hold.
    pub fn create(target: &Path, force: bool, inputs: &[&Path]) -> Result<OutputDir> {
        let inside = is_mount_point(target);
        if inside {
            // A dead run's folders in it are neither the user's nor in the way.
            remove_stale_partials(target, STAGING);
            remove_stale_partials(target, REPLACED);
        }
        check_target(target, force, inputs)?;
        if inside {
            let temp = tempfile::Builder::new().prefix(STAGING).tempdir_in(target).map_err(|e| Error::io(target, e))?;
            return OutputDir::begin(temp, target, force, true);
        }
        let parent = parent_of(target);
        make_folders(&parent, target)?;
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
        let prefix = format!(".{name}.partial-");
        remove_stale_partials(&parent, &prefix);
        let temp = tempfile::Builder::new().prefix(&prefix).tempdir_in(&parent).map_err(|e| Error::io(&parent, e))?;
        OutputDir::begin(temp, target, force, false)
    }

    /// The folder being written, `temp`, with its writer and marker.
    fn begin(temp: tempfile::TempDir, target: &Path, force: bool, inside: bool) -> Result<OutputDir> {
        orchestrate_workers::process::remove_at_exit(temp.path());
        // Whose folder this is while it is written: a later run removes it if this process is gone
        // (killed outright, or by a signal it could not handle).
        write(&temp.path().join(WRITER), std::process::id().to_string())?;
        let dir = OutputDir { temp: Some(temp), target: target.to_path_buf(), force, inside };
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
        // A session may have started on the folder while this one was written.
        check_not_in_use(&self.target)?;
        if self.inside {
            commit_inside(temp, &self.target)?;
            return Ok(self.target.clone());
        }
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
        orchestrate_workers::process::stop_removing(&path);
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
            orchestrate_workers::process::stop_removing(temp.path());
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

/// Moves the finished entries of `temp`, a folder inside the mount point `mount`, into it: first the
/// entries the mount's marker lists aside, then the new marker, which lists the new entries, then each
/// of them. A name taken meanwhile is never replaced: the entries moved in go, the old come back.
fn commit_inside(temp: tempfile::TempDir, mount: &Path) -> Result<()> {
    let staging = temp.path();
    std::fs::remove_file(staging.join(WRITER)).map_err(|e| Error::io(staging, e))?;
    let mut names: Vec<std::ffi::OsString> = entries(staging)?.into_iter().filter(|n| n != MARKER).collect();
    names.sort();
    let list: Vec<String> = names.iter().map(|n| n.to_string_lossy().into_owned()).collect();
    write(&staging.join(MARKER), format!("{MOUNT_MARKER}\n{}\n", list.join("\n")))?;
    let Some(old) = owned_entries(mount) else {
        return Err(Error::invalid(
            mount.display().to_string(),
            "files that orchestrate did not write appeared in it during the run; it is left as it is",
        ));
    };
    let aside = tempfile::Builder::new().prefix(REPLACED).tempdir_in(mount).map_err(|e| Error::io(mount, e))?;
    write(&aside.path().join(WRITER), std::process::id().to_string())?;
    let mut moved_aside = Vec::new();
    let mut moved_in = Vec::new();
    let mut result = Ok(());
    for name in old.iter().filter(|n| std::fs::symlink_metadata(mount.join(n)).is_ok()) {
        if let Err(e) = std::fs::rename(mount.join(name), aside.path().join(name)) {
            result = Err(Error::io(mount.join(name), e));
            break;
        }
        moved_aside.push(name);
    }
    let new = std::iter::once(std::ffi::OsString::from(MARKER)).chain(names);
    for name in new.take_while(|_| result.is_ok()) {
        let target = mount.join(&name);
        if std::fs::symlink_metadata(&target).is_ok() {
            result = Err(Error::invalid(target.display().to_string(), "appeared during the run; it is left as it is"));
            break;
        }
        if let Err(e) = std::fs::rename(staging.join(&name), &target) {
            result = Err(Error::io(&target, e));
            break;
        }
        moved_in.push(name);
    }
    if result.is_err() {
        for name in &moved_in {
            let _ = std::fs::rename(mount.join(name), staging.join(name));
        }
        for name in &moved_aside {
            let _ = std::fs::rename(aside.path().join(name), mount.join(name));
        }
    }
    // The staging folder and the old entries go when `temp` and `aside` are dropped.
    orchestrate_workers::process::stop_removing(staging);
    result
}

/// The names in a folder.
fn entries(dir: &Path) -> Result<Vec<std::ffi::OsString>> {
    let read = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    read.map(|e| e.map(|e| e.file_name()).map_err(|e| Error::io(dir, e))).collect()
}

/// The entries of the mount point `mount` that orchestrate wrote, its marker with them: those its
/// marker lists (each a plain name) and those written afterwards, or every one for a folder's marker
/// (a folder orchestrate wrote whole, now mounted); none where it is empty. None where it holds files
/// of anyone else's. The folders of runs writing into it, this one's too, count as neither.
fn owned_entries(mount: &Path) -> Option<Vec<std::ffi::OsString>> {
    let ours = |n: &std::ffi::OsString| {
        let n = n.to_string_lossy();
        n.starts_with(STAGING) || n.starts_with(REPLACED)
    };
    let present: Vec<std::ffi::OsString> = entries(mount).ok()?.into_iter().filter(|n| !ours(n)).collect();
    if present.is_empty() {
        return Some(Vec::new());
    }
    if !is_ours(mount) {
        return None;
    }
    let marker = std::fs::read_to_string(mount.join(MARKER)).ok()?;
    let mut lines = marker.lines();
    if lines.next() != Some(MOUNT_MARKER) {
        return Some(present);
    }
    let listed: Vec<&str> = lines.filter(|n| !n.is_empty() && *n != "." && *n != ".." && !n.contains('/')).collect();
    let owned = present
        .into_iter()
        .filter(|n| {
            let name = n.to_string_lossy();
            name == MARKER
                || listed.contains(&name.as_ref())
                || WRITTEN_AFTER.contains(&name.as_ref())
                || (std::fs::symlink_metadata(mount.join(n)).is_ok_and(|m| m.is_dir()) && is_ours(&mount.join(n)))
        })
        .collect();
    Some(owned)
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

/// The lock an `adapt` session holds on its run folder (see [`FolderLock`]).
pub const ADAPT_LOCK: &str = ".orchestrate-adapt.lock";

/// The live `adapt` session that holds `dir`, a folder above it or one right below it (an A3's folder
/// adapted on its own): the folder a writer would replace is in use, `--force` or not.
fn live_session(dir: &Path) -> Option<(PathBuf, i32)> {
    let resolved = resolve(dir);
    let below = std::fs::read_dir(&resolved).into_iter().flatten().flatten().map(|e| e.path());
    // This process's own session writes its A3's folders inside the folder it holds.
    let held = |folder: &Path| match recorded_process(&folder.join(ADAPT_LOCK).join("pid")) {
        Some((pid, true)) if pid != std::process::id() as i32 => Some((folder.to_path_buf(), pid)),
        _ => None,
    };
    resolved.ancestors().find_map(held).or_else(|| below.filter(|p| p.is_dir()).find_map(|p| held(&p)))
}

/// Refuses to replace a folder that a live `adapt` session holds (see [`live_session`]).
fn check_not_in_use(target: &Path) -> Result<()> {
    match live_session(target) {
        Some((folder, pid)) => Err(Error::invalid(
            target.display().to_string(),
            format!(
                "an adapt session (process {pid}) is using {}; wait for it to end, or write elsewhere",
                folder.display()
            ),
        )),
        None => Ok(()),
    }
}

/// A lock on a folder for one process at a time: a folder `name` inside it holding the owner's pid,
/// taken over when that process is gone, removed when dropped (and on a signal).
pub struct FolderLock {
    path: PathBuf,
}

impl FolderLock {
    /// Takes the lock, or says which process holds it. The lock folder appears whole, its pid inside
    /// (made aside, then renamed into place), so a folder seen without one is never a lock being
    /// taken; a dead owner's folder is renamed away before it is removed, so that of two sessions
    /// clearing it only one can, and a lock taken meanwhile is put back, not removed.
    pub fn take(dir: &Path, name: &str, what: &str) -> Result<FolderLock> {
        let path = dir.join(name);
        let mine = dir.join(format!("{name}.{}", std::process::id()));
        let in_use = |pid: i32| {
            Error::invalid(dir.display().to_string(), format!("{what} (process {pid}) is using it; wait for it to end"))
        };
        for _ in 0..3 {
            std::fs::create_dir(&mine).map_err(|e| Error::io(&mine, e))?;
            orchestrate_workers::process::remove_at_exit(&mine);
            write(&mine.join("pid"), std::process::id().to_string())?;
            // A folder cannot be renamed onto a folder that holds a file: only one session gets it.
            if std::fs::rename(&mine, &path).is_ok() {
                orchestrate_workers::process::stop_removing(&mine);
                orchestrate_workers::process::remove_at_exit(&path);
                return Ok(FolderLock { path });
            }
            let _ = std::fs::remove_dir_all(&mine);
            orchestrate_workers::process::stop_removing(&mine);
            match recorded_process(&path.join("pid")) {
                Some((pid, true)) => return Err(in_use(pid)),
                // Its owner is gone (or the folder is not a lock at all): set it aside, then look again.
                _ => {
                    let aside = dir.join(format!("{name}.stale.{}", std::process::id()));
                    if std::fs::rename(&path, &aside).is_ok() {
                        if let Some((pid, true)) = recorded_process(&aside.join("pid")) {
                            // Taken by a live session between the two looks: its lock goes back.
                            let _ = std::fs::rename(&aside, &path);
                            return Err(in_use(pid));
                        }
                        let _ = std::fs::remove_dir_all(&aside);
                    }
                }
            }
        }
        Err(Error::invalid(dir.display().to_string(), format!("{what} is starting on it; wait for it")))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
        orchestrate_workers::process::stop_removing(&self.path);
    }
}

/// Makes `folder` and those above it for `target`; a file in the way is named (invalid input, not an
/// I/O failure).
pub fn make_folders(folder: &Path, target: &Path) -> Result<()> {
    std::fs::create_dir_all(folder).map_err(|e| match folder.ancestors().find(|a| a.is_file()) {
        Some(file) => Error::invalid(
            target.display().to_string(),
            format!("cannot be made: {} is a file, not a folder", file.display()),
        ),
        None => Error::io(folder, e),
    })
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
    check_not_in_use(target)?;
    if is_mount_point(target) {
        if owned_entries(target).is_none() {
            return refuse(format!(
                "is a mount point holding files that orchestrate did not write (it has no {MARKER}); orchestrate \
                 writes into a mount point only when it is empty or holds its output, even with --force; give an \
                 empty one or a folder inside it"
            ));
        }
    } else if target.exists() && !force && !is_ours(target) && !is_empty_dir(target) {
        return refuse(format!(
            "holds files that orchestrate did not write (it has no {MARKER}); choose another folder, or pass \
             --force to replace it"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_is_refused_while_its_owner_runs_and_taken_over_when_it_is_gone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(".lock");
        let lock = FolderLock::take(dir.path(), ".lock", "a session").unwrap();
        assert_eq!(std::fs::read_to_string(path.join("pid")).unwrap(), std::process::id().to_string());
        drop(lock);
        assert!(!path.exists());
        // A live owner (pid 1 always runs) keeps its lock, which is left as it was.
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("pid"), "1").unwrap();
        let e = FolderLock::take(dir.path(), ".lock", "a session").err().unwrap().to_string();
        assert!(e.ends_with("a session (process 1) is using it; wait for it to end"), "{e}");
        assert_eq!(std::fs::read_to_string(path.join("pid")).unwrap(), "1");
        // A dead owner's lock (a pid past the kernel's largest) is taken over; nothing is left aside.
        std::fs::write(path.join("pid"), "2147483646").unwrap();
        let lock = FolderLock::take(dir.path(), ".lock", "a session").unwrap();
        assert_eq!(std::fs::read_to_string(path.join("pid")).unwrap(), std::process::id().to_string());
        drop(lock);
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "{left:?}");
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

    /// A tmpfs mounted for the test, unmounted when dropped; none where mounting is not permitted.
    struct Mount(PathBuf);

    impl Mount {
        fn new(at: &Path) -> Option<Mount> {
            std::fs::create_dir(at).unwrap();
            let mounted = std::process::Command::new("mount").args(["-t", "tmpfs", "tmpfs"]).arg(at).output();
            mounted.is_ok_and(|o| o.status.success()).then(|| Mount(at.to_path_buf()))
        }
    }

    impl Drop for Mount {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(&self.0).status();
        }
    }

    #[test]
    fn a_mount_point_is_written_into_and_only_its_own_entries_are_replaced() {
        let root = tempfile::tempdir().unwrap();
        let Some(mount) = Mount::new(&root.path().join("mnt")) else {
            eprintln!("skipped: mounting a tmpfs is not permitted here");
            return;
        };
        let mnt = mount.0.clone();
        assert!(is_mount_point(&mnt));
        let dir = OutputDir::new(&mnt).unwrap();
        dir.write("a.txt", "1").unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        assert_eq!(dir.commit().unwrap(), mnt);
        assert_eq!(names(&mnt), [MARKER, "a.txt", "sub"]);
        let marker = std::fs::read_to_string(mnt.join(MARKER)).unwrap();
        assert_eq!(marker, format!("{MOUNT_MARKER}\na.txt\nsub\n"));

        // A user's file beside our output stays; our entries are replaced; a link planted at one of
        // our names is moved away, never followed.
        std::fs::write(mnt.join("notes.txt"), "mine").unwrap();
        std::fs::write(mnt.join("adaptation.json"), "{}").unwrap();
        let victim = root.path().join("victim.txt");
        std::fs::write(&victim, "theirs").unwrap();
        std::fs::remove_dir(mnt.join("sub")).unwrap();
        std::os::unix::fs::symlink(&victim, mnt.join("sub")).unwrap();
        let dir = OutputDir::new(&mnt).unwrap();
        dir.write("b.txt", "2").unwrap();
        dir.write("sub", "3").unwrap();
        dir.commit().unwrap();
        assert_eq!(names(&mnt), [MARKER, "b.txt", "notes.txt", "sub"]);
        assert_eq!(std::fs::read_to_string(mnt.join("sub")).unwrap(), "3");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "theirs");
        assert_eq!(std::fs::read_to_string(mnt.join("notes.txt")).unwrap(), "mine");

        // Without our marker, a mount point with a user's file is refused, even with --force.
        std::fs::remove_file(mnt.join(MARKER)).unwrap();
        for force in [false, true] {
            let e = OutputDir::create(&mnt, force, &[]).err().unwrap();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("is a mount point holding files that orchestrate did not write"), "{e}");
        }
        // An uncommitted run leaves nothing in it.
        for name in ["b.txt", "notes.txt", "sub"] {
            std::fs::remove_file(mnt.join(name)).unwrap();
        }
        drop(OutputDir::new(&mnt).unwrap());
        assert!(names(&mnt).is_empty(), "{:?}", names(&mnt));
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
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
