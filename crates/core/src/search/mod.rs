//! S4: the search for attempt bounds. Every search evaluates vectors through an [`Evaluator`], which
//! composes the checker's answers (per agent or monolithic) and caches them.

pub mod dominance;
pub mod exact;
pub mod front;
pub mod nsga2;
pub mod seeds;
pub mod synthesis;

pub use synthesis::{Reference, SearchConfig};

use crate::checker::{Checker, Composition, Measure, Query, Scope};
use crate::error::{Error, Result};
use crate::model::{Attempts, RetryModel};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A searched point: attempt bounds and their verified values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    pub attempts: Attempts,
    pub probability_of_success: f64,
    pub expected_cost: f64,
}

impl Solution {
    pub fn feasible(&self, mission_probability_of_success: f64) -> bool {
        self.probability_of_success >= mission_probability_of_success
    }

    pub fn value(&self) -> dominance::Value {
        (self.probability_of_success, self.expected_cost)
    }

    /// Pareto dominance for (max P, min E), up to the tolerance of [`dominance`].
    pub fn dominates(&self, other: &Solution) -> bool {
        dominance::dominates(self.value(), other.value())
    }

    /// Constrained domination (Deb): a feasible solution dominates an infeasible one; of two infeasible
    /// ones the smaller violation of P >= p_succ wins; of two feasible ones, Pareto dominance.
    pub fn constrained_dominates(&self, other: &Solution, p_succ: f64) -> bool {
        match (self.feasible(p_succ), other.feasible(p_succ)) {
            (true, false) => true,
            (false, true) => false,
            (false, false) => dominance::higher_p(self.probability_of_success, other.probability_of_success),
            (true, true) => self.dominates(other),
        }
    }
}

/// Which search S4 runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SearchKind {
    /// The paper's NSGA-II.
    Nsga2,
    /// The exact Pareto front of the plan (dynamic programming over each agent's actions).
    Exact,
    /// A front within 0.1% of the exact one where P reaches p_succ, for plans whose exact front is
    /// too large: the same programme, thinned at each step within a certified factor.
    Epsilon,
    /// Every attempt vector (at most 10^6).
    Exhaustive,
}

/// Counts for run.json.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EvaluationStats {
    /// Attempt vectors evaluated.
    pub evaluations: u64,
    /// Checker queries answered from the cache.
    pub cache_hits: u64,
    /// Checker queries sent.
    pub checks: u64,
    /// Largest model checked (states, transitions).
    pub states: Count,
    pub transitions: Count,
}

/// A count that may not fit in 64 bits (a model's states): a number where it fits, else the text
/// "more than 18446744073709551614", never a saturated number that looks measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Count(pub u64);

const TOO_MANY: &str = "more than 18446744073709551614";

impl std::fmt::Display for Count {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == u64::MAX { f.write_str(TOO_MANY) } else { write!(f, "{}", self.0) }
    }
}

impl Serialize for Count {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        if self.0 == u64::MAX { serializer.serialize_str(TOO_MANY) } else { serializer.serialize_u64(self.0) }
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Count, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Number(u64),
            Text(String),
        }
        match Either::deserialize(deserializer)? {
            Either::Number(n) if n < u64::MAX => Ok(Count(n)),
            Either::Text(t) if t == TOO_MANY => Ok(Count(u64::MAX)),
            _ => Err(serde::de::Error::custom(format!("expected a count below 2^64 - 1 or \"{TOO_MANY}\""))),
        }
    }
}

/// Evaluates attempt vectors with a checker under a composition, caching each query's answer.
pub struct Evaluator<'a> {
    model: &'a RetryModel,
    checker: &'a mut dyn Checker,
    composition: Composition,
    cache: HashMap<Query, Measure>,
    pub stats: EvaluationStats,
}

impl<'a> Evaluator<'a> {
    pub fn new(model: &'a RetryModel, checker: &'a mut dyn Checker, composition: Composition) -> Self {
        Evaluator { model, checker, composition, cache: HashMap::new(), stats: EvaluationStats::default() }
    }

    pub fn model(&self) -> &RetryModel {
        self.model
    }

    fn queries(&self, attempts: &[u32]) -> Vec<Query> {
        match self.composition {
            Composition::PerAgent => self
                .model
                .agents
                .iter()
                .enumerate()
                .map(|(i, a)| Query { scope: Scope::Agent(i), attempts: attempts[a.genes.clone()].to_vec() })
                .collect(),
            Composition::Monolithic => vec![Query { scope: Scope::Mission, attempts: attempts.to_vec() }],
        }
    }

    /// Evaluates a batch; the checker sees each distinct uncached query once.
    /// P and E of each vector; under a worst-case deadline, of the vector repaired to meet it (the
    /// solutions then hold the repaired bounds).
    pub fn evaluate(&mut self, batch: &[Attempts]) -> Result<Vec<Solution>> {
        let repaired: Vec<Attempts>;
        let batch = match &self.model.worst_case {
            None => batch,
            Some(w) => {
                repaired = batch
                    .iter()
                    .map(|a| {
                        self.model.check_attempts(a)?;
                        w.repair(a).ok_or_else(|| Error::NoFeasible(w.too_late()))
                    })
                    .collect::<Result<_>>()?;
                &repaired
            }
        };
        let per_vector: Vec<Vec<Query>> = batch
            .iter()
            .map(|a| {
                self.model.check_attempts(a)?;
                Ok(self.queries(a))
            })
            .collect::<Result<_>>()?;
        let mut missing: Vec<Query> = Vec::new();
        let mut asked: std::collections::HashSet<&Query> = std::collections::HashSet::new();
        for q in per_vector.iter().flatten() {
            if self.cache.contains_key(q) || !asked.insert(q) {
                self.stats.cache_hits += 1;
            } else {
                missing.push(q.clone());
            }
        }
        if !missing.is_empty() {
            let measures = self.checker.check(self.model, &missing)?;
            if measures.len() != missing.len() {
                return Err(Error::Checker(format!("{} answers for {} queries", measures.len(), missing.len())));
            }
            self.stats.checks += missing.len() as u64;
            for (q, m) in missing.into_iter().zip(measures) {
                self.stats.states = self.stats.states.max(Count(m.states));
                self.stats.transitions = self.stats.transitions.max(Count(m.transitions));
                self.cache.insert(q, m);
            }
        }
        self.stats.evaluations += batch.len() as u64;
        Ok(batch
            .iter()
            .zip(per_vector)
            .map(|(attempts, queries)| {
                let (mut p, mut e) = (1.0, 0.0);
                for q in &queries {
                    let m = &self.cache[q];
                    p *= m.probability;
                    e += m.expected_cost;
                }
                Solution { attempts: attempts.clone(), probability_of_success: p, expected_cost: e }
            })
            .collect())
    }
}

/// The outcome of S4: distinct non-dominated solutions, feasible ones first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParetoSet {
    pub mission_probability_of_success: f64,
    pub solutions: Vec<Solution>,
    /// Per solution, the exact front's attempt vectors it stands for (exact search): those with its
    /// values, and those it equals or dominates within the tolerance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged: Vec<u64>,
}

impl ParetoSet {
    /// The reported front of some solutions (`front::non_dominated`: no two equal or dominating one
    /// another within the tolerance), ordered feasible first, then by decreasing P and increasing E. (Constrained domination steers the GA;
    /// the set keeps the whole front and marks feasibility, so nothing below p_succ passes as feasible.)
    pub fn from_solutions(solutions: &[Solution], p_succ: f64) -> ParetoSet {
        let mut kept = front::non_dominated(solutions);
        sort_solutions(&mut kept, p_succ);
        ParetoSet { mission_probability_of_success: p_succ, solutions: kept, merged: Vec::new() }
    }

    pub fn feasible(&self) -> impl Iterator<Item = &Solution> {
        self.solutions.iter().filter(|s| s.feasible(self.mission_probability_of_success))
    }

    pub fn has_feasible(&self) -> bool {
        self.feasible().next().is_some()
    }
}

/// Feasible first, then by decreasing P, increasing E, and the attempt vector for a stable order.
pub fn sort_solutions(solutions: &mut [Solution], p_succ: f64) {
    solutions.sort_by(|a, b| compare_solutions(a, b, p_succ));
}

pub fn compare_solutions(a: &Solution, b: &Solution, p_succ: f64) -> std::cmp::Ordering {
    b.feasible(p_succ)
        .cmp(&a.feasible(p_succ))
        .then(b.probability_of_success.total_cmp(&a.probability_of_success))
        .then(a.expected_cost.total_cmp(&b.expected_cost))
        .then(a.attempts.cmp(&b.attempts))
}
/// Which feasible plan to deploy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Preference {
    /// Least expected cost; ties broken by higher probability.
    #[default]
    Cost,
    /// Highest probability of success; ties broken by lower cost.
    Probability,
    /// Soonest worst-case finish (every attempt the bounds allow, on the mission's clock); ties broken
    /// by lower cost.
    Makespan,
}

impl Preference {
    /// The index of the preferred feasible solution, if any; `worst_case` gives a solution's (by
    /// index) worst-case makespan, which only `Makespan` asks.
    pub fn select(self, solutions: &[Solution], p_succ: f64, worst_case: &dyn Fn(usize) -> f64) -> Option<usize> {
        solutions
            .iter()
            .enumerate()
            .filter(|(_, s)| s.feasible(p_succ))
            .min_by(|&(i, a), &(j, b)| match self {
                Preference::Makespan => worst_case(i)
                    .total_cmp(&worst_case(j))
                    .then(a.expected_cost.total_cmp(&b.expected_cost))
                    .then(b.probability_of_success.total_cmp(&a.probability_of_success)),
                Preference::Cost => a
                    .expected_cost
                    .total_cmp(&b.expected_cost)
                    .then(b.probability_of_success.total_cmp(&a.probability_of_success)),
                Preference::Probability => b
                    .probability_of_success
                    .total_cmp(&a.probability_of_success)
                    .then(a.expected_cost.total_cmp(&b.expected_cost)),
            })
            .map(|(i, _)| i)
    }
}

display_by_serde_name!(SearchKind, Preference);

#[cfg(test)]
mod tests;
