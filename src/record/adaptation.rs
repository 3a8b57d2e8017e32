//! adaptation.json: the decisions of one adaptation session, their atomic saving and their text table.

use crate::error::{Error, Result};
use crate::output::to_json;
use serde::{Deserialize, Serialize};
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

impl DecisionKind {
    /// The name adaptation.json gives it.
    pub fn name(self) -> &'static str {
        match self {
            DecisionKind::None => "none",
            DecisionKind::A1 => "A1",
            DecisionKind::A2 => "A2",
            DecisionKind::A3 => "A3",
            DecisionKind::NoPlan => "no plan",
        }
    }
}

/// What one event led to. P and E are the deployed plan's for the rest of the mission (null when no
/// plan was found).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub time: u32,
    pub change: String,
    pub decision: DecisionKind,
    /// The stages re-run, in order (up to the failed one, if a stage failed).
    pub stages: Vec<String>,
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
    pub decisions: Vec<Decision>,
}

impl AdaptationLog {
    /// Writes the log to `path` through a temporary file in the same folder renamed over it: a rename
    /// is atomic, so a reader, or a kill at any moment, finds the previous complete log or this one.
    /// (No fsync: the promise is about the process being killed, not about power loss.)
    pub fn save(&self, path: &Path) -> Result<()> {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("adaptation.json");
        let temp = path.with_file_name(format!(".{name}.partial"));
        crate::error::write(&temp, to_json(self)?)?;
        std::fs::rename(&temp, path).map_err(|e| Error::io(path, e))
    }

    /// The log as a text table, one row per decision, then the reason or error of each "no plan".
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:>5}  {:<22} {:<8} {:<22} {:>12} {:>12} {:>10}\n",
            "time", "change", "decision", "stages", "P[success]", "E[cost]", "latency ms"
        );
        let value = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.6}"));
        for d in &self.decisions {
            let _ = writeln!(
                out,
                "{:>5}  {:<22} {:<8} {:<22} {:>12} {:>12} {:>10.3}",
                d.time,
                d.change,
                d.decision.name(),
                d.stages.join(","),
                value(d.probability_of_success),
                value(d.expected_cost),
                d.latency_ms
            );
        }
        for d in &self.decisions {
            if let Some(e) = &d.error {
                let _ = writeln!(out, "at {}: {} failed (exit code {}): {}", d.time, d.change, e.exit_code, e.message);
            } else if let Some(why) = &d.reason {
                let _ = writeln!(out, "at {}: {}: no plan: {why}", d.time, d.change);
            }
        }
        out
    }
}
