//! run.json: what a run or a synthesis did, how it was configured, and how long each stage took.

use crate::checker::{CheckerKind, Composition};
use crate::planner::{Engine, PlannerMode, PlannerRecord};
use crate::search::front::FrontQuality;
use crate::search::{EvaluationStats, Preference, SearchKind};
use crate::stages::Stage;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub schema_version: super::SchemaVersion,
    pub mission: String,
    pub config: RunConfig,
    pub seed: u64,
    /// orchestrate's, the planner's that made the plan, the checker's.
    pub versions: BTreeMap<String, String>,
    pub stages: BTreeMap<Stage, StageRecord>,
    pub quality: Quality,
    /// The deployed plan's makespan (none deployed: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub makespan: Option<crate::plan::schedule::Makespan>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    #[serde(flatten)]
    pub origin: Origin,
    /// The checker that ran (what `auto` stood for, where it was asked).
    pub checker: CheckerKind,
    /// Why `auto` chose it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checker_choice: Option<String>,
    pub composition: Composition,
    pub search: SearchKind,
    pub population: usize,
    pub evaluations: usize,
    pub preference: Preference,
}

/// Where the plan came from: planned by `run`, an earlier run's for `synthesize`, or re-planned by
/// an A3 of `adapt`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Origin {
    KeptPlan {
        spec: String,
        planner: Engine,
        planner_timeout_s: f64,
        planner_budget_s: Option<f64>,
        planner_mode: PlannerMode,
    },
    Synthesized {
        synthesized_from: String,
    },
    Replanned {
        /// The time of the change set whose A3 made the plan.
        #[serde(serialize_with = "super::time::whole")]
        replanned_at: f64,
    },
}

/// One stage: its seconds, and S2's planner or S4's counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    pub seconds: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<PlannerRecord>,
    #[serde(default, flatten, skip_serializing_if = "Option::is_none")]
    pub counts: Option<EvaluationStats>,
}

/// The front's quality, against the plan's exact front where it was computed within its budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    #[serde(flatten)]
    pub front: FrontQuality,
    /// "computed: N points in S s", or "skipped: " and the budget exceeded.
    pub exact_front: String,
}
