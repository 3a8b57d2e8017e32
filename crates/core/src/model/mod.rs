//! S3: the retry model of a plan, a parametric DTMC with one module per agent.
//!
//! Semantics (docs/ARCHITECTURE.md, "Model semantics"): a gene bounds the number of *attempts* of one task by one agent,
//! 1 <= n <= number_of_retries. Each attempt costs CostT(a,t) and succeeds with PSuccess(a,t); after n
//! failures one more give-up step, also costing CostT(a,t), moves the agent to Fail, where it stops. A
//! move costs its path's distance and always succeeds. Agents share nothing, so the joint DTMC is the
//! interleaving product of the per-agent chains.

pub mod mdp;
pub mod prism;

use crate::error::{Error, Result};
use crate::mission::Mission;
use crate::mission::symbols::Symbols;
use crate::plan::{Plan, Step};
use serde::{Deserialize, Serialize};
use std::ops::Range;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RetryModel {
    pub mission: String,
    pub agents: Vec<AgentModel>,
    pub genes: Vec<Gene>,
    /// The names of the mission's ids in the rendered model.
    #[serde(default)]
    pub symbols: Symbols,
    /// The mission's worst-case deadline on this plan, where it has one: S4 keeps only bounds that
    /// meet it (the checkers need nothing of it).
    #[serde(skip)]
    pub worst_case: Option<WorstCase>,
}

/// The plan's schedule when every task takes every attempt its bound allows, against the mission's
/// worst-case deadline. The makespan never falls when a bound rises, so the bounds that meet the
/// deadline are closed downwards, and all ones (the nominal makespan) meet it if any do.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstCase {
    mission: Mission,
    plan: Plan,
    /// The gene of each plan action's task (None for a move).
    genes: Vec<Option<usize>>,
    pub deadline: f64,
}

impl WorstCase {
    pub fn makespan(&self, attempts: &[u32]) -> f64 {
        let per_action: Vec<u32> = self.genes.iter().map(|g| g.map_or(1, |g| attempts[g])).collect();
        crate::plan::schedule::Schedule::new(&self.mission, &self.plan, &per_action).makespan
    }

    /// Why no bounds meet the deadline (one attempt each is too late).
    pub fn too_late(&self) -> String {
        let ones = vec![1; self.genes.iter().flatten().count()];
        format!(
            "no attempt bounds meet the worst-case deadline {}: the plan's nominal makespan (one attempt each) is {}",
            crate::template::number(self.deadline),
            crate::template::number(self.makespan(&ones))
        )
    }

    pub fn meets(&self, attempts: &[u32]) -> bool {
        self.mission.requirements.meets_worst_case_deadline(self.makespan(attempts))
    }

    /// The bounds lowered until they meet the deadline, a bound of the agent that finishes last first
    /// (its largest), else the largest of any: the search's repair, so that every vector it weighs
    /// meets the deadline. None where even one attempt each is too late.
    pub fn repair(&self, attempts: &[u32]) -> Option<Vec<u32>> {
        let mut v = attempts.to_vec();
        loop {
            let per_action: Vec<u32> = self.genes.iter().map(|g| g.map_or(1, |g| v[g])).collect();
            let schedule = crate::plan::schedule::Schedule::new(&self.mission, &self.plan, &per_action);
            if self.mission.requirements.meets_worst_case_deadline(schedule.makespan) {
                return Some(v);
            }
            let last = schedule.actions.iter().max_by(|a, b| a.end().total_cmp(&b.end())).map(|a| a.agent.as_str());
            let largest = |own: bool| {
                (0..self.plan.actions.len())
                    .filter(|&i| !own || Some(self.plan.actions[i].agent.as_str()) == last)
                    .filter_map(|i| self.genes[i])
                    .filter(|&g| v[g] > 1)
                    .max_by_key(|&g| (v[g], std::cmp::Reverse(g)))
            };
            let lowered = largest(true).or_else(|| largest(false))?;
            v[lowered] -= 1;
        }
    }
}

/// One agent's chain: its plan actions in order, and the slice of the genes that bound its tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentModel {
    pub agent: String,
    pub steps: Vec<ModelStep>,
    pub genes: Range<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelStep {
    /// The transition label, unique in the model (re-used labels would add their rewards together).
    pub label: String,
    /// Index of the action in the plan.
    pub action: usize,
    pub kind: StepKind,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum StepKind {
    Move { from: String, to: String, distance: f64 },
    Task { task: String, probability: f64, cost: f64, gene: usize },
}

/// A decision variable of the search: the attempt bound of one task of one agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gene {
    pub agent: String,
    pub task: String,
    pub max_attempts: u32,
}

/// Attempt bounds, one per gene, in the model's gene order.
pub type Attempts = Vec<u32>;

impl RetryModel {
    /// Builds the retry model of a plan. The plan must already replay against the mission.
    pub fn new(mission: &Mission, plan: &Plan) -> Result<RetryModel> {
        let symbols = Symbols::new(mission);
        let mut agents = Vec::new();
        let mut genes = Vec::new();
        for agent in plan.agents() {
            let first_gene = genes.len();
            let mut steps = Vec::new();
            let a = symbols.agent(agent);
            for action in plan.sequence(agent) {
                let i = steps.len();
                let (label, kind) = match &action.step {
                    Step::Move { from, to } => {
                        let distance = mission.distance(from, to).ok_or_else(|| {
                            Error::invalid(
                                format!("plan.actions[{}]", action.index),
                                format!("no path from {from} to {to}"),
                            )
                        })?;
                        (
                            format!("{a}_{i}_move_{}_{}", symbols.location(from), symbols.location(to)),
                            StepKind::Move { from: from.clone(), to: to.clone(), distance },
                        )
                    }
                    Step::Do { task, .. } => {
                        let c = mission.capability(agent, task).ok_or_else(|| {
                            Error::invalid(
                                format!("plan.actions[{}]", action.index),
                                format!("{agent} cannot do {task}"),
                            )
                        })?;
                        genes.push(Gene { agent: agent.to_string(), task: task.clone(), max_attempts: c.max_attempts });
                        (
                            format!("{a}_{i}_do_{}", symbols.task(task)),
                            StepKind::Task {
                                task: task.clone(),
                                probability: c.probability_of_success,
                                cost: c.cost,
                                gene: genes.len() - 1,
                            },
                        )
                    }
                };
                steps.push(ModelStep { label, action: action.index, kind });
            }
            agents.push(AgentModel { agent: agent.to_string(), steps, genes: first_gene..genes.len() });
        }
        Ok(RetryModel { mission: mission.name.clone(), agents, genes, symbols, worst_case: None })
    }

    /// The model with the mission's worst-case deadline on the plan, where the mission has one.
    pub fn with_worst_case_deadline(mut self, mission: &Mission, plan: &Plan) -> RetryModel {
        self.worst_case = mission.requirements.worst_case_deadline.map(|deadline| {
            let mut genes = vec![None; plan.actions.len()];
            for step in self.agents.iter().flat_map(|a| &a.steps) {
                if let StepKind::Task { gene, .. } = step.kind {
                    genes[step.action] = Some(gene);
                }
            }
            WorstCase { mission: mission.clone(), plan: plan.clone(), genes, deadline }
        });
        self
    }

    /// The EvoChecker name of a gene's bound, `<agent>_maxRetry_<task>` as in the authors' published
    /// Set files, in the model's symbols.
    pub fn gene_name(&self, gene: usize) -> String {
        let g = &self.genes[gene];
        format!("{}_maxRetry_{}", self.symbols.agent(&g.agent), self.symbols.task(&g.task))
    }

    /// Every bound at its largest value (the paper sizes its models this way).
    pub fn max_attempts(&self) -> Attempts {
        self.genes.iter().map(|g| g.max_attempts).collect()
    }

    /// The number of attempt vectors (the search space), saturating at u128::MAX.
    pub fn space_size(&self) -> u128 {
        self.genes.iter().fold(1u128, |n, g| n.saturating_mul(g.max_attempts as u128))
    }

    /// Checks that a vector has one bound per gene, each in 1..=max.
    pub fn check_attempts(&self, attempts: &[u32]) -> Result<()> {
        if attempts.len() != self.genes.len() {
            return Err(Error::invalid(
                "max_attempts",
                format!("{} bounds for {} genes", attempts.len(), self.genes.len()),
            ));
        }
        for (g, &n) in self.genes.iter().zip(attempts) {
            if n < 1 || n > g.max_attempts {
                return Err(Error::invalid(
                    format!("max_attempts.{}.{}", g.agent, g.task),
                    format!("{n} is not in [1, {}]", g.max_attempts),
                ));
            }
        }
        Ok(())
    }
}

impl AgentModel {
    /// The index of the Final value of the agent's action counter; Fail is one more.
    pub fn final_state(&self) -> usize {
        self.steps.len()
    }
}

#[cfg(test)]
mod tests;
