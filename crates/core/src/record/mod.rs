//! The files orchestrate writes and reads back, typed, each with its `schema_version`: pareto.json,
//! run.json, adaptation.json, the simulation and the baseline (schedule.json is the plan's own
//! `plan::schedule::Schedule`, below this module). A module of its own so that the stages that write
//! them and the report that shows them depend on it and not on each other (the logic that fills each
//! one stays with its stage).

pub mod adaptation;
pub mod baseline;
pub mod evochecker;
pub mod pareto;
pub mod run;
pub mod simulation;
pub mod time;

pub use adaptation::{
    AdaptationLog, BoundChange, Change, Decision, DecisionKind, Degraded, Deployed, Event, Executed, Explanation,
    StageError, Survivors,
};
pub use baseline::{BaselinePoint, BaselineResult, BaselineStatus};
pub use pareto::{ParetoReport, ReportedSolution, attempts_by_agent, attempts_of};
pub use run::{Origin, Quality, RunConfig, RunRecord, StageRecord};
pub use simulation::{AdaptiveReport, DurationReport, SimulationReport};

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

/// Pretty JSON with a final newline, as every output file is written.
pub fn to_json<T: serde::Serialize>(value: &T) -> crate::error::Result<String> {
    Ok(serde_json::to_string_pretty(value)? + "\n")
}

/// One of our records' text (of the file `file`) read back: what does not parse is that file's input
/// error, with serde's place in it.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> crate::error::Result<T> {
    serde_json::from_str(text).map_err(|source| crate::error::Error::Json { place: file.to_string(), source })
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
}
