//! Probabilistic model checkers behind one trait: Storm (a stormpy worker subprocess) and the built-in
//! exact checker. A checker answers P[F "success"] and R{"cost"}[F "done"] for attempt bounds.

pub mod native;
pub mod storm;

use crate::error::Result;
use crate::model::RetryModel;
use serde::{Deserialize, Serialize};

/// What one check computes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measure {
    pub probability: f64,
    pub expected_cost: f64,
    pub states: u64,
    pub transitions: u64,
}

/// What a query checks: one agent's module alone (per-agent composition) or the whole product.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scope {
    Agent(usize),
    Mission,
}

impl Scope {
    /// The indices of the model's agents the scope covers.
    pub fn agents(self, model: &crate::model::RetryModel) -> Vec<usize> {
        match self {
            Scope::Agent(i) => vec![i],
            Scope::Mission => crate::model::prism::all_agents(model),
        }
    }
}

/// A check: the scope and its bounds (the agent's own genes for `Agent`, all genes for `Mission`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Query {
    pub scope: Scope,
    pub attempts: Vec<u32>,
}

pub trait Checker {
    /// The checker's name as the CLI spells it.
    fn name(&self) -> &'static str;
    /// Checks every query (a checker may run them in parallel); the answers come back in order.
    fn check(&mut self, model: &RetryModel, queries: &[Query]) -> Result<Vec<Measure>>;
    /// Tool versions for run.json.
    /// The checker's name and version (and its libraries'), for run.json.
    fn versions(&mut self) -> Result<std::collections::BTreeMap<String, String>>;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum CheckerKind {
    Storm,
    Native,
}

/// How the mission's values are obtained from the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Composition {
    /// Each agent's module alone: P is the product, E the sum (exact: docs/ARCHITECTURE.md, "Composition").
    PerAgent,
    /// The whole interleaving product, as the paper checked it.
    Monolithic,
}

/// The checker of a kind: Storm with `workers` worker processes and a timeout per check (its
/// warnings to `progress`), or the native one.
pub fn make(
    kind: CheckerKind,
    workers: usize,
    timeout: std::time::Duration,
    progress: &crate::progress::Progress,
) -> Result<Box<dyn Checker>> {
    Ok(match kind {
        CheckerKind::Storm => Box::new(storm::StormChecker::new(workers, timeout)?.with_progress(progress.clone())),
        CheckerKind::Native => Box::new(native::NativeChecker),
    })
}

/// Storm workers by default: one per core, at most four (more only wait for the search).
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get().min(4))
}

display_as_flag_value!(CheckerKind, Composition);
