//! Probabilistic model checkers behind one trait, the port of S4: the built-in exact checker here,
//! Storm's workers in orchestrate-workers. A checker answers P[F "success"] and R{"cost"}[F "done"]
//! for attempt bounds.

pub mod native;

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

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum CheckerKind {
    /// Storm where every model checked fits its state limit, else the native checker.
    Auto,
    Storm,
    Native,
}

/// The most states of a model `auto` gives Storm: it checks one in about a second (2.4 million states
/// take it about 1.5 s a check, which made a 30-task S4 take 49 s where the native checker took 2.6).
const AUTO_STATES: u64 = 1_000_000;

impl CheckerKind {
    /// The checker `auto` stands for on this model, and why, in words; other kinds stand for
    /// themselves. Storm's largest models are at the largest bounds (states grow with every bound).
    pub fn resolve(self, model: &RetryModel, composition: Composition) -> (CheckerKind, Option<String>) {
        if self != CheckerKind::Auto {
            return (self, None);
        }
        let attempts = model.max_attempts();
        let queries: Vec<Query> = match composition {
            Composition::PerAgent => (0..model.agents.len())
                .map(|i| Query { scope: Scope::Agent(i), attempts: attempts[model.agents[i].genes.clone()].to_vec() })
                .collect(),
            Composition::Monolithic => vec![Query { scope: Scope::Mission, attempts }],
        };
        let largest = queries.iter().map(|q| (native::query_size(model, q).0, q.scope)).max_by_key(|(s, _)| *s);
        match largest {
            Some((states, scope)) if states > u128::from(AUTO_STATES) => {
                let what = match scope {
                    Scope::Agent(i) => {
                        format!("agent {}'s chain", crate::mission::symbols::quoted(&model.agents[i].agent))
                    }
                    Scope::Mission => "the mission's product".to_string(),
                };
                let states =
                    if states >= u128::from(u64::MAX) { "more than 2^64".to_string() } else { states.to_string() };
                let why = format!(
                    "the native checker (closed form): {what} has {states} states at its largest bounds, above the \
                     {AUTO_STATES} up to which Storm checks a model in about a second"
                );
                (CheckerKind::Native, Some(why))
            }
            _ => (CheckerKind::Storm, Some(format!("Storm: every model has at most {AUTO_STATES} states"))),
        }
    }
}

/// How the mission's values are obtained from the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Composition {
    /// Each agent's module alone: P is the product, E the sum (exact: docs/ARCHITECTURE.md, "Composition").
    PerAgent,
    /// The whole interleaving product, as the paper checked it.
    Monolithic,
}

display_by_serde_name!(CheckerKind, Composition);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_storm_for_models_it_checks_quickly_and_native_past_them_saying_why() {
        let mut spec = crate::mission::Spec::parse(&crate::testing::read("specs/vineyard.json")).unwrap();
        let plan = crate::plan::tests::example3();
        let model = |spec: &crate::mission::Spec| {
            RetryModel::new(&crate::mission::Mission::from_spec("v", spec).unwrap(), &plan).unwrap()
        };
        let (kind, why) = CheckerKind::Auto.resolve(&model(&spec), Composition::PerAgent);
        assert_eq!((kind, why.as_deref()), (CheckerKind::Storm, Some("Storm: every model has at most 1000000 states")));
        // The product of the same chains is past it (the paper's Example 3: 1.8 million states).
        let (kind, why) = CheckerKind::Auto.resolve(&model(&spec), Composition::Monolithic);
        assert_eq!(kind, CheckerKind::Native);
        assert!(why.unwrap().contains("the mission's product has "));
        for agent in &mut spec.agents {
            agent.tasks.iter_mut().for_each(|c| c.number_of_retries = 100_000);
        }
        let (kind, why) = CheckerKind::Auto.resolve(&model(&spec), Composition::PerAgent);
        assert_eq!(kind, CheckerKind::Native);
        assert!(why.unwrap().contains("states at its largest bounds, above the 1000000"));
        assert_eq!(CheckerKind::Storm.resolve(&model(&spec), Composition::PerAgent), (CheckerKind::Storm, None));
    }
}
