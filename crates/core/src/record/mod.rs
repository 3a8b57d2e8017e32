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
    StageError, Start, Survivors,
};
pub use baseline::{BaselinePoint, BaselineResult, BaselineStatus};
pub use pareto::{ParetoReport, ReportedSolution, attempts_by_agent, attempts_of, check_bounds};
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
    /// Exactly the whole number of this orchestrate's layout: `"1"`, `1.0`, `null` or another number
    /// is refused by what it is, not by a Rust type's name.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let value = <serde_json::Value as serde::Deserialize>::deserialize(deserializer)?;
        if value.as_u64() == Some(u64::from(SCHEMA_VERSION)) {
            return Ok(SchemaVersion(SCHEMA_VERSION));
        }
        Err(serde::de::Error::custom(format!(
            "schema_version {value}: this orchestrate reads records of schema_version {SCHEMA_VERSION}; write the \
             record again with it"
        )))
    }
}

/// Pretty JSON with a final newline, as every output file is written.
pub fn to_json<T: serde::Serialize>(value: &T) -> crate::error::Result<String> {
    Ok(serde_json::to_string_pretty(value)? + "\n")
}

/// One of our records' text (of the file `file`) read back: what does not parse is that file's input
/// error, naming the file and the place in it: the line and column of malformed JSON, else the field
/// (`solutions[0].max_attempts`), with the message in the words a spec's error uses.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> crate::error::Result<T> {
    let refused = |e: &serde_json::Error, path: String| {
        let (place, message) = if e.is_syntax() || e.is_eof() {
            (format!("line {} column {}", e.line(), e.column()), format!("malformed JSON: {e}"))
        } else {
            (if path == "." { "the record".to_string() } else { path }, crate::mission::strip_position(&e.to_string()))
        };
        crate::error::Error::invalid(format!("{file}: {place}"), message)
    };
    let mut json = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut json).map_err(|e| refused(e.inner(), e.path().to_string()))?;
    json.end().map_err(|e| refused(&e, String::new()))?;
    Ok(value)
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
