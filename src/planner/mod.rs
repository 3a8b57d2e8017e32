//! S2: solve the PDDL with an engine pinned by name, through unified-planning in a long-lived Python
//! worker (worker.rs), and the planning procedures over it (plan.rs): p_succ-aware, anytime.

pub mod bound;
mod plan;
mod worker;

pub use plan::{Planned, PlannerConfig, PlannerRecord, SolveRecord, check_reachable, plan_mission};
pub use worker::Planner;

use crate::error::{Error, Result};
use crate::plan::{Action, Plan, Step};
use crate::python;
use crate::spec::Mission;
use crate::spec::symbols::{Kind, Symbols};
use serde::{Deserialize, Serialize};

/// What S2 plans for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlannerMode {
    /// Least travel among the plans whose best P reaches p_succ (a risk budget in the PDDL).
    #[default]
    Psucc,
    /// The paper's cost-only domain: least travel, p_succ left to S4.
    Paper,
}

/// Which PDDL an engine reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// PDDL2.1 with numeric fluents (templates/domain.pddl.j2), as the paper.
    Numeric,
    /// Classical PDDL with integer action costs (templates/classical-domain.pddl.j2).
    Classical,
}

/// The planning engines, pinned by name (scripts/plan.py maps each to its package).
/// The names are unified-planning's ("symk-opt"), on the command line, in run.json and to the worker.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// symk-opt, or enhsp-opt for a mission whose distances are not whole numbers after scaling.
    #[default]
    Auto,
    /// SymK's optimal symbolic bidirectional search on the classical encoding.
    SymkOpt,
    /// ENHSP's optimal A* on the numeric encoding (the paper's planner).
    EnhspOpt,
    /// ENHSP's satisficing greedy search on the numeric encoding: fast, travel not minimal.
    Enhsp,
}

impl Engine {
    pub fn encoding(self) -> Encoding {
        match self {
            Engine::SymkOpt => Encoding::Classical,
            _ => Encoding::Numeric,
        }
    }

    /// The cost-only PDDL (the paper's problem) in the encoding this engine reads.
    pub fn cost_only_pddl(self, mission: &Mission) -> Result<crate::pddl::Pddl> {
        match self.encoding() {
            Encoding::Numeric => crate::pddl::render_pddl(mission),
            Encoding::Classical => crate::pddl::classical::render_classical(mission, None),
        }
    }

    /// Whether a plan the engine reports solved optimally is proven least travel.
    pub fn optimal(self) -> bool {
        matches!(self, Engine::SymkOpt | Engine::EnhspOpt)
    }

    /// The engine `auto` stands for on this mission: SymK is the fastest optimal engine here (see the
    /// README's planner table) but takes integer costs only.
    pub fn resolve(self, mission: &Mission) -> Engine {
        match self {
            Engine::Auto if crate::pddl::classical::integer_costs(mission).is_ok() => Engine::SymkOpt,
            Engine::Auto => Engine::EnhspOpt,
            e => e,
        }
    }
}

/// A plan and how its engine found it.
#[derive(Debug, Clone)]
pub struct Solution {
    pub plan: Plan,
    pub engine: Engine,
    /// The engine proved it has least travel (unified-planning's SOLVED_OPTIMALLY).
    pub proven_optimal: bool,
    /// The engine's own solve, as the worker measured it.
    pub solve_seconds: f64,
    /// The rest of the request's wall time: the worker's start (first request), PDDL parsing, pipes.
    pub overhead_seconds: f64,
    /// The largest resident memory of the engine processes the worker has run so far, in KiB.
    pub engine_peak_kb: u64,
}

/// One solve in a worker of its own, which ends with it.
pub fn solve(
    pddl: &crate::pddl::Pddl,
    dir: &std::path::Path,
    engine: Engine,
    timeout: std::time::Duration,
) -> Result<Solution> {
    Planner::new().solve(pddl, dir, engine, timeout)
}

/// The worker's reply (scripts/plan.py), by its machine-readable kind.
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Reply {
    Solved {
        planner_status: String,
        actions: Vec<DriverAction>,
        seconds: f64,
        #[serde(default)]
        peak_rss_kb: u64,
    },
    Unsolvable {
        reason: String,
    },
    Timeout,
    Memout {
        reason: String,
    },
    Error {
        reason: String,
    },
    MissingDependency {
        reason: String,
    },
}

#[derive(Debug, Deserialize)]
struct DriverAction {
    name: String,
    parameters: Vec<String>,
}

/// A solved reply: the plan in the mission's ids, whether it is proven optimal, the solve's seconds.
struct Answer {
    plan: Plan,
    proven_optimal: bool,
    seconds: f64,
    peak_rss_kb: u64,
}

/// Turns a worker's reply into a Plan of the mission's ids (the planner speaks in `symbols`); an
/// unsolvable problem, a missing package, a time-out, a memory-out and an engine error each become their
/// own error.
fn parse_reply(line: &str, engine: Engine, symbols: &Symbols, timeout: std::time::Duration) -> Result<Answer> {
    let reply: Reply = serde_json::from_str(line.trim())
        .map_err(|e| Error::Planner(format!("unreadable worker reply ({e}): {}", line.trim())))?;
    let (planner_status, actions, seconds, peak_rss_kb) = match reply {
        Reply::Solved { planner_status, actions, seconds, peak_rss_kb } => {
            (planner_status, actions, seconds, peak_rss_kb)
        }
        Reply::Unsolvable { reason } => return Err(Error::Unsolvable { reason }),
        Reply::Timeout => {
            return Err(Error::Timeout { what: format!("the planner {engine}"), seconds: timeout.as_secs_f64() });
        }
        Reply::Memout { reason } => return Err(Error::Planner(format!("{engine} ran out of memory: {reason}"))),
        Reply::Error { reason } => return Err(Error::Planner(reason)),
        Reply::MissingDependency { reason } => return Err(python::missing(reason)),
    };
    let actions =
        actions.iter().enumerate().map(|(index, a)| parse_action(index, a, symbols)).collect::<Result<Vec<_>>>()?;
    Ok(Answer {
        plan: Plan { planner: engine.to_string(), actions },
        proven_optimal: engine.optimal() && planner_status == "SOLVED_OPTIMALLY",
        seconds,
        peak_rss_kb,
    })
}

fn parse_action(index: usize, a: &DriverAction, symbols: &Symbols) -> Result<Action> {
    let p = &a.parameters;
    let bad = || Error::Planner(format!("unexpected action {}({})", a.name, p.join(", ")));
    let id = |kind: Kind, i: usize| symbols.id(kind, &p[i]).map(str::to_string).ok_or_else(bad);
    let step = match (a.name.to_ascii_lowercase().as_str(), p.len()) {
        ("move" | "move_from_shared", 3) => Step::Move { from: id(Kind::Location, 1)?, to: id(Kind::Location, 2)? },
        // do_risky_task's last two parameters are levels of the classical risk budget.
        ("do_task", 3) | ("do_risky_task", 5) => {
            Step::Do { task: id(Kind::Task, 1)?, location: id(Kind::Location, 2)? }
        }
        _ => return Err(bad()),
    };
    Ok(Action { index, agent: id(Kind::Agent, 0)?, step })
}

display_as_flag_value!(PlannerMode, Engine);

#[cfg(test)]
mod tests;
