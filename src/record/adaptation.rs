//! adaptation.json: the decisions of one adaptation session, their atomic saving and their text table.

use crate::error::{Error, Result};
use crate::output::to_json;
use crate::stages::Stage;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DecisionKind {
    #[serde(rename = "none")]
    None,
    A1,
    A2,
    A3,
    #[serde(rename = "no plan")]
    NoPlan,
}

impl std::fmt::Display for DecisionKind {
    /// The name adaptation.json gives it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = serde_json::to_value(self).ok().and_then(|v| v.as_str().map(str::to_string));
        f.write_str(name.as_deref().unwrap_or("?"))
    }
}

/// A monitored change at a time of the schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub time: u32,
    #[serde(flatten)]
    pub change: Change,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "change", rename_all = "snake_case")]
pub enum Change {
    /// C1: an attempt of `task` by `agent` failed.
    TaskFailure { agent: String, task: String },
    /// C2: a new p_succ.
    MissionProbability { value: f64 },
    /// C3: a new gamma.
    AssignmentThreshold { value: f64 },
    /// C4: a new PSuccess of one agent for one task instance.
    AgentProbability { agent: String, task: String, value: f64 },
}

impl Change {
    pub fn name(&self) -> &'static str {
        match self {
            Change::TaskFailure { .. } => "task_failure",
            Change::MissionProbability { .. } => "mission_probability",
            Change::AssignmentThreshold { .. } => "assignment_threshold",
            Change::AgentProbability { .. } => "agent_probability",
        }
    }
}

/// What one change set (the events of one time) led to. P and E are the deployed plan's for the rest
/// of the mission (null when no plan was found).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub time: u32,
    /// The change set, in the order given.
    pub changes: Vec<Change>,
    pub decision: DecisionKind,
    /// The stages re-run, in order (up to the failed one, if a stage failed).
    pub stages: Vec<Stage>,
    pub probability_of_success: Option<f64>,
    pub expected_cost: Option<f64>,
    pub latency_ms: f64,
    /// Why no plan was found: an answer (the planner proved the derived mission unsolvable, nothing
    /// feasible, a task no agent may do, re-planning disabled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The stage that failed instead of answering (planner timeout or error, checker failure): whether a
    /// plan exists is unknown. A "no plan" decision has a reason or an error, never both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<StageError>,
    /// The plan deployed after the decision (the old one after "none" and "no plan").
    pub deployed: Deployed,
}

/// A deployed plan: its file in the run folder (none when it was not kept in a file) and each task's
/// total bound of attempts by agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deployed {
    pub plan: Option<String>,
    pub max_attempts: BTreeMap<String, BTreeMap<String, u32>>,
}

impl Decision {
    /// The names of the set's changes, as the table shows them ("task_failure+agent_probability").
    pub fn change_names(&self) -> String {
        self.changes.iter().map(Change::name).collect::<Vec<_>>().join("+")
    }
}

/// A failure as adaptation.json records it: the exit code its kind maps to, and its message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageError {
    pub exit_code: i32,
    pub message: String,
}

impl From<&Error> for StageError {
    fn from(e: &Error) -> Self {
        StageError { exit_code: e.exit_code(), message: e.to_string() }
    }
}

/// adaptation.json.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AdaptationLog {
    pub schema_version: super::SchemaVersion,
    pub decisions: Vec<Decision>,
}

impl AdaptationLog {
    /// Writes the log to `path` through a temporary file in the same folder renamed over it: a rename
    /// is atomic, so a reader, or a kill at any moment, finds the previous complete log or this one.
    /// (No fsync: the promise is about the process being killed, not about power loss.)
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::files::write_new(path, to_json(self)?)
    }

    /// The log as a session grows it (see [`LogFile`]).
    pub fn create_file(&self, path: &Path) -> Result<LogFile> {
        self.save(path)?;
        LogFile::open(path, self.decisions.len())
    }

    /// The columns of the log's table, text and HTML alike.
    pub const COLUMNS: [&'static str; 7] =
        ["time", "change", "decision", "stages", "P[success]", "E[cost]", "latency ms"];

    /// The log as a text table, one row per decision, then the reason or error of each "no plan".
    pub fn table(&self) -> String {
        let [time, change, decision, stages, p, e, latency] = Self::COLUMNS;
        let mut out = format!("{time:>5}  {change:<22} {decision:<8} {stages:<22} {p:>12} {e:>12} {latency:>10}\n");
        for d in &self.decisions {
            let [time, change, decision, stages, p, e, latency] = d.cells();
            let _ = writeln!(out, "{time:>5}  {change:<22} {decision:<8} {stages:<22} {p:>12} {e:>12} {latency:>10}");
        }
        for d in &self.decisions {
            if let Some(e) = &d.error {
                let _ = writeln!(
                    out,
                    "at {}: {} failed (exit code {}): {}",
                    d.time,
                    d.change_names(),
                    e.exit_code,
                    e.message
                );
            } else if let Some(why) = &d.reason {
                let _ = writeln!(out, "at {}: {}: no plan: {why}", d.time, d.change_names());
            }
        }
        out
    }
}

/// adaptation.json as a session grows it: written whole when the session starts (see
/// [`AdaptationLog::save`]), then each decision appended in place, one write of its own bytes over the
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
            if let Err(e) = self.file.write_all_at(bytes.as_bytes(), at) {
                log.save(&self.path).map_err(|_| Error::io(&self.path, e))?;
                *self = LogFile::open(&self.path, log.decisions.len())?;
                return Ok(());
            }
            self.len = at + bytes.len() as u64;
            self.decisions += 1;
        }
        Ok(())
    }
}

impl Decision {
    /// The decision's row of the log's table (see [`AdaptationLog::COLUMNS`]).
    pub fn cells(&self) -> [String; 7] {
        let value = |x: Option<f64>, decimals: usize| x.map_or("-".to_string(), |v| format!("{v:.decimals$}"));
        [
            self.time.to_string(),
            self.change_names(),
            self.decision.to_string(),
            self.stages.iter().map(Stage::to_string).collect::<Vec<_>>().join(","),
            value(self.probability_of_success, 9),
            value(self.expected_cost, 6),
            format!("{:.1}", self.latency_ms),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decision(time: u32) -> Decision {
        Decision {
            time,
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
        }
    }

    #[test]
    fn a_log_grown_a_decision_at_a_time_is_the_whole_log_written_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        let mut log = AdaptationLog::default();
        let mut file = log.create_file(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), to_json(&log).unwrap());
        for time in 0..4 {
            log.decisions.push(decision(time));
            file.append(&log).unwrap();
            assert_eq!(std::fs::read_to_string(&path).unwrap(), to_json(&log).unwrap(), "after {time}");
        }
        let read: AdaptationLog = crate::output::from_json(&path).unwrap();
        assert_eq!(read, log);
    }
}
