//! S2: engines pinned by name behind one seam (`Solver`): PDDL engines through unified-planning and
//! the relaxed routing model on CP-SAT (routing.rs, realised under occupancy by realise.rs), all in a
//! long-lived Python worker (worker.rs), and the planning procedures over them (procedure.rs): p_succ-aware,
//! anytime.

pub mod bound;
pub mod graph;
mod procedure;
pub mod realise;
pub mod routing;
mod worker;

pub use procedure::{KeptPlan, PlannerConfig, PlannerRecord, SolveRecord, check_reachable, plan_mission};
pub use worker::PlannerWorker;

use crate::error::{Error, Result};
use crate::pddl::Pddl;
use crate::plan::{Action, Plan, Step};
use crate::python;
use crate::spec::Mission;
use crate::spec::symbols::{Kind, Symbols};
use routing::{RouteReply, Routes, RoutingProblem};
use serde::{Deserialize, Serialize};
use std::time::Duration;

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
    /// No PDDL: the mission without occupancy as a routing problem (routing.rs).
    Routing,
}

/// The planning engines, pinned by name (scripts/plan.py maps each to its package).
/// The names are unified-planning's ("symk-opt"), on the command line, in run.json and to the worker.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Engine {
    /// cpsat.
    #[default]
    Auto,
    /// OR-Tools CP-SAT on the routing relaxation, realised under occupancy by multi-agent path
    /// finding; symk-opt where that leaves a gap or no plan on a small mission.
    Cpsat,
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
            Engine::Cpsat => Encoding::Routing,
            _ => Encoding::Numeric,
        }
    }

    /// The cost-only PDDL (the paper's problem) in the encoding this engine reads.
    pub fn cost_only_pddl(self, mission: &Mission) -> Result<crate::pddl::Pddl> {
        match self.encoding() {
            Encoding::Numeric => crate::pddl::render_pddl(mission),
            Encoding::Classical => crate::pddl::classical::render_classical(mission, None),
            Encoding::Routing => Err(Error::Internal(format!("{self} reads no PDDL"))),
        }
    }

    /// Whether a plan the engine reports solved optimally is proven least travel.
    pub fn optimal(self) -> bool {
        matches!(self, Engine::SymkOpt | Engine::EnhspOpt | Engine::Cpsat)
    }

    /// The engine `auto` stands for: CP-SAT, the fastest optimal engine here (see the README's planner
    /// table), which takes any distance (rounded at a stated resolution where not whole).
    pub fn resolve(self) -> Engine {
        match self {
            Engine::Auto => Engine::Cpsat,
            e => e,
        }
    }

    /// Whether the engine can take the mission's numbers; a refusal names the engine that can.
    pub fn admits(self, mission: &Mission) -> Result<()> {
        match self {
            Engine::SymkOpt => crate::pddl::classical::integer_costs(mission).map(|_| ()),
            Engine::Enhsp | Engine::EnhspOpt => {
                // ENHSP adds distances in 32-bit floats: a plan's travel must stay inside their range.
                let largest = mission.paths.iter().max_by(|a, b| a.distance.total_cmp(&b.distance));
                let moves = (mission.locations.len() * mission.agents.len()).max(1) as f64;
                match largest.filter(|p| p.distance * moves > f64::from(f32::MAX)) {
                    Some(p) => Err(Error::setting(
                        crate::error::Setting::Planner,
                        Some(&self.to_string()),
                        format!(
                            "the path {}-{} has distance {}: ENHSP adds travel in 32-bit floats (at most about \
                             3.4e38), which a plan of this mission could exceed",
                            crate::spec::symbols::quoted(&p.from),
                            crate::spec::symbols::quoted(&p.to),
                            p.distance
                        ),
                    )
                    .instead("cpsat")),
                    None => Ok(()),
                }
            }
            Engine::Auto | Engine::Cpsat => Ok(()),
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

/// The routes of one cpsat solve and its times.
#[derive(Debug, Clone)]
pub struct Routed {
    pub routes: Routes,
    pub solve_seconds: f64,
    pub overhead_seconds: f64,
    pub engine_peak_kb: u64,
}

/// S2's engines, one seam: the procedure of procedure.rs asks, the worker (or a test's fake) answers. Each
/// solve gets the time left and stops itself at it (a `Timeout` error).
pub trait Solver {
    /// A PDDL problem by a PDDL engine (not auto, not cpsat).
    fn solve_pddl(&mut self, pddl: &Pddl, engine: Engine, time_left: Duration) -> Result<Solution>;
    /// The routing relaxation by CP-SAT.
    fn solve_routing(&mut self, problem: &RoutingProblem, mission: &Mission, time_left: Duration) -> Result<Routed>;
    /// The engines' logs since the last call.
    fn take_log(&mut self) -> String;
}

/// One solve in a worker of its own, which ends with it.
pub fn solve(pddl: &Pddl, engine: Engine, timeout: Duration) -> Result<Solution> {
    PlannerWorker::new().solve_pddl(pddl, engine, timeout)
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
        #[serde(default)]
        log: String,
    },
    Routed {
        planner_status: String,
        travel: u64,
        bound: u64,
        routes: Vec<RouteReply>,
        tasks: Vec<usize>,
        seconds: f64,
        #[serde(default)]
        peak_rss_kb: u64,
        #[serde(default)]
        log: String,
    },
    Unsolvable {
        reason: String,
        #[serde(default)]
        seconds: f64,
        #[serde(default)]
        log: String,
    },
    Timeout {
        #[serde(default)]
        log: String,
    },
    Memout {
        reason: String,
        #[serde(default)]
        log: String,
    },
    Error {
        reason: String,
        #[serde(default)]
        log: String,
    },
    MissingDependency {
        reason: String,
    },
    /// The engine's packages are loaded.
    Ready,
}

impl Reply {
    fn take_log(&mut self) -> String {
        match self {
            Reply::Solved { log, .. }
            | Reply::Routed { log, .. }
            | Reply::Unsolvable { log, .. }
            | Reply::Timeout { log }
            | Reply::Memout { log, .. }
            | Reply::Error { log, .. } => std::mem::take(log),
            Reply::MissingDependency { .. } | Reply::Ready => String::new(),
        }
    }

    /// A PDDL engine's plan in the mission's ids (the planner speaks in `symbols`).
    fn into_plan(self, engine: Engine, symbols: &Symbols) -> Result<Answer<Plan>> {
        let Reply::Solved { planner_status, actions, seconds, peak_rss_kb, .. } = self else {
            return Err(Error::Planner(format!("{engine} answered with routes, not a plan")));
        };
        let actions =
            actions.iter().enumerate().map(|(index, a)| parse_action(index, a, symbols)).collect::<Result<Vec<_>>>()?;
        Ok(Answer {
            found: Plan { planner: engine.to_string(), actions },
            proven_optimal: engine.optimal() && planner_status == "SOLVED_OPTIMALLY",
            seconds,
            peak_rss_kb,
        })
    }

    /// CP-SAT's routes in the mission's ids.
    fn into_routes(self, problem: &RoutingProblem, mission: &Mission) -> Result<Answer<Routes>> {
        let Reply::Routed { planner_status, travel, bound, routes, tasks, seconds, peak_rss_kb, .. } = self else {
            return Err(Error::Planner("cpsat answered with a plan, not routes".into()));
        };
        let optimal = planner_status == "OPTIMAL";
        let routes = problem.routes(mission, &routes, &tasks, travel, if optimal { travel } else { bound }, optimal)?;
        Ok(Answer { found: routes, proven_optimal: optimal, seconds, peak_rss_kb })
    }
}

#[derive(Debug, Deserialize)]
struct DriverAction {
    name: String,
    parameters: Vec<String>,
}

/// A solved reply: what was found, whether it is proven optimal, the solve's seconds.
struct Answer<T> {
    found: T,
    proven_optimal: bool,
    seconds: f64,
    peak_rss_kb: u64,
}

/// A worker's reply line, and its log: `found` reads a solved one; an unsolvable problem, a missing
/// package, a time-out, a memory-out and an engine error each become their own error.
fn parse_reply<T>(
    line: &str,
    engine: Engine,
    timeout: Duration,
    found: impl FnOnce(Reply) -> Result<Answer<T>>,
) -> (Result<Answer<T>>, String) {
    let mut reply: Reply = match serde_json::from_str(line.trim()) {
        Ok(reply) => reply,
        Err(e) => {
            return (Err(Error::Planner(format!("unreadable worker reply ({e}): {}", line.trim()))), String::new());
        }
    };
    let log = reply.take_log();
    let answer = match reply {
        Reply::Unsolvable { reason, seconds, .. } => {
            Err(Error::Unsolvable { reason: format!("{reason} in {seconds:.2} s") })
        }
        Reply::Timeout { .. } => {
            Err(Error::Timeout { what: format!("the planner {engine}"), seconds: timeout.as_secs_f64() })
        }
        Reply::Memout { reason, .. } => Err(Error::Planner(format!("{engine} ran out of memory: {reason}"))),
        Reply::Error { reason, .. } => {
            Err(crate::process::address_space_limited("the planner", &reason).unwrap_or(Error::Planner(reason)))
        }
        Reply::MissingDependency { reason } => Err(python::missing(reason)),
        solved => found(solved),
    };
    (answer, log)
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
