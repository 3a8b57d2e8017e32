//! Every file orchestrate writes and reads back, typed, each with its `schema_version`: pareto.json,
//! run.json, adaptation.json, schedule.json, the simulation and the baseline. A module of its own so
//! that the stages that write them and the report that shows them depend on it and not on each other
//! (the logic that fills each one stays with its stage).

pub mod adaptation;
pub mod baseline;
pub mod pareto;
pub mod run;
pub mod schedule;
pub mod simulation;

pub use adaptation::{AdaptationLog, Decision, DecisionKind, StageError};
pub use baseline::{BaselinePoint, BaselineResult, BaselineStatus};
pub use pareto::{ParetoReport, ReportedSolution, attempts_by_agent, attempts_of};
pub use run::{Origin, Quality, RunConfig, RunRecord, StageRecord};
pub use schedule::{Schedule, ScheduledAction};
pub use simulation::{AdaptiveReport, SimulationReport};

use serde::{Deserialize, Deserializer, Serialize};

/// The layout of the records this orchestrate writes and reads: raised when a field changes meaning or
/// goes, so that a record of another layout is refused by name rather than misread.
pub const SCHEMA_VERSION: u32 = 1;

/// A record's `schema_version`: this orchestrate's when written; on reading, any other is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(transparent)]
pub struct SchemaVersion(u32);

impl Default for SchemaVersion {
    fn default() -> Self {
        SchemaVersion(SCHEMA_VERSION)
    }
}

impl<'de> Deserialize<'de> for SchemaVersion {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let version = u32::deserialize(deserializer)?;
        if version != SCHEMA_VERSION {
            return Err(serde::de::Error::custom(format!(
                "schema_version {version}: this orchestrate reads records of schema_version {SCHEMA_VERSION}; \
                 write the record again with it"
            )));
        }
        Ok(SchemaVersion(version))
    }
}
