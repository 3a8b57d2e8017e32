//! schedule.json: when each attempt of each action of a plan starts (plan::schedule computes it).

use super::SchemaVersion;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    pub schema_version: SchemaVersion,
    pub actions: Vec<ScheduledAction>,
    /// The time the last action ends.
    pub makespan: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduledAction {
    pub index: usize,
    pub agent: String,
    /// Start time of each attempt (a move has one); the action ends one unit after the last.
    pub attempts: Vec<u32>,
}

impl ScheduledAction {
    pub fn start(&self) -> u32 {
        self.attempts[0]
    }

    pub fn end(&self) -> u32 {
        self.attempts.last().expect("at least one attempt") + 1
    }
}
