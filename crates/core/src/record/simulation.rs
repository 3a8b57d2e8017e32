//! `orchestrate simulate --json`: Monte Carlo executions of the deployed plan beside its verified values.

use super::SchemaVersion;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationReport {
    pub schema_version: SchemaVersion,
    pub runs: usize,
    pub success_rate: f64,
    pub success_interval: [f64; 2],
    pub mean_cost: f64,
    pub cost_interval: [f64; 2],
    /// The deployed plan's P and E from the native checker.
    pub verified_probability: f64,
    pub verified_cost: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveReport>,
    /// How long the successful runs took, in the schedule's units (none succeeded: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<DurationReport>,
}

/// The mission's duration over the successful runs (without adaptation), beside the deployed plan's
/// nominal and worst-case makespan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DurationReport {
    pub mean: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub median: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub p90: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub p99: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub max: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub nominal: f64,
    #[serde(serialize_with = "super::time::whole")]
    pub worst_case: f64,
}

/// The same runs with the adaptation loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveReport {
    pub success_rate: f64,
    pub success_interval: [f64; 2],
    pub mean_cost: f64,
    pub cost_interval: [f64; 2],
    /// Decisions that deployed another plan (A1; A2 and A3 cannot occur here), over all runs.
    pub adaptations: u64,
}
