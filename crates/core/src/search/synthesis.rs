//! S4 as one step: the configured search over the plan's attempt bounds, its progress as events, and
//! the exact front that run.json's quality is measured against.

use super::exact::{self, EpsilonFront, ExactFront, Exceeded};
use super::nsga2::{self, Nsga2Config};
use super::{EvaluationStats, Evaluator, ParetoSet, Preference, SearchKind, Solution, compare_solutions};
use crate::checker::{Checker, CheckerKind, Composition};
use crate::clock::{SharedClock, Timer};
use crate::error::{Error, Result, Setting};
use crate::model::RetryModel;
use crate::progress::{Event, Progress};
use std::time::Duration;

/// Greedy vectors beside the largest bounds that seed and complete NSGA-II's search (search/seeds.rs).
const SEEDS: usize = 4;

/// Storm workers where nothing sets them.
pub const DEFAULT_WORKERS: usize = 2;

/// How S3-S4 run.
#[derive(Debug, Clone)]
pub struct SearchConfig {
    pub checker: CheckerKind,
    pub composition: Composition,
    pub search: SearchKind,
    pub nsga2: Nsga2Config,
    pub preference: Preference,
    pub checker_timeout: Duration,
    /// Storm's worker processes (the application sets one per core, at most four).
    pub workers: usize,
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            checker: CheckerKind::Storm,
            composition: Composition::PerAgent,
            search: SearchKind::Nsga2,
            nsga2: Nsga2Config::default(),
            preference: Preference::Cost,
            checker_timeout: Duration::from_secs(120),
            workers: DEFAULT_WORKERS,
        }
    }
}

/// The yardstick of run.json's quality: the plan's exact front (made distinct) where it fits its
/// budget, else an epsilon front (exact within epsilon where P reaches p_succ), or why neither was
/// made, and the time it took.
pub struct Reference {
    pub front: std::result::Result<ReferenceFront, Unavailable>,
    pub seconds: f64,
    /// Why the exact front was given up for the epsilon one, where it was.
    pub exact_exceeded: Option<Exceeded>,
}

/// Why there is no reference front.
#[derive(Debug)]
pub enum Unavailable {
    Exceeded(Exceeded),
    /// The worst-case deadline excludes `past` of the exact front's `points`: the front of the bounds
    /// that meet it may hold points the exact front does not.
    Cut {
        past: usize,
        points: usize,
    },
}

impl std::fmt::Display for Unavailable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unavailable::Exceeded(e) => e.fmt(f),
            Unavailable::Cut { past, points } => write!(
                f,
                "the worst-case deadline excludes {past} of the exact front's {points} points, so the front of \
                 the bounds that meet it is not the exact front's"
            ),
        }
    }
}

pub enum ReferenceFront {
    Exact(ExactFront),
    Epsilon(EpsilonFront),
}

impl ReferenceFront {
    pub fn solutions(&self) -> &[Solution] {
        match self {
            ReferenceFront::Exact(f) => &f.solutions,
            ReferenceFront::Epsilon(f) => &f.solutions,
        }
    }

    /// 0 for the exact front.
    pub fn epsilon(&self) -> f64 {
        match self {
            ReferenceFront::Exact(_) => 0.0,
            ReferenceFront::Epsilon(f) => f.epsilon,
        }
    }
}

/// The reference's budget: the exact front in the first part of it, the epsilon front in the rest.
pub const REFERENCE_TIME: Duration = Duration::from_secs(5);

impl Reference {
    pub fn compute(model: &RetryModel, p_succ: f64, clock: &SharedClock) -> Reference {
        let start = Timer::start(clock);
        let exact_budget = exact::FrontBudget { time: REFERENCE_TIME / 2, ..exact::REFERENCE_BUDGET };
        let (front, exact_exceeded) = match exact::pareto_front(model, exact_budget, clock) {
            Ok(front) => (Ok(ReferenceFront::Exact(front.distinct())), None),
            Err(exceeded) => {
                let left = exact::FrontBudget {
                    time: REFERENCE_TIME.saturating_sub(start.elapsed()),
                    ..exact::REFERENCE_BUDGET
                };
                let front = exact::epsilon_front(model, left, EPSILON, p_succ, clock);
                (front.map(ReferenceFront::Epsilon).map_err(Unavailable::Exceeded), Some(exceeded))
            }
        };
        let front = front.and_then(|f| uncut(model, f));
        Reference { front, seconds: start.seconds(), exact_exceeded }
    }

    /// The exact front within `budget`, for `--search exact` (no epsilon front instead).
    fn exact(model: &RetryModel, budget: exact::FrontBudget, clock: &SharedClock) -> Reference {
        let start = Timer::start(clock);
        let front = exact::pareto_front(model, budget, clock)
            .map(|f| ReferenceFront::Exact(f.distinct()))
            .map_err(Unavailable::Exceeded)
            .and_then(|f| uncut(model, f));
        Reference { front, seconds: start.seconds(), exact_exceeded: None }
    }

    /// For run.json: which front, how many points in how long, or why skipped.
    pub fn describe(&self) -> String {
        let given_up = self.exact_exceeded.as_ref().map_or(String::new(), |e| format!(" (the exact front: {e})"));
        match &self.front {
            Ok(ReferenceFront::Exact(f)) => format!("computed: {} points in {:.3} s", f.solutions.len(), self.seconds),
            Ok(ReferenceFront::Epsilon(f)) => format!(
                "epsilon front (epsilon {}, where P >= p_succ): {} points in {:.3} s{given_up}",
                f.epsilon,
                f.solutions.len(),
                self.seconds
            ),
            Err(e) => format!("skipped: {e}{given_up}"),
        }
    }
}

/// The front where the model's worst-case deadline (if any) excludes none of it; the bounds that meet
/// the deadline are closed downwards, so every one of them is then dominated by a point of it or
/// equal to one, and it is their front too.
fn uncut(model: &RetryModel, front: ReferenceFront) -> std::result::Result<ReferenceFront, Unavailable> {
    let Some(w) = &model.worst_case else { return Ok(front) };
    let points = front.solutions().len();
    let past = front.solutions().iter().filter(|s| !w.meets(&s.attempts)).count();
    if past == 0 { Ok(front) } else { Err(Unavailable::Cut { past, points }) }
}

/// The epsilon of the reference and of `--search epsilon`: P within 0.1% (so within 0.001), E within
/// 0.1%, where P reaches p_succ.
pub const EPSILON: f64 = 1e-3;

/// Runs the configured search; also returns the reference front (see [`Reference::compute`], or the
/// search's own front for `--search exact` and `--search epsilon`, which fail beyond
/// `exact::SEARCH_BUDGET`).
pub fn run(
    model: &RetryModel,
    checker: &mut dyn Checker,
    config: &SearchConfig,
    p_succ: f64,
    progress: &Progress,
    clock: &SharedClock,
) -> Result<(ParetoSet, EvaluationStats, Reference)> {
    if let Some(w) = &model.worst_case
        && !w.meets(&vec![1; model.genes.len()])
    {
        return Err(Error::NoFeasible(w.too_late()));
    }
    let mut evaluator = Evaluator::new(model, checker, config.composition);
    let (set, reference) = match config.search {
        SearchKind::Nsga2 => {
            let seeds = super::seeds::seeds(model, p_succ, SEEDS);
            let mut population = nsga2::run(&mut evaluator, p_succ, &config.nsga2, &seeds, &mut |done, total| {
                progress.send(Event::Evaluations { done, total });
            })?;
            // The seeds join the final population too: the largest bounds, feasible wherever any bounds
            // are, are then on the front or dominated by a point of it.
            population.extend(evaluator.evaluate(&seeds)?);
            (ParetoSet::from_solutions(&population, p_succ), Reference::compute(model, p_succ, clock))
        }
        SearchKind::Exact | SearchKind::Epsilon => {
            let reference = match config.search {
                SearchKind::Exact => Reference::exact(model, exact::SEARCH_BUDGET, clock),
                _ => {
                    let start = Timer::start(clock);
                    let front = exact::epsilon_front(model, exact::SEARCH_BUDGET, EPSILON, p_succ, clock)
                        .map(ReferenceFront::Epsilon)
                        .map_err(Unavailable::Exceeded)
                        .and_then(|f| uncut(model, f));
                    let seconds = start.seconds();
                    Reference { front, seconds, exact_exceeded: None }
                }
            };
            // Where the worst-case deadline cuts the front, the front of the bounds that meet it is
            // found by enumerating them (each vector repaired into them, as every search's are).
            if let Err(Unavailable::Cut { .. }) = reference.front {
                let all = exact::within_deadline(&mut evaluator, exact::DEADLINE_VECTORS)?;
                let set = ParetoSet::from_solutions(&all, p_succ);
                return Ok((set, evaluator.stats, reference));
            }
            let front = reference.front.as_ref().map_err(|e| {
                let value = config.search.to_string();
                let instead = if config.search == SearchKind::Exact { "epsilon or nsga2" } else { "nsga2" };
                Error::setting(Setting::Search, Some(&value), format!("the front was given up: {e}")).instead(instead)
            })?;
            // The dynamic programme decides the front; the checker verifies every point, and a
            // disagreement beyond 1e-9 is an error (re-filtering verified values would let rounding
            // noise drop exact ties).
            let vectors: Vec<Vec<u32>> = front.solutions().iter().map(|s| s.attempts.clone()).collect();
            let verified = evaluator.evaluate(&vectors)?;
            for (v, e) in verified.iter().zip(front.solutions()) {
                if (v.probability_of_success - e.probability_of_success).abs() > 1e-9
                    || (v.expected_cost - e.expected_cost).abs() > 1e-9
                {
                    return Err(Error::Checker(format!(
                        "{} disagrees with the exact front at {:?}: {v:?} vs {e:?}",
                        evaluator_name(config),
                        v.attempts
                    )));
                }
            }
            let merged = match front {
                ReferenceFront::Exact(f) => f.merged.clone(),
                ReferenceFront::Epsilon(_) => Vec::new(),
            };
            let mut points: Vec<(Solution, Option<u64>)> =
                verified.into_iter().enumerate().map(|(i, s)| (s, merged.get(i).copied())).collect();
            points.sort_by(|(a, _), (b, _)| compare_solutions(a, b, p_succ));
            let (solutions, merged): (Vec<Solution>, Vec<Option<u64>>) = points.into_iter().unzip();
            let merged = merged.into_iter().flatten().collect();
            (ParetoSet { mission_probability_of_success: p_succ, solutions, merged }, reference)
        }
        SearchKind::Exhaustive => {
            // Under a worst-case deadline, every vector that meets it (the others are repaired to them).
            let all = match model.worst_case {
                Some(_) => exact::within_deadline(&mut evaluator, exact::DEADLINE_VECTORS)?,
                None => exact::exhaustive(&mut evaluator, 1_000_000)?,
            };
            (ParetoSet::from_solutions(&all, p_succ), Reference::compute(model, p_succ, clock))
        }
    };
    Ok((set, evaluator.stats, reference))
}

fn evaluator_name(config: &SearchConfig) -> &'static str {
    match config.checker {
        CheckerKind::Storm => "Storm",
        CheckerKind::Native | CheckerKind::Auto => "the native checker",
    }
}
