//! S4 as one step: the configured search over the plan's attempt bounds, its progress as events, and
//! the exact front that run.json's quality is measured against.

use super::exact::{self, ExactFront, Exceeded};
use super::nsga2::{self, Nsga2Config};
use super::{EvaluationStats, Evaluator, ParetoSet, Preference, SearchKind, Solution, compare_solutions};
use crate::checker::{Checker, CheckerKind, Composition};
use crate::error::{Error, Result, Setting};
use crate::model::RetryModel;
use crate::progress::{Event, Progress};
use std::time::{Duration, Instant};

/// How S3-S4 run.
#[derive(Debug, Clone)]
pub struct SearchConfig {
    pub checker: CheckerKind,
    pub composition: Composition,
    pub search: SearchKind,
    pub nsga2: Nsga2Config,
    pub preference: Preference,
    pub checker_timeout: Duration,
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
            workers: crate::checker::default_workers(),
        }
    }
}

/// The exact front of the plan (made distinct), the yardstick of run.json's quality, or why it was
/// given up, and the time it took.
pub struct Reference {
    pub front: std::result::Result<ExactFront, Exceeded>,
    pub seconds: f64,
}

impl Reference {
    pub fn compute(model: &RetryModel, budget: exact::FrontBudget) -> Reference {
        let start = Instant::now();
        let front = exact::pareto_front(model, budget).map(ExactFront::distinct);
        Reference { front, seconds: start.elapsed().as_secs_f64() }
    }

    /// For run.json: how many points in how long, or why skipped.
    pub fn describe(&self) -> String {
        match &self.front {
            Ok(f) => format!("computed: {} points in {:.3} s", f.solutions.len(), self.seconds),
            Err(e) => format!("skipped: {e}"),
        }
    }
}

/// Runs the configured search; also returns the reference front (within `exact::REFERENCE_BUDGET`,
/// or the search's own front for `--search exact`, which fails beyond `exact::SEARCH_BUDGET`).
pub fn run(
    model: &RetryModel,
    checker: &mut dyn Checker,
    config: &SearchConfig,
    p_succ: f64,
    progress: &Progress,
) -> Result<(ParetoSet, EvaluationStats, Reference)> {
    let mut evaluator = Evaluator::new(model, checker, config.composition);
    let (set, reference) = match config.search {
        SearchKind::Nsga2 => {
            let population = nsga2::run(&mut evaluator, p_succ, &config.nsga2, &mut |done, total| {
                progress.send(Event::Evaluations { done, total });
            })?;
            (ParetoSet::from_solutions(&population, p_succ), Reference::compute(model, exact::REFERENCE_BUDGET))
        }
        SearchKind::Exact => {
            let reference = Reference::compute(model, exact::SEARCH_BUDGET);
            let front = reference.front.as_ref().map_err(|e| {
                Error::setting(Setting::Search, Some("exact"), format!("the exact front was given up: {e}"))
                    .instead("nsga2")
            })?;
            // The dynamic programme decides the front; the checker verifies every point, and a
            // disagreement beyond 1e-9 is an error (re-filtering verified values would let rounding
            // noise drop exact ties).
            let vectors: Vec<Vec<u32>> = front.solutions.iter().map(|s| s.attempts.clone()).collect();
            let verified = evaluator.evaluate(&vectors)?;
            for (v, e) in verified.iter().zip(&front.solutions) {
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
            let mut points: Vec<(Solution, u64)> = verified.into_iter().zip(front.merged.iter().copied()).collect();
            points.sort_by(|(a, _), (b, _)| compare_solutions(a, b, p_succ));
            let (solutions, merged) = points.into_iter().unzip();
            (ParetoSet { mission_probability_of_success: p_succ, solutions, merged }, reference)
        }
        SearchKind::Exhaustive => {
            let all = exact::exhaustive(&mut evaluator, 1_000_000)?;
            (ParetoSet::from_solutions(&all, p_succ), Reference::compute(model, exact::REFERENCE_BUDGET))
        }
    };
    Ok((set, evaluator.stats, reference))
}

fn evaluator_name(config: &SearchConfig) -> &'static str {
    match config.checker {
        CheckerKind::Storm => "Storm",
        CheckerKind::Native => "the native checker",
    }
}
