//! pareto.json: the Pareto set of a run or an adaptation, with each solution's bounds by agent and task.

use super::SchemaVersion;
use crate::checker::{CheckerKind, Composition};
use crate::error::{Error, Result};
use crate::model::RetryModel;
use crate::search::{ParetoSet, Preference, SearchKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// pareto.json: the Pareto set of a run, with each solution's bounds by agent and task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParetoReport {
    pub schema_version: SchemaVersion,
    pub spec: String,
    pub mission_probability_of_success: f64,
    pub checker: CheckerKind,
    pub composition: Composition,
    pub search: SearchKind,
    /// Index in `solutions` of the plan deployed by the selection policy (none if nothing is feasible).
    pub deployed: Option<usize>,
    pub solutions: Vec<ReportedSolution>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportedSolution {
    pub probability_of_success: f64,
    pub expected_cost: f64,
    pub feasible: bool,
    /// Attempt vectors of the exact front that the exact search merged into this one (with these values,
    /// or equal or dominated within the tolerance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merged: Option<u64>,
    pub max_attempts: BTreeMap<String, BTreeMap<String, u32>>,
    /// The plan's makespan with these bounds: nominal (every first attempt succeeds, the same for
    /// every solution of a plan) and worst case (every attempt they allow).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub makespan: Option<crate::plan::schedule::Makespan>,
}

/// The bounds of a vector keyed by agent and task.
pub fn attempts_by_agent(model: &RetryModel, attempts: &[u32]) -> BTreeMap<String, BTreeMap<String, u32>> {
    let mut out: BTreeMap<String, BTreeMap<String, u32>> = BTreeMap::new();
    for a in &model.agents {
        out.entry(a.agent.clone()).or_default();
    }
    for (g, &n) in model.genes.iter().zip(attempts) {
        out.entry(g.agent.clone()).or_default().insert(g.task.clone(), n);
    }
    out
}

/// Bounds read back from a record (`place` names them, e.g. `pareto.json: solutions[3]`), checked
/// against the model of their plan as strictly as a spec: none for a task its agent does not do in
/// it, each a number of attempts the spec allows, and with `complete` one for every task of the plan
/// (a deployment after A2 bounds only the tasks still to do).
pub fn check_bounds(
    model: &RetryModel,
    bounds: &BTreeMap<String, BTreeMap<String, u32>>,
    place: &str,
    complete: bool,
) -> Result<()> {
    let at = |agent: &str, task: &str| format!("{place}.max_attempts.{agent}.{task}");
    for g in &model.genes {
        match bounds.get(&g.agent).and_then(|m| m.get(&g.task)) {
            None if complete => {
                return Err(Error::invalid(at(&g.agent, &g.task), "missing bound for a task of the plan"));
            }
            None => {}
            Some(&n) if n < 1 || n > g.max_attempts => {
                return Err(Error::invalid(
                    at(&g.agent, &g.task),
                    format!("{n} is not a number of attempts the spec allows ([1, {}])", g.max_attempts),
                ));
            }
            Some(_) => {}
        }
    }
    let of_plan = |agent: &str, task: &str| model.genes.iter().any(|g| g.agent == agent && g.task == task);
    match bounds.iter().flat_map(|(a, t)| t.keys().map(move |t| (a, t))).find(|(a, t)| !of_plan(a, t)) {
        Some((agent, task)) => {
            Err(Error::invalid(at(agent, task), format!("{agent} does not do {task} in the plan these bounds are for")))
        }
        None => Ok(()),
    }
}

/// The vector of a solution read back from pareto.json, in the model's gene order.
pub fn attempts_of(model: &RetryModel, solution: &ReportedSolution) -> Result<Vec<u32>> {
    model
        .genes
        .iter()
        .map(|g| {
            solution.max_attempts.get(&g.agent).and_then(|m| m.get(&g.task)).copied().ok_or_else(|| {
                Error::invalid(format!("pareto.json max_attempts.{}.{}", g.agent, g.task), "missing bound")
            })
        })
        .collect()
}

impl ParetoReport {
    /// The report of `set`, each solution with its `makespan` (from its bounds by agent and task) and
    /// the one `preference` deploys.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        spec: &str,
        model: &RetryModel,
        set: &ParetoSet,
        checker: CheckerKind,
        composition: Composition,
        search: SearchKind,
        preference: Preference,
        makespan: &dyn Fn(&BTreeMap<String, BTreeMap<String, u32>>) -> crate::plan::schedule::Makespan,
    ) -> ParetoReport {
        let p_succ = set.mission_probability_of_success;
        let solutions: Vec<ReportedSolution> = set
            .solutions
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let max_attempts = attempts_by_agent(model, &s.attempts);
                ReportedSolution {
                    probability_of_success: s.probability_of_success,
                    expected_cost: s.expected_cost,
                    feasible: s.feasible(p_succ),
                    merged: set.merged.get(i).copied(),
                    makespan: Some(makespan(&max_attempts)),
                    max_attempts,
                }
            })
            .collect();
        let worst_case = |i: usize| solutions[i].makespan.map_or(0.0, |m| m.worst_case);
        let deployed = preference.select(&set.solutions, p_succ, &worst_case);
        ParetoReport {
            schema_version: SchemaVersion::default(),
            spec: spec.to_string(),
            mission_probability_of_success: p_succ,
            checker,
            composition,
            search,
            deployed,
            solutions,
        }
    }

    /// pareto.json's text (of the file `file`) read back and checked as strictly as a spec: what a
    /// tampered file claims (a P outside [0, 1], a negative cost, a `feasible` flag that P
    /// contradicts, a deployed plan that is not feasible) is refused, naming the place.
    pub fn parse(text: &str, file: &str) -> Result<ParetoReport> {
        let report: ParetoReport = super::parse_json(text, file)?;
        let bad = |place: String, message: String| Err(Error::invalid(format!("{file}: {place}"), message));
        let p_succ = report.mission_probability_of_success;
        if !(0.0..=1.0).contains(&p_succ) {
            return bad("mission_probability_of_success".into(), format!("{p_succ} is not in [0, 1]"));
        }
        for (i, s) in report.solutions.iter().enumerate() {
            let place = |field: &str| format!("solutions[{i}].{field}");
            if !(0.0..=1.0).contains(&s.probability_of_success) {
                return bad(place("probability_of_success"), format!("{} is not in [0, 1]", s.probability_of_success));
            }
            if !(s.expected_cost.is_finite() && s.expected_cost >= 0.0) {
                return bad(place("expected_cost"), format!("{} is not a cost (finite, >= 0)", s.expected_cost));
            }
            if s.feasible != (s.probability_of_success >= p_succ) {
                return bad(
                    place("feasible"),
                    format!("{} contradicts P = {} and p_succ = {p_succ}", s.feasible, s.probability_of_success),
                );
            }
            if let Some((agent, task, _)) =
                s.max_attempts.iter().flat_map(|(a, t)| t.iter().map(move |(t, n)| (a, t, *n))).find(|x| x.2 == 0)
            {
                return bad(
                    place(&format!("max_attempts.{agent}.{task}")),
                    "0 is not a bound of attempts (>= 1)".into(),
                );
            }
        }
        match report.deployed {
            Some(d) if d >= report.solutions.len() => bad(
                "deployed".into(),
                format!("{d} is not the index of one of the {} solutions", report.solutions.len()),
            ),
            Some(d) if !report.solutions[d].feasible => bad("deployed".into(), format!("solution {d} is not feasible")),
            _ => Ok(report),
        }
    }
}
