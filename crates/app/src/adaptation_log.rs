//! adaptation.json on disk: written whole and atomically, then grown one decision at a time in
//! place, each append under an exclusive `flock` of the file, so that a reader holding a shared one
//! (orchestrate's readers, `flock -s adaptation.json cat adaptation.json`) finds a complete log at
//! every moment. (Written whole and renamed after each decision, a session of 10,000 events took
//! 85 s instead of 0.8 s: a decision would cost the log's size, not its own.)

use crate::error::{Error, Result};
use crate::files;
use crate::record::{AdaptationLog, to_json};
use std::path::Path;

/// Writes the log to `path` through a temporary file in the same folder renamed over it: a rename
/// is atomic, so a reader, or a kill at any moment, finds the previous complete log or this one.
/// (No fsync: the promise is about the process being killed, not about power loss.)
pub fn save(log: &AdaptationLog, path: &Path) -> Result<()> {
    files::write_own(path, to_json(log)?)
}

/// The log as a session grows it (see [`LogFile`]).
pub fn create(log: &AdaptationLog, path: &Path) -> Result<LogFile> {
    save(log, path)?;
    LogFile::open(path, log.decisions.len())
}

/// adaptation.json as a session grows it: written whole when the session starts (see
/// [`save`]), then each decision appended in place, one write of its own bytes over the
/// closing brackets, through the file the session made (opened without following a link, so a path
/// swapped meanwhile is not written through). A decision costs its own size, not the log's, and the
/// file is the very text of the whole log written at once. Should an append fail (a full disk), the
/// whole log is written again, atomically.
pub struct LogFile {
    file: std::fs::File,
    path: std::path::PathBuf,
    len: u64,
    decisions: usize,
}

impl LogFile {
    fn open(path: &Path, decisions: usize) -> Result<LogFile> {
        use std::os::unix::fs::OpenOptionsExt;
        let file = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        Ok(LogFile { file, path: path.to_path_buf(), len, decisions })
    }

    /// Appends the log's decisions not in the file yet (one, after each decision).
    pub fn append(&mut self, log: &AdaptationLog) -> Result<()> {
        use std::os::unix::fs::FileExt;
        for decision in &log.decisions[self.decisions.min(log.decisions.len())..] {
            let text = serde_json::to_string_pretty(decision)?;
            let indented: Vec<String> = text.lines().map(|l| format!("    {l}")).collect();
            // The file ends `[]\n}\n` while empty, else `\n  ]\n}\n` after its last decision.
            let (back, lead) = if self.decisions == 0 { ("]\n}\n", "\n") } else { ("\n  ]\n}\n", ",\n") };
            let bytes = format!("{lead}{}\n  ]\n}}\n", indented.join("\n"));
            let at = self.len - back.len() as u64;
            let written = files::FileLock::Exclusive.hold(&self.file, || self.file.write_all_at(bytes.as_bytes(), at));
            if let Err(e) = written {
                save(log, &self.path).map_err(|_| Error::io(&self.path, e))?;
                *self = LogFile::open(&self.path, log.decisions.len())?;
                return Ok(());
            }
            self.len = at + bytes.len() as u64;
            self.decisions += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{Change, Decision, DecisionKind, Deployed};
    use crate::stages::Stage;
    use std::collections::BTreeMap;

    fn decision(time: u32) -> Decision {
        Decision {
            time: f64::from(time),
            changes: vec![Change::MissionProbability { value: 0.5 }, Change::AssignmentThreshold { value: 0.25 }],
            decision: DecisionKind::A2,
            stages: vec![Stage::S3, Stage::S4],
            probability_of_success: Some(0.9),
            expected_cost: None,
            latency_ms: 1.5,
            reason: Some("a \"quoted\"\nreason".into()),
            error: None,
            deployed: Deployed {
                plan: Some("a3-t1/plan.json".into()),
                max_attempts: BTreeMap::from([("r <1>".into(), BTreeMap::from([("t".into(), 3)]))]),
            },
            makespan: None,
            why: None,
            unsafe_plan: false,
            degraded: None,
            executed: Vec::new(),
            decided_by: None,
        }
    }

    #[test]
    fn a_log_grown_a_decision_at_a_time_is_the_whole_log_written_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        let mut log = AdaptationLog::default();
        let mut file = create(&log, &path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), to_json(&log).unwrap());
        for time in 0..4 {
            log.decisions.push(decision(time));
            file.append(&log).unwrap();
            assert_eq!(std::fs::read_to_string(&path).unwrap(), to_json(&log).unwrap(), "after {time}");
        }
        let read: AdaptationLog = files::read_json(&path).unwrap();
        assert_eq!(read, log);
    }
}
