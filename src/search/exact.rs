//! The exact Pareto front of a fixed plan, and the exhaustive enumeration that checks it on small ones.
//!
//! Per agent, a backward pass over its steps keeps the non-dominated (P, E) values of the suffix from
//! each step. A move maps (P, E) to (P, d + E); a task with bound n to (q P, c + q E), q in [0, 1]. Both
//! are monotone in P and E, and so is their floating-point rounding, so a dominated suffix stays weakly
//! dominated whatever precedes it and can be dropped; the same holds across agents, where P multiplies
//! and E adds. The arithmetic is agent_measure's and the Evaluator's, in their order, so every value is
//! bit-identical to what the Evaluator computes from the native checker.
//!
//! Rounding can make a strictly dominated value tie its dominator later, and the exhaustive front keeps
//! every vector of a tie. So that `merged` counts those vectors too, a dominated value is dropped only
//! when it is too far from its dominator, in P or in E, for the rounding still to come to close the gap.

use super::{Evaluator, Solution, front};
use crate::checker::native::task_measure;
use crate::error::{Error, Result};
use crate::model::{AgentModel, Attempts, RetryModel, StepKind};

/// The exact front, by decreasing P and increasing E (the order `sort_solutions` gives it for any p_succ).
#[derive(Debug, Clone, PartialEq)]
pub struct ExactFront {
    /// One attempt vector per front point.
    pub solutions: Vec<Solution>,
    /// How many attempt vectors reach each point exactly (saturating). Exact while every task can
    /// succeed (the spec's min_assignment_probability > 0) and no P underflows; a task that cannot
    /// succeed ties values that differed in P, and those ties are not all counted.
    pub merged: Vec<u64>,
}

/// A (P, E) value, a witness (an attempt vector, or indices that build one) and how many vectors reach it.
struct Entry<T> {
    p: f64,
    e: f64,
    count: u64,
    witness: T,
}

/// How far (relative in P, absolute in E) a dominated value may be from its dominator and still tie it
/// after `multiplications` more rounded products on P and `operations` more rounded steps on E that
/// scale E gaps by `scale` at least. A rounding moves a value by at most u = 2^-53 of itself (no
/// underflow) and no E exceeds `e_max`; the bounds below are twice the worst case.
fn slack(multiplications: usize, operations: usize, scale: f64, e_max: f64) -> (f64, f64) {
    const U: f64 = f64::EPSILON / 2.0;
    if scale == 0.0 {
        // A task that cannot succeed closes every gap; see ExactFront::merged.
        return (0.0, 0.0);
    }
    (4.0 * U * multiplications as f64, 8.0 * U * operations as f64 * e_max / scale)
}

/// Above this many candidates, a product prunes before collecting more.
const PRUNE_AT: usize = 1 << 20;

/// The entries no other dominates by more than `slack`, exact ties merged into the first (counts added).
fn prune<T>(entries: Vec<Entry<T>>, slack: (f64, f64)) -> Vec<Entry<T>> {
    let mut merged: Vec<Entry<T>> = Vec::new();
    for x in front::pareto_sweep(entries, |x| (x.p, x.e), slack) {
        match merged.last_mut() {
            Some(last) if last.p == x.p && last.e == x.e => last.count = last.count.saturating_add(x.count),
            _ => merged.push(x),
        }
    }
    merged
}

/// Every (left, right) combination, joined to (P, E, count) and pruned, witnessed by its two indices.
/// Pruning as it collects keeps the product of two large fronts out of memory; it drops only entries
/// that one final pruning would drop too, and keeps the first witness of each tie.
fn product<A, B>(
    left: &[Entry<A>],
    right: &[B],
    slack: (f64, f64),
    join: impl Fn(&Entry<A>, &B) -> (f64, f64, u64),
) -> Vec<Entry<(usize, usize)>> {
    let mut out = Vec::new();
    let mut prune_at = PRUNE_AT;
    for (i, l) in left.iter().enumerate() {
        out.extend(right.iter().enumerate().map(|(j, r)| {
            let (p, e, count) = join(l, r);
            Entry { p, e, count, witness: (i, j) }
        }));
        if out.len() > prune_at {
            out = prune(out, slack);
            // At least as many new candidates as survivors before the next pruning: linearithmic overall.
            prune_at = prune_at.max(2 * out.len());
        }
    }
    prune(out, slack)
}

/// The front of one agent's chain, witnesses indexed like `agent.genes`. `later` counts the mission
/// products still to come once the agent is done (its own and the later agents').
fn agent_front(model: &RetryModel, agent: &AgentModel, later: usize, e_max: f64) -> Vec<Entry<Attempts>> {
    let first = agent.genes.start;
    let measures = |probability: f64, cost: f64, gene: usize| -> Vec<(u32, (f64, f64))> {
        (1..=model.genes[gene].max_attempts).map(|n| (n, task_measure(probability, cost, n))).collect()
    };
    // Before step s: how many tasks, and the least product of their q.
    let (mut tasks_before, mut scale_before) = (vec![0], vec![1.0]);
    for step in &agent.steps {
        let (tasks, scale) = match &step.kind {
            StepKind::Move { .. } => (0, 1.0),
            StepKind::Task { probability, cost, gene, .. } => {
                (1, measures(*probability, *cost, *gene).iter().map(|(_, (q, _))| *q).fold(1.0, f64::min))
            }
        };
        tasks_before.push(tasks_before.last().unwrap() + tasks);
        scale_before.push(scale_before.last().unwrap() * scale);
    }
    let mut suffix = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: vec![0; agent.genes.len()] }];
    for (s, step) in agent.steps.iter().enumerate().rev() {
        let slack = slack(tasks_before[s] + later, s + later, scale_before[s], e_max);
        suffix = match &step.kind {
            StepKind::Move { distance, .. } => {
                prune(suffix.into_iter().map(|x| Entry { e: x.e + distance, ..x }).collect(), slack)
            }
            StepKind::Task { probability, cost, gene, .. } => {
                let bounds = measures(*probability, *cost, *gene);
                product(&suffix, &bounds, slack, |x, &(_, (q, c))| (x.p * q, c + q * x.e, x.count))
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
    // No E exceeds all distances plus, per task, the cost of max_attempts attempts and a give-up.
    let e_max: f64 = model
        .agents
        .iter()
        .flat_map(|a| &a.steps)
        .map(|step| match &step.kind {
            StepKind::Move { distance, .. } => *distance,
            StepKind::Task { cost, gene, .. } => cost * (model.genes[*gene].max_attempts as f64 + 1.0),
        })
        .sum();
    let mut mission = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: vec![0; model.genes.len()] }];
    for (k, agent) in model.agents.iter().enumerate() {
        let later = model.agents.len() - k;
        let own = agent_front(model, agent, later, e_max);
        let slack = slack(later - 1, later - 1, 1.0, e_max);
        mission = product(&mission, &own, slack, |m, a| (m.p * a.p, m.e + a.e, m.count.saturating_mul(a.count)))
            .into_iter()
            .map(|x| {
                let (i, j) = x.witness;
                let mut witness = mission[i].witness.clone();
                witness[agent.genes.clone()].copy_from_slice(&own[j].witness);
                Entry { p: x.p, e: x.e, count: x.count, witness }
            })
            .collect();
    }
    // The last pruning had no slack, so every entry left is a front point.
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
