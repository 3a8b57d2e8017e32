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
