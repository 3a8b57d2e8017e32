//! The exact Pareto front of a fixed plan, and the exhaustive enumeration that checks it on small ones.
//!
//! Per agent, a backward pass over its steps keeps the non-dominated (P, E) values of the suffix from
//! each step. A move maps (P, E) to (P, d + E); a task with bound n to (q P, c + q E), q in [0, 1]. Both
//! are monotone in P and E, and so is their floating-point rounding, so a dominated suffix stays weakly
//! dominated whatever precedes it and can be dropped; the same holds across agents, where P multiplies
//! and E adds. The arithmetic is agent_measure's and the Evaluator's, in their order, so every value is
//! bit-identical to what the Evaluator computes from the native checker.

use super::{Evaluator, Solution, front};
use crate::checker::native::task_measure;
use crate::error::{Error, Result};
use crate::model::{AgentModel, Attempts, RetryModel, StepKind};

/// The exact front, by decreasing P and increasing E (the order `sort_solutions` gives it for any p_succ).
#[derive(Debug, Clone, PartialEq)]
pub struct ExactFront {
    /// One attempt vector per front point.
    pub solutions: Vec<Solution>,
    /// How many attempt vectors reach each point exactly (saturating). A vector counts when its values
    /// tie the point's at every stage of the program; one that rounding alone lets tie it late, after
    /// being strictly dominated, is not counted.
    pub merged: Vec<u64>,
}

/// A (P, E) value, a witness (an attempt vector, or indices that build one) and how many vectors reach it.
struct Entry<T> {
    p: f64,
    e: f64,
    count: u64,
    witness: T,
}

/// Above this many candidates, a product prunes before collecting more.
const PRUNE_AT: usize = 1 << 20;

/// The non-dominated entries, exact ties merged into the first one (counts added).
fn prune<T>(entries: Vec<Entry<T>>) -> Vec<Entry<T>> {
    let mut merged: Vec<Entry<T>> = Vec::new();
    for x in front::pareto_sweep(entries, |x| (x.p, x.e)) {
        match merged.last_mut() {
            Some(last) if last.p == x.p && last.e == x.e => last.count = last.count.saturating_add(x.count),
            _ => merged.push(x),
        }
    }
    merged
}

/// Every (left, right) combination, joined to (P, E, count) and pruned, witnessed by its two indices.
/// Pruning as it collects keeps the product of two large fronts out of memory; it drops and merges
/// exactly what one final pruning would, and keeps the same first witness of each tie.
fn product<A, B>(left: &[Entry<A>], right: &[B], join: impl Fn(&Entry<A>, &B) -> (f64, f64, u64)) -> Vec<Entry<(usize, usize)>> {
    let mut out = Vec::new();
    for (i, l) in left.iter().enumerate() {
        out.extend(right.iter().enumerate().map(|(j, r)| {
            let (p, e, count) = join(l, r);
            Entry { p, e, count, witness: (i, j) }
        }));
        if out.len() > PRUNE_AT {
            out = prune(out);
        }
    }
    prune(out)
}

/// The front of one agent's chain, witnesses indexed like `agent.genes`.
fn agent_front(model: &RetryModel, agent: &AgentModel) -> Vec<Entry<Attempts>> {
    let first = agent.genes.start;
    let mut suffix = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: vec![0; agent.genes.len()] }];
    for step in agent.steps.iter().rev() {
        suffix = match &step.kind {
            StepKind::Move { distance, .. } => prune(suffix.into_iter().map(|x| Entry { e: x.e + distance, ..x }).collect()),
            StepKind::Task { probability, cost, gene, .. } => {
                let bounds: Vec<(u32, (f64, f64))> =
                    (1..=model.genes[*gene].max_attempts).map(|n| (n, task_measure(*probability, *cost, n))).collect();
                product(&suffix, &bounds, |x, &(_, (q, c))| (x.p * q, c + q * x.e, x.count))
                    .into_iter()
                    .map(|x| {
                        let (i, j) = x.witness;
                        let mut witness = suffix[i].witness.clone();
                        witness[gene - first] = bounds[j].0;
                        Entry { p: x.p, e: x.e, count: x.count, witness }
                    })
                    .collect()
            }
        };
    }
    suffix
}

/// The exact Pareto front of the model's attempt vectors under the per-agent composition.
pub fn pareto_front(model: &RetryModel) -> ExactFront {
    let mut mission = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: vec![0; model.genes.len()] }];
    for agent in &model.agents {
        let own = agent_front(model, agent);
        mission = product(&mission, &own, |m, a| (m.p * a.p, m.e + a.e, m.count.saturating_mul(a.count)))
            .into_iter()
            .map(|x| {
                let (i, j) = x.witness;
                let mut witness = mission[i].witness.clone();
                witness[agent.genes.clone()].copy_from_slice(&own[j].witness);
                Entry { p: x.p, e: x.e, count: x.count, witness }
            })
            .collect();
    }
    ExactFront {
        merged: mission.iter().map(|x| x.count).collect(),
        solutions: mission
            .into_iter()
            .map(|x| Solution { attempts: x.witness, probability_of_success: x.p, expected_cost: x.e })
            .collect(),
    }
}

/// Vectors per evaluator call: large enough for a checker to parallelise, small enough to report often.
const BATCH: usize = 4096;

/// Every attempt vector, evaluated, in lexicographic order; refused above `limit` vectors.
pub fn exhaustive(evaluator: &mut Evaluator, limit: u128) -> Result<Vec<Solution>> {
    let maxes: Vec<u32> = evaluator.model().genes.iter().map(|g| g.max_attempts).collect();
    let size = evaluator.model().space_size();
    if size > limit {
        return Err(Error::invalid(
            "--search exhaustive",
            format!("{size} attempt vectors exceed the limit of {limit}; use --search exact or nsga2"),
        ));
    }
    let mut solutions = Vec::new();
    let mut next = Some(vec![1; maxes.len()]).filter(|_| size > 0);
    while next.is_some() {
        let mut batch = Vec::with_capacity(BATCH);
        while batch.len() < BATCH
            && let Some(v) = next.take()
        {
            next = successor(&v, &maxes);
            batch.push(v);
        }
        solutions.extend(evaluator.evaluate(&batch)?);
    }
    Ok(solutions)
}

/// The vector after `v` in lexicographic order (the last gene turns fastest); None after the last.
fn successor(v: &[u32], maxes: &[u32]) -> Option<Attempts> {
    let mut next = v.to_vec();
    for i in (0..next.len()).rev() {
        if next[i] < maxes[i] {
            next[i] += 1;
            return Some(next);
        }
        next[i] = 1;
    }
    None
}
