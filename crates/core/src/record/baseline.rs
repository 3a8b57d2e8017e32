//! pareto-baseline.json: the full MDP's Pareto front from Storm's multi-objective engine, or why not.

use super::SchemaVersion;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaselineStatus {
    #[serde(rename = "solved")]
    Solved,
    #[serde(rename = "too large")]
    TooLarge,
    #[serde(rename = "timeout")]
    Timeout,
    /// Storm ran out of the memory budget given to it (`--memory-limit`).
    #[serde(rename = "out of memory")]
    OutOfMemory,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaselinePoint {
    pub probability_of_success: f64,
    pub expected_cost: f64,
}

/// What pareto-baseline.json holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineResult {
    pub schema_version: SchemaVersion,
    pub status: BaselineStatus,
    /// The MDP's size; null unless solved (Storm stops building a model that is too large).
    pub states: Option<u64>,
    pub transitions: Option<u64>,
    /// Storm's time to parse, build and check when solved; the wall-clock time spent otherwise.
    pub seconds: f64,
    /// The vertices of Storm's achievable front, by increasing probability; empty unless solved.
    pub points: Vec<BaselinePoint>,
}

impl BaselineResult {
    /// The text `orchestrate baseline` prints: status and time, the MDP's size, the front's vertices.
    pub fn summary(&self, mission: &str) -> String {
        let mut out = format!(
            "baseline for {mission}: {}, {:.3} s\n",
            serde_json::to_value(self.status).unwrap_or_default(),
            self.seconds
        );
        if let (Some(s), Some(t)) = (self.states, self.transitions) {
            out.push_str(&format!("full MDP: {s} states, {t} transitions\n"));
        }
        for p in &self.points {
            out.push_str(&format!("  P = {:.9}  E = {:.6}\n", p.probability_of_success, p.expected_cost));
        }
        out
    }
}
