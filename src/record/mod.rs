//! The files orchestrate writes and reads back, typed, each with its `schema_version`: pareto.json,
//! run.json, adaptation.json, the simulation and the baseline (schedule.json is the plan's own
//! `plan::schedule::Schedule`, below this module). A module of its own so that the stages that write
//! them and the report that shows them depend on it and not on each other (the logic that fills each
//! one stays with its stage).

pub mod adaptation;
pub mod baseline;
pub mod pareto;
pub mod run;
pub mod simulation;

pub use adaptation::{AdaptationLog, Change, Decision, DecisionKind, Deployed, Event, LogFile, StageError};
pub use baseline::{BaselinePoint, BaselineResult, BaselineStatus};
pub use pareto::{ParetoReport, ReportedSolution, attempts_by_agent, attempts_of};
pub use run::{Origin, Quality, RunConfig, RunRecord, StageRecord};
pub use simulation::{AdaptiveReport, SimulationReport};

pub use crate::output::{SCHEMA_VERSION, SchemaVersion};
