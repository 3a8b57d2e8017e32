//! The records orchestrate writes and reads back, typed: run.json and adaptation.json. A module of its own so that the stages that write them and the report that shows
//! them depend on it and not on each other.

pub mod adaptation;
pub mod run;

pub use adaptation::{AdaptationLog, Decision, DecisionKind, StageError};
pub use run::{Origin, Quality, RunConfig, RunRecord, StageRecord};
