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
//!
//! The work is bounded: each task's bounds stop where its success rounds to 1 (larger bounds tie, see
//! `useful_bounds`, and are counted, not enumerated), and a [`FrontBudget`] in points and seconds gives
//! up with [`Exceeded`] instead of running away, checked between at most a few thousand candidates or
//! one pruning. An agent's front entry's witness is its last choice in [`Choices`], linked to the
//! choices of the entry it extends, so memory follows the fronts kept and the choices they still share,
//! not fronts times tasks; attempt vectors are built only for the final front.

use super::{Evaluator, Solution, front};
use crate::checker::native::agent_measure;
use crate::clock::{SharedClock, Timer};
use crate::closed_form::{task_measure, useful_bounds};
use crate::error::{Error, Result};
use crate::model::{AgentModel, Attempts, RetryModel, StepKind};
use std::time::Duration;

/// How large a front, and how long, the exact front may take before it is given up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontBudget {
    /// Points any front (per agent step, or of the agents so far) may keep.
    pub points: usize,
    pub time: Duration,
}

/// The yardstick of run.json's quality: small, so that a large mission's run is not held up by it.
pub const REFERENCE_BUDGET: FrontBudget = FrontBudget { points: 1_000_000, time: Duration::from_secs(5) };

/// `--search exact`, which the user asked for: the same points, more time.
pub const SEARCH_BUDGET: FrontBudget = FrontBudget { points: 1_000_000, time: Duration::from_secs(300) };

/// Why the exact front was given up.
#[derive(Debug, Clone, PartialEq)]
pub struct Exceeded {
    pub budget: FrontBudget,
    /// The points of the front that ran over, or kept when the time ran out.
    pub points: usize,
    pub seconds: f64,
}

impl std::fmt::Display for Exceeded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.points > self.budget.points {
            write!(
                f,
                "points budget {} exceeded ({} points) after {:.3} s",
                self.budget.points, self.points, self.seconds
            )
        } else {
            write!(
                f,
                "time budget {} s exceeded ({} points) after {:.3} s",
                self.budget.time.as_secs_f64(),
                self.points,
                self.seconds
            )
        }
    }
}

/// A budget being spent.
struct Meter {
    budget: FrontBudget,
    timer: Timer,
}

impl Meter {
    /// Whether a front of `points` may go on.
    fn check(&self, points: usize) -> std::result::Result<(), Exceeded> {
        let elapsed = self.timer.elapsed();
        if points > self.budget.points || elapsed > self.budget.time {
            return Err(Exceeded { budget: self.budget, points, seconds: elapsed.as_secs_f64() });
        }
        Ok(())
    }
}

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

/// One task's bound n, and where the choices of the later steps go on.
#[derive(Clone, Copy)]
struct Choice {
    gene: u32,
    n: u32,
    rest: usize,
}

/// No more choices.
const END: usize = usize::MAX;

/// The choices of an agent's front entries, each after the ones it is linked to. Those no entry reaches
/// any more are dropped now and then, so that their number follows the entries', and all go at once.
#[derive(Default)]
struct Choices {
    choices: Vec<Choice>,
    /// How many were left by the last compaction.
    live: usize,
}

impl Choices {
    fn push(&mut self, gene: usize, n: u32, rest: usize) -> usize {
        self.choices.push(Choice { gene: gene as u32, n, rest });
        self.choices.len() - 1
    }

    /// (gene, n) from `first` on.
    fn walk(&self, first: usize) -> impl Iterator<Item = (usize, u32)> + '_ {
        std::iter::successors(Some(first).filter(|&i| i != END), |&i| Some(self.choices[i].rest).filter(|&r| r != END))
            .map(|i| (self.choices[i].gene as usize, self.choices[i].n))
    }

    /// Once there are more than twice (and 2^16 more than) the last compaction left: keeps only the
    /// choices that `entries` reach, renumbered in order (a choice's rest stays before it).
    fn compact(&mut self, entries: &mut [Entry<usize>]) {
        if self.choices.len() <= 2 * self.live + (1 << 16) {
            return;
        }
        let mut reached = vec![false; self.choices.len()];
        for x in entries.iter() {
            let mut i = x.witness;
            while i != END && !reached[i] {
                reached[i] = true;
                i = self.choices[i].rest;
            }
        }
        let mut index = vec![END; self.choices.len()];
        let mut kept = Vec::with_capacity(reached.iter().filter(|&&r| r).count());
        for (i, c) in self.choices.iter().enumerate().filter(|&(i, _)| reached[i]) {
            index[i] = kept.len();
            kept.push(Choice { rest: if c.rest == END { END } else { index[c.rest] }, ..*c });
        }
        for x in entries.iter_mut().filter(|x| x.witness != END) {
            x.witness = index[x.witness];
        }
        self.live = kept.len();
        self.choices = kept;
    }
}

/// A (P, E) value, a witness (choices, or indices that build them) and how many vectors reach it.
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

/// Candidates a product collects between two looks at the clock.
const CHECK_EVERY: usize = 1 << 12;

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
/// Pruning as it collects keeps the product of two large fronts out of memory (a few times the
/// budget's points at most); it drops only entries that one final pruning would drop too, and keeps
/// the first witness of each tie.
fn product<A, B>(
    left: &[Entry<A>],
    right: &[B],
    slack: (f64, f64),
    meter: &Meter,
    join: impl Fn(&Entry<A>, &B) -> (f64, f64, u64),
) -> std::result::Result<Vec<Entry<(usize, usize)>>, Exceeded> {
    let mut out = Vec::new();
    let mut prune_at = PRUNE_AT;
    for (i, l) in left.iter().enumerate() {
        for (chunk, rights) in right.chunks(CHECK_EVERY).enumerate() {
            out.extend(rights.iter().enumerate().map(|(j, r)| {
                let (p, e, count) = join(l, r);
                Entry { p, e, count, witness: (i, chunk * CHECK_EVERY + j) }
            }));
            meter.check(0)?;
        }
        if out.len() > prune_at {
            out = prune(out, slack);
            meter.check(out.len())?;
            // At least as many new candidates as survivors before the next pruning: linearithmic overall.
            prune_at = prune_at.max(2 * out.len());
        }
    }
    let out = prune(out, slack);
    meter.check(out.len())?;
    Ok(out)
}

/// A task's useful bounds n with their (q, c) and how many bounds each stands for (see `useful_bounds`).
fn bound_measures(model: &RetryModel, task: &StepKind, meter: &Meter) -> std::result::Result<Vec<Bound>, Exceeded> {
    let StepKind::Task { probability, cost, gene, .. } = task else { return Ok(Vec::new()) };
    let (useful, ties) = useful_bounds(*probability, model.genes[*gene].max_attempts);
    meter.check(useful as usize)?;
    Ok((1..=useful)
        .map(|n| Bound {
            n,
            measure: task_measure(*probability, *cost, n),
            count: if n == useful { ties as u64 } else { 1 },
        })
        .collect())
}

struct Bound {
    n: u32,
    measure: (f64, f64),
    count: u64,
}

/// The front of one agent's chain. `later` counts the mission products still to come once the agent
/// is done (its own and the later agents'). With a thinning, `others` is the largest P the rest of
/// the mission can multiply this agent's by.
fn agent_front(
    agent: &AgentModel,
    bounds: &[Vec<Bound>],
    later: usize,
    e_max: f64,
    meter: &Meter,
    thinning: Option<(&Thinning, f64)>,
) -> std::result::Result<(Vec<Entry<usize>>, Choices), Exceeded> {
    // Before step s: how many tasks, and the least product of their q.
    let (mut tasks_before, mut scale_before) = (vec![0], vec![1.0]);
    for (step, bounds) in agent.steps.iter().zip(bounds) {
        let tasks = usize::from(matches!(step.kind, StepKind::Task { .. }));
        let scale = bounds.iter().map(|b| b.measure.0).fold(1.0, f64::min);
        tasks_before.push(tasks_before.last().unwrap() + tasks);
        scale_before.push(scale_before.last().unwrap() * scale);
    }
    // Before step s: the largest product of their q.
    let mut most_before = vec![1.0];
    for bounds in bounds {
        let most = bounds.iter().map(|b| b.measure.0).fold(if bounds.is_empty() { 1.0 } else { 0.0 }, f64::max);
        most_before.push(most_before.last().unwrap() * most);
    }
    let mut choices = Choices::default();
    let mut suffix = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: END }];
    for (s, step) in agent.steps.iter().enumerate().rev() {
        let slack = match thinning {
            Some(_) => (0.0, 0.0),
            None => slack(tasks_before[s] + later, s + later, scale_before[s], e_max),
        };
        suffix = match &step.kind {
            StepKind::Move { distance, .. } => {
                let moved = prune(suffix.into_iter().map(|x| Entry { e: x.e + distance, ..x }).collect(), slack);
                meter.check(moved.len())?;
                moved
            }
            StepKind::Task { gene, .. } => {
                let bounds = &bounds[s];
                let join = |x: &Entry<usize>, b: &Bound| {
                    let (q, c) = b.measure;
                    (x.p * q, c + q * x.e, x.count.saturating_mul(b.count))
                };
                let mut next: Vec<Entry<usize>> = product(&suffix, bounds, slack, meter, join)?
                    .into_iter()
                    .map(|x| {
                        let (i, j) = x.witness;
                        let witness = choices.push(*gene, bounds[j].n, suffix[i].witness);
                        Entry { p: x.p, e: x.e, count: x.count, witness }
                    })
                    .collect();
                if let Some((thinning, others)) = thinning
                    && next.len() > THIN_AT
                {
                    next = thin(next, thinning.per_task, others * most_before[s], thinning.floor);
                }
                choices.compact(&mut next);
                next
            }
        };
    }
    Ok((suffix, choices))
}

/// A task's front is thinned only past this many points: small ones cost nothing to keep exact.
const THIN_AT: usize = 1024;

/// How an epsilon front thins: the factor each thinning may lose, at a task's step and at an agent's
/// merge, and the least P that can still grow into p_succ's reach.
#[derive(Debug, Clone, Copy)]
struct Thinning {
    per_task: f64,
    per_agent: f64,
    floor: f64,
}

/// A few entries of a front (by decreasing P) that stand for all: every entry dropped has a kept one
/// with at least (1 - delta) times its P and at most (1 + delta) times its E. Each kept entry is the
/// cheapest of those within (1 - delta) of the first P it covers, and covers the next ones whose E it
/// is within (1 + delta) of. Entries whose P, times the most the rest can multiply it by (`rest`),
/// falls below `floor` go too: they cannot come near p_succ.
fn thin<T>(entries: Vec<Entry<T>>, delta: f64, rest: f64, floor: f64) -> Vec<Entry<T>> {
    let mut slots: Vec<Option<Entry<T>>> = entries.into_iter().filter(|x| x.p * rest >= floor).map(Some).collect();
    let value = |x: &Option<Entry<T>>| x.as_ref().map_or((0.0, 0.0), |x| (x.p, x.e));
    let mut kept = Vec::new();
    let mut i = 0;
    while i < slots.len() {
        let limit = value(&slots[i]).0 * (1.0 - delta);
        let (mut cheapest, mut k) = (i, i);
        while k + 1 < slots.len() && value(&slots[k + 1]).0 >= limit {
            k += 1;
            if value(&slots[k]).1 < value(&slots[cheapest]).1 {
                cheapest = k;
            }
        }
        let e = value(&slots[cheapest]).1;
        kept.push(slots[cheapest].take().expect("an entry"));
        i = k + 1;
        while i < slots.len() && e <= value(&slots[i]).1 * (1.0 + delta) {
            i += 1;
        }
    }
    kept
}

/// No E of an agent's chain exceeds its distances plus, per task, its costliest useful bound.
fn most_cost(agent: &AgentModel, bounds: &[Vec<Bound>]) -> f64 {
    agent
        .steps
        .iter()
        .zip(bounds)
        .map(|(step, bounds)| match &step.kind {
            StepKind::Move { distance, .. } => *distance,
            StepKind::Task { .. } => bounds.iter().map(|b| b.measure.1).fold(0.0, f64::max),
        })
        .sum()
}

/// The exact front of agent `k`'s chain alone (its own P and E), unless it exceeds `budget`: each
/// point's `attempts` are the bounds of the agent's genes, in order. With the per-agent composition
/// the mission's P is the product of these, so an agent that keeps its share of p_succ can choose
/// from here without the others.
pub fn agent_pareto_front(
    model: &RetryModel,
    k: usize,
    budget: FrontBudget,
    clock: &SharedClock,
) -> std::result::Result<Vec<Solution>, Exceeded> {
    let meter = Meter { budget, timer: Timer::start(clock) };
    let agent = &model.agents[k];
    let bounds: Vec<Vec<Bound>> = agent
        .steps
        .iter()
        .map(|step| bound_measures(model, &step.kind, &meter))
        .collect::<std::result::Result<_, _>>()?;
    let (own, choices) = agent_front(agent, &bounds, 0, most_cost(agent, &bounds), &meter, None)?;
    // Exact ties are merged; what the slack kept beside its dominators goes here.
    Ok(prune(own, (0.0, 0.0))
        .into_iter()
        .map(|x| {
            let mut attempts = vec![0; agent.genes.len()];
            for (gene, n) in choices.walk(x.witness) {
                attempts[gene - agent.genes.start] = n;
            }
            Solution { attempts, probability_of_success: x.p, expected_cost: x.e }
        })
        .collect())
}

/// The exact Pareto front of the model's attempt vectors under the per-agent composition, unless it
/// exceeds `budget`.
pub fn pareto_front(
    model: &RetryModel,
    budget: FrontBudget,
    clock: &SharedClock,
) -> std::result::Result<ExactFront, Exceeded> {
    let (entries, solutions) = fronts(model, budget, None, clock)?;
    Ok(ExactFront { merged: entries.iter().map(|x| x.count).collect(), solutions })
}

/// A front within `epsilon` of the exact one where P reaches p_succ: every point of the exact front
/// with P >= p_succ has a point here with P at least (1 - ln(1 + epsilon)) times its P (so less than
/// epsilon lower) and E at most (1 + epsilon) times its E. Each point is an attempt vector with its exact
/// values. The factors lost at each thinning multiply to no more than that over the whole mission.
pub fn epsilon_front(
    model: &RetryModel,
    budget: FrontBudget,
    epsilon: f64,
    p_succ: f64,
    clock: &SharedClock,
) -> std::result::Result<EpsilonFront, Exceeded> {
    // Thinnings at each task's step and at each agent's merge share ln(1 + epsilon) half and half:
    // P loses at most the product of their factors, E gains at most their product along one agent.
    let share = (1.0 + epsilon).ln() / 2.0;
    let thinning = Thinning {
        per_task: share / model.genes.len().max(1) as f64,
        per_agent: share / model.agents.len().max(1) as f64,
        floor: p_succ * (1.0 - 2.0 * share),
    };
    let (_, solutions) = fronts(model, budget, Some(&thinning), clock)?;
    Ok(EpsilonFront { solutions, epsilon })
}

/// A front certified within epsilon of the exact one (see [`epsilon_front`]), by decreasing P.
#[derive(Debug, Clone, PartialEq)]
pub struct EpsilonFront {
    pub solutions: Vec<Solution>,
    pub epsilon: f64,
}

/// The mission's front entries (each agent's first choice the witness) and their attempt vectors.
type MissionFront = (Vec<Entry<Vec<usize>>>, Vec<Solution>);

/// The mission's front, exact or thinned.
fn fronts(
    model: &RetryModel,
    budget: FrontBudget,
    thinning: Option<&Thinning>,
    clock: &SharedClock,
) -> std::result::Result<MissionFront, Exceeded> {
    let meter = Meter { budget, timer: Timer::start(clock) };
    // Per agent, per step: the useful bounds of a task (none for a move).
    let bounds: Vec<Vec<Vec<Bound>>> = model
        .agents
        .iter()
        .map(|a| a.steps.iter().map(|step| bound_measures(model, &step.kind, &meter)).collect())
        .collect::<std::result::Result<_, _>>()?;
    let e_max: f64 = model.agents.iter().zip(&bounds).map(|(a, b)| most_cost(a, b)).sum();
    // Each agent's largest P, for the thinning's floor.
    let largest: Vec<f64> =
        model.agents.iter().map(|a| agent_measure(a, &model.max_attempts()[a.genes.clone()]).0).collect();
    // Per mission entry, each agent's first choice in its own `Choices`.
    let mut mission: Vec<Entry<Vec<usize>>> = vec![Entry { p: 1.0, e: 0.0, count: 1, witness: Vec::new() }];
    let mut agents_choices = Vec::with_capacity(model.agents.len());
    for (k, (agent, bounds)) in model.agents.iter().zip(&bounds).enumerate() {
        let later = model.agents.len() - k;
        let others: f64 = largest.iter().enumerate().filter(|&(j, _)| j != k).map(|(_, p)| p).product();
        let (own, choices) = agent_front(agent, bounds, later, e_max, &meter, thinning.map(|t| (t, others)))?;
        agents_choices.push(choices);
        let slack = if thinning.is_some() { (0.0, 0.0) } else { slack(later - 1, later - 1, 1.0, e_max) };
        let join = |m: &Entry<Vec<usize>>, a: &Entry<usize>| (m.p * a.p, m.e + a.e, m.count.saturating_mul(a.count));
        let merged = product(&mission, &own, slack, &meter, join)?;
        let merged = match thinning {
            Some(t) => thin(merged, t.per_agent, largest[k + 1..].iter().product(), t.floor),
            None => merged,
        };
        mission = merged
            .into_iter()
            .map(|x| {
                let (i, j) = x.witness;
                let mut witness = Vec::with_capacity(k + 1);
                witness.extend_from_slice(&mission[i].witness);
                witness.push(own[j].witness);
                Entry { p: x.p, e: x.e, count: x.count, witness }
            })
            .collect();
    }
    // The last pruning had no slack, so every entry left is a front point.
    let mut solutions = Vec::with_capacity(mission.len());
    for x in &mission {
        let mut attempts = vec![0; model.genes.len()];
        for (gene, n) in x.witness.iter().zip(&agents_choices).flat_map(|(&first, c)| c.walk(first)) {
            attempts[gene] = n;
        }
        solutions.push(Solution { attempts, probability_of_success: x.p, expected_cost: x.e });
        meter.check(0)?;
    }
    Ok((mission, solutions))
}

impl ExactFront {
    /// The reported front (`front::distinct`): each point's count takes in those of the points it
    /// stands for.
    pub fn distinct(self) -> ExactFront {
        let points: Vec<(Solution, u64)> = self.solutions.into_iter().zip(self.merged).collect();
        let kept = front::distinct(
            points,
            |(s, _)| s.value(),
            |keeper, (_, gone)| {
                keeper.1 = keeper.1.saturating_add(gone);
            },
        );
        let (solutions, merged) = kept.into_iter().unzip();
        ExactFront { solutions, merged }
    }
}

/// The most vectors within a worst-case deadline that `--search exact` enumerates where the deadline
/// cuts the exact front.
pub const DEADLINE_VECTORS: usize = 1_000_000;

/// Vectors per evaluator call: large enough for a checker to parallelise, small enough to report often.
const BATCH: usize = 4096;

/// Every attempt vector, evaluated, in lexicographic order; refused above `limit` vectors.
pub fn exhaustive(evaluator: &mut Evaluator, limit: u128) -> Result<Vec<Solution>> {
    let maxes: Vec<u32> = evaluator.model().genes.iter().map(|g| g.max_attempts).collect();
    let size = evaluator.model().space_size();
    if size > limit {
        return Err(Error::setting(
            crate::error::Setting::Search,
            Some("exhaustive"),
            format!("{size} attempt vectors exceed the limit of {limit}"),
        )
        .instead("exact or nsga2"));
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

/// Every attempt vector that meets the model's worst-case deadline, evaluated; refused past `limit`
/// of them. The vectors that meet it are closed downwards, so the enumeration raises one bound at a
/// time and stops raising it at the first value too late (the rest, at one, only get later).
pub fn within_deadline(evaluator: &mut Evaluator, limit: usize) -> Result<Vec<Solution>> {
    let model = evaluator.model();
    let w = model.worst_case.as_ref().expect("a worst-case deadline");
    let maxes: Vec<u32> = model.genes.iter().map(|g| g.max_attempts).collect();
    let mut found = Vec::new();
    let mut v = vec![1; maxes.len()];
    // Depth-first over the genes: each gene's values from 1 while the vector (later genes at one)
    // meets the deadline.
    fn go(
        i: usize,
        v: &mut Vec<u32>,
        maxes: &[u32],
        w: &crate::model::WorstCase,
        found: &mut Vec<Vec<u32>>,
        limit: usize,
    ) -> bool {
        if i == maxes.len() {
            found.push(v.clone());
            return found.len() <= limit;
        }
        for n in 1..=maxes[i] {
            v[i] = n;
            if n > 1 && !w.meets(v) {
                break;
            }
            if !go(i + 1, v, maxes, w, found, limit) {
                return false;
            }
        }
        v[i] = 1;
        true
    }
    if !w.meets(&v) {
        return Err(Error::NoFeasible(w.too_late()));
    }
    if !go(0, &mut v, &maxes, w, &mut found, limit) {
        return Err(Error::setting(
            crate::error::Setting::Search,
            Some("exact"),
            format!(
                "more than {limit} attempt vectors meet the worst-case deadline, too many to enumerate for the \
                 front of those that do"
            ),
        )
        .instead("nsga2"));
    }
    let mut solutions = Vec::with_capacity(found.len());
    for batch in found.chunks(BATCH) {
        solutions.extend(evaluator.evaluate(batch)?);
    }
    Ok(solutions)
}
