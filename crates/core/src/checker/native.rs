//! The built-in exact checker: one backward pass over an agent's actions, by the closed forms of
//! its tasks (`closed_form`).
//!
//! From action i of an agent, let (P_i, E_i) be the probability of reaching Final and the expected cost
//! to Final or Fail. A move of distance d gives (P_{i+1}, d + E_{i+1}). A task with success p, cost c
//! and at most n attempts succeeds with q = 1 - (1-p)^n; it makes 1 + (1-p) + ... + (1-p)^(n-1)
//! attempts on average and, with probability (1-p)^n, one more costed give-up step, so
//! (P_i, E_i) = (q P_{i+1}, c (sum_{k<n} (1-p)^k + (1-p)^n) + q E_{i+1}), each in closed form, so an
//! evaluation costs O(steps) whatever the bounds. The mission composes agents exactly: P is the
//! product and E the sum (the agents share nothing).

use super::{Checker, Measure, Query, Scope};
use crate::closed_form::task_measure;
use crate::error::Result;
use crate::model::prism::Stopped;
use crate::model::{AgentModel, RetryModel, StepKind};

/// P at the largest bounds: the most any bounds reach.
pub fn largest_probability(model: &RetryModel) -> f64 {
    let max = model.max_attempts();
    model.agents.iter().map(|a| agent_measure(a, &max[a.genes.clone()]).0).product()
}

/// P and E of one agent's chain for its own bounds (indexed like `agent.genes`).
pub fn agent_measure(agent: &AgentModel, bounds: &[u32]) -> (f64, f64) {
    let first = agent.genes.start;
    let (mut p, mut e) = (1.0, 0.0);
    for step in agent.steps.iter().rev() {
        match &step.kind {
            StepKind::Move { distance, .. } => e += distance,
            StepKind::Task { probability, cost, gene, .. } => {
                let (q, c) = task_measure(*probability, *cost, bounds[gene - first]);
                p *= q;
                e = c + q * e;
            }
        }
    }
    (p, e)
}

/// The size of one agent's DTMC as Storm builds it from model.pm: the action counter, one
/// failed-attempts counter per task (kept after the task ends), Final and Fail absorbing with a self-loop.
/// Counts saturate at u64::MAX (huge bounds).
pub fn agent_size(agent: &AgentModel, bounds: &[u32]) -> AgentSize {
    let first = agent.genes.start;
    // `live` counts the distinct counter valuations with which the agent reaches the current action.
    let (mut live, mut states, mut transitions, mut fails) = (1u64, 0u64, 0u64, 0u64);
    for step in &agent.steps {
        match &step.kind {
            // A move, or a certain task (it never fails): one state, one transition.
            StepKind::Move { .. } => {
                states = states.saturating_add(live);
                transitions = transitions.saturating_add(live);
            }
            StepKind::Task { probability, .. } if *probability >= 1.0 => {
                states = states.saturating_add(live);
                transitions = transitions.saturating_add(live);
            }
            StepKind::Task { gene, .. } => {
                let n = bounds[gene - first] as u64;
                // x = 0..n-1 attempt with two branches; x = n gives up.
                states = states.saturating_add(live.saturating_mul(n + 1));
                transitions = transitions.saturating_add(live.saturating_mul(2 * n + 1));
                fails = fails.saturating_add(live);
                live = live.saturating_mul(n);
            }
        }
    }
    let absorbing = live.saturating_add(fails);
    AgentSize {
        states: states.saturating_add(absorbing),
        transitions: transitions.saturating_add(absorbing),
        absorbing,
    }
}

/// The interleaving product's size without building it: states multiply; a product state has the
/// moves of each live agent plus one merged self-loop when some agent has stopped.
/// Saturating at u128::MAX.
pub fn product_size(sizes: &[AgentSize]) -> (u128, u128) {
    product_size_with(sizes, Stopped::SelfLoop)
}

/// [`product_size`] of the model rendered with `stopped`: with [`Stopped::Deadlock`] only the states
/// where every agent has stopped have a self-loop.
pub fn product_size_with(sizes: &[AgentSize], stopped: Stopped) -> (u128, u128) {
    let product = |xs: &mut dyn Iterator<Item = u64>| xs.fold(1u128, |a, x| a.saturating_mul(x as u128));
    let states = product(&mut sizes.iter().map(|s| s.states));
    let moves = sizes.iter().enumerate().fold(0u128, |sum, (i, s)| {
        let others = product(&mut sizes.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, o)| o.states));
        sum.saturating_add(((s.transitions - s.absorbing) as u128).saturating_mul(others))
    });
    let loops = match stopped {
        Stopped::SelfLoop => states - product(&mut sizes.iter().map(|s| s.states - s.absorbing)),
        Stopped::Deadlock => product(&mut sizes.iter().map(|s| s.absorbing)),
    };
    (states, moves.saturating_add(loops))
}

/// The size of one agent's chain, with its absorbing (Final or Fail) states counted apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentSize {
    pub states: u64,
    pub transitions: u64,
    pub absorbing: u64,
}

/// One agent's DTMC built state by state, as Storm builds it from model.pm (for checking the analytic
/// sizes and the backward pass against an independent construction).
#[derive(Debug, Clone, PartialEq)]
pub struct ExplicitChain {
    /// States as (action counter, failed attempts per task of the agent); state 0 is initial.
    pub states: Vec<(usize, Vec<u32>)>,
    /// (from, to, probability, cost) per transition.
    pub transitions: Vec<(usize, usize, f64, f64)>,
    /// The action counter values of Final and Fail.
    pub final_counter: usize,
}

impl ExplicitChain {
    pub fn build(agent: &AgentModel, bounds: &[u32]) -> ExplicitChain {
        let first = agent.genes.start;
        let fin = agent.final_state();
        let tasks = agent.genes.len();
        let mut index = std::collections::HashMap::new();
        let mut chain = ExplicitChain { states: Vec::new(), transitions: Vec::new(), final_counter: fin };
        let mut queue = std::collections::VecDeque::new();
        let start = (0usize, vec![0u32; tasks]);
        index.insert(start.clone(), 0usize);
        chain.states.push(start.clone());
        queue.push_back(start);
        while let Some((c, x)) = queue.pop_front() {
            let from = index[&(c, x.clone())];
            let mut targets: Vec<((usize, Vec<u32>), f64, f64)> = Vec::new();
            if c >= fin {
                targets.push(((c, x.clone()), 1.0, 0.0));
            } else {
                match &agent.steps[c].kind {
                    StepKind::Move { distance, .. } => targets.push(((c + 1, x.clone()), 1.0, *distance)),
                    StepKind::Task { probability, cost, gene, .. } => {
                        let k = gene - first;
                        if x[k] < bounds[k] {
                            targets.push(((c + 1, x.clone()), *probability, *cost));
                            if *probability < 1.0 {
                                let mut failed = x.clone();
                                failed[k] += 1;
                                targets.push(((c, failed), 1.0 - probability, *cost));
                            }
                        } else {
                            targets.push(((fin + 1, x.clone()), 1.0, *cost));
                        }
                    }
                }
            }
            for (state, p, cost) in targets {
                let to = *index.entry(state.clone()).or_insert_with(|| {
                    chain.states.push(state.clone());
                    queue.push_back(state);
                    chain.states.len() - 1
                });
                chain.transitions.push((from, to, p, cost));
            }
        }
        chain
    }
}

/// The built-in checker (stateless; sizes are computed, not built).
#[derive(Debug, Default)]
pub struct NativeChecker;

impl Checker for NativeChecker {
    fn name(&self) -> &'static str {
        "native"
    }

    fn check(&mut self, model: &RetryModel, queries: &[Query]) -> Result<Vec<Measure>> {
        Ok(queries.iter().map(|q| measure(model, q)).collect())
    }

    fn versions(&mut self) -> Result<std::collections::BTreeMap<String, String>> {
        Ok([("native".to_string(), env!("CARGO_PKG_VERSION").to_string())].into())
    }
}

/// The states and transitions of the chain a query checks (one agent's, or the product), from the
/// analytic sizes, without building it.
pub fn query_size(model: &RetryModel, query: &Query) -> (u128, u128) {
    let sizes: Vec<_> = match query.scope {
        Scope::Agent(i) => vec![agent_size(&model.agents[i], &query.attempts)],
        Scope::Mission => model.agents.iter().map(|a| agent_size(a, &query.attempts[a.genes.clone()])).collect(),
    };
    product_size(&sizes)
}

fn measure(model: &RetryModel, query: &Query) -> Measure {
    match query.scope {
        Scope::Agent(i) => {
            let agent = &model.agents[i];
            let (probability, expected_cost) = agent_measure(agent, &query.attempts);
            let size = agent_size(agent, &query.attempts);
            Measure { probability, expected_cost, states: size.states, transitions: size.transitions }
        }
        Scope::Mission => {
            let (mut probability, mut expected_cost) = (1.0, 0.0);
            let mut sizes = Vec::new();
            for agent in &model.agents {
                let bounds = &query.attempts[agent.genes.clone()];
                let (p, e) = agent_measure(agent, bounds);
                probability *= p;
                expected_cost += e;
                sizes.push(agent_size(agent, bounds));
            }
            let (states, transitions) = product_size(&sizes);
            Measure {
                probability,
                expected_cost,
                states: u64::try_from(states).unwrap_or(u64::MAX),
                transitions: u64::try_from(transitions).unwrap_or(u64::MAX),
            }
        }
    }
}

#[cfg(test)]
mod tests;
