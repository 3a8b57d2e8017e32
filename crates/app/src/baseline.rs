//! The RQ1 baseline: the optimal Pareto front of the mission's full MDP (model::mdp), computed by Storm's
//! multi-objective model checking on a fresh worker, with a state limit and a wall-clock timeout.

use crate::error::{Error, Result};
use crate::model::mdp::full_mdp;
use crate::record::{BaselinePoint, BaselineResult, BaselineStatus, SchemaVersion};
use orchestrate_workers::storm::{Request, call_once};
use serde_json::Value;
use std::time::{Duration, Instant};

/// The precision of Storm's Pareto approximation (its default, 1e-4, can miss vertices of the front).
const PRECISION: f64 = 1e-6;

/// The most states a build may be asked to stop at: Storm's exploration limit is an unsigned 32-bit
/// number and the worker asks for one state more (to tell "exactly at the limit" from "beyond");
/// 4.3 * 10^9 explicit states would not fit in a laptop's memory anyway.
pub const MAX_STATES: u64 = u32::MAX as u64 - 1;

#[derive(Debug, Clone, PartialEq)]
pub struct BaselineConfig {
    /// Storm stops building the MDP beyond this many states ("too large").
    pub max_states: u64,
    /// Wall-clock limit of the whole Storm call, worker start included ("timeout").
    pub timeout: Duration,
    /// Minimise the cost accumulated within k steps (R[C<=k], the paper's form) instead of R[F "done"].
    pub bounded_cost: Option<u32>,
    /// The Storm worker's address space in bytes ("out of memory" beyond it), as a machine's memory
    /// bounds the paper's PRISM; None: the machine's.
    pub memory_limit: Option<u64>,
}

/// The multi-objective property the baseline checks.
pub fn property(bounded_cost: Option<u32>) -> String {
    let cost = match bounded_cost {
        Some(k) => format!("C<={k}"),
        None => "F \"done\"".to_string(),
    };
    format!("multi(Pmax=? [ F \"success\" ], R{{\"cost\"}}min=? [ {cost} ])")
}

/// Renders the mission's full MDP and asks Storm for its Pareto front.
pub fn run_baseline(
    mission: &crate::mission::Mission,
    config: &BaselineConfig,
    progress: &crate::progress::Progress,
) -> Result<BaselineResult> {
    if beyond_limit(mission, config) {
        return Ok(unsolved(BaselineStatus::TooLarge, Instant::now()));
    }
    check_program(full_mdp(mission)?, config, progress)
}

/// Whether the MDP has more states than the limit before it is even rendered: each bound n of an
/// uncertain task leads to its own state (n - 1 attempts left), so the largest number of retries is a
/// lower bound on the states, and a huge one would make the program itself huge.
fn beyond_limit(mission: &crate::mission::Mission, config: &BaselineConfig) -> bool {
    let largest = mission
        .agents
        .iter()
        .flat_map(|a| a.capabilities.iter())
        .filter(|c| {
            c.probability_of_success < 1.0
                && c.probability_of_success >= mission.requirements.min_assignment_probability
        })
        .map(|c| u64::from(c.max_attempts))
        .max()
        .unwrap_or(0);
    largest > config.max_states
}

/// A result without an answer from Storm.
fn unsolved(status: BaselineStatus, started: Instant) -> BaselineResult {
    BaselineResult {
        schema_version: SchemaVersion::default(),
        status,
        states: None,
        transitions: None,
        seconds: started.elapsed().as_secs_f64(),
        points: Vec::new(),
    }
}

/// The baseline into an output folder: mdp.pm, mdp.props and pareto-baseline.json, written in full or
/// not at all.
pub fn write_baseline(
    mission: &crate::mission::Mission,
    config: &BaselineConfig,
    target: &crate::output::Target,
    spec: &std::path::Path,
    progress: &crate::progress::Progress,
) -> Result<(BaselineResult, std::path::PathBuf)> {
    let dir = crate::output::OutputDir::create(&target.out, target.force, &[spec])?;
    if beyond_limit(mission, config) {
        let result = unsolved(BaselineStatus::TooLarge, Instant::now());
        dir.write("pareto-baseline.json", crate::record::to_json(&result)?)?;
        return Ok((result, dir.commit()?));
    }
    let program = full_mdp(mission)?;
    dir.write("mdp.pm", &program)?;
    dir.write("mdp.props", property(config.bounded_cost) + "\n")?;
    let result = check_program(program, config, progress)?;
    dir.write("pareto-baseline.json", crate::record::to_json(&result)?)?;
    Ok((result, dir.commit()?))
}

fn check_program(
    program: String,
    config: &BaselineConfig,
    progress: &crate::progress::Progress,
) -> Result<BaselineResult> {
    if !(1..=MAX_STATES).contains(&config.max_states) {
        return Err(Error::invalid(
            "max_states",
            format!("{} is not a number of states from 1 to {MAX_STATES}", config.max_states),
        ));
    }
    let property = property(config.bounded_cost);
    let request =
        Request::Pareto { program: &program, property: &property, max_states: config.max_states, precision: PRECISION };
    let started = Instant::now();
    match call_once(&request, config.timeout, config.memory_limit, progress) {
        Ok(answer) => solved(&answer),
        Err(Error::Timeout { .. }) => Ok(unsolved(BaselineStatus::Timeout, started)),
        Err(Error::TooLarge(_)) => Ok(unsolved(BaselineStatus::TooLarge, started)),
        Err(Error::Checker(why)) if config.memory_limit.is_some() && out_of_memory(&why) => {
            Ok(unsolved(BaselineStatus::OutOfMemory, started))
        }
        Err(e) => Err(e),
    }
}

/// Whether a failed Storm call ran out of its address space: the allocation failed inside Storm
/// (std::bad_alloc, which stormpy raises as MemoryError) or the worker died of it.
fn out_of_memory(why: &str) -> bool {
    // A worker that died of it, under its limit, was ended by the signal of a failed allocation.
    orchestrate_workers::process::tells_of_memory(why) || why.contains("was ended by signal")
}

fn solved(answer: &Value) -> Result<BaselineResult> {
    let implausible = || Error::Checker(format!("implausible Pareto answer {answer}"));
    let points = answer["points"]
        .as_array()
        .ok_or_else(implausible)?
        .iter()
        .map(|v| match (v[0].as_f64(), v[1].as_f64()) {
            (Some(p), Some(c)) if (0.0..=1.0 + 1e-9).contains(&p) && c.is_finite() => {
                Ok(BaselinePoint { probability_of_success: p, expected_cost: c })
            }
            _ => Err(implausible()),
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(BaselineResult {
        schema_version: SchemaVersion::default(),
        status: BaselineStatus::Solved,
        states: answer["states"].as_u64(),
        transitions: answer["transitions"].as_u64(),
        seconds: answer["seconds"].as_f64().ok_or_else(implausible)?,
        points,
    })
}
