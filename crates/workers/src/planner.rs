//! The long-lived planner worker (scripts/plan.py): unified-planning is imported once, so a solve
//! costs the engine's run, not a Python start (A3's latency). One worker per PlannerWorker, started on the
//! first solve; a time-out or a worker that died ends its whole process tree (ENHSP's JVM, SymK's
//! search), and the next solve starts a fresh one.

use crate::client::{Client, Wait};
use crate::python::{self, Driver};
use orchestrate_core::error::{Error, Result};
use orchestrate_core::mission::Mission;
use orchestrate_core::mission::symbols::{Kind, Symbols};
use orchestrate_core::pddl::Pddl;
use orchestrate_core::plan::{Action, Plan, Step};
use orchestrate_core::planner::routing::{self, RouteReply, Routes, RoutingProblem};
use orchestrate_core::planner::{Engine, Routed, Solution, Solver};
use orchestrate_core::progress::Progress;
use serde::Deserialize;
use std::time::{Duration, Instant};

/// How long loading an engine's packages (unified-planning and its engine, or OR-Tools) may take.
const WARM_UP: Duration = Duration::from_secs(60);

/// A solve request (scripts/plan.py; the client adds its id); the reply is the module's `Reply`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Request<'a> {
    engine: Engine,
    /// The seconds the engine may take; it stops itself then, and the worker lives on.
    timeout: f64,
    #[serde(flatten)]
    problem: Problem<'a>,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
#[serde(untagged)]
enum Problem<'a> {
    Pddl {
        domain: &'a str,
        problem: &'a str,
    },
    Routing {
        routing: &'a routing::Request,
    },
    /// Load the engine's packages now.
    Warm {
        warm: bool,
    },
}

/// How long past its own time limit an engine may take to answer before the worker is killed: its
/// search stops at the limit, then it writes its plan and exits (a JVM's exit, SymK's plan file).
fn grace(timeout: Duration) -> Duration {
    Duration::from_secs(3).max(timeout / 10)
}

/// Solves planning problems in one worker process, kept between solves. A clone starts its own.
#[derive(Default)]
pub struct PlannerWorker {
    worker: Option<Client>,
    /// Where a long solve says that it goes on.
    progress: Progress,
    /// The engines' logs since the last `take_log`.
    log: String,
}

impl Clone for PlannerWorker {
    fn clone(&self) -> PlannerWorker {
        PlannerWorker::default()
    }
}

impl std::fmt::Debug for PlannerWorker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlannerWorker").field("worker", &self.worker.as_ref().and_then(Client::id)).finish()
    }
}

impl PlannerWorker {
    pub fn new() -> PlannerWorker {
        PlannerWorker::default()
    }

    /// The worker whose long solves report to `progress`.
    pub fn with_progress(progress: Progress) -> PlannerWorker {
        PlannerWorker { progress, ..PlannerWorker::default() }
    }

    /// Starts the worker now and loads `engine`'s packages (unified-planning, or OR-Tools), so that the
    /// first solve pays neither (an adaptation session's first A3).
    pub fn start(&mut self, engine: Engine) -> Result<()> {
        let reply = self.exchange(engine, Problem::Warm { warm: true }, WARM_UP)?;
        let (answer, log) = parse_reply(reply, engine, WARM_UP, |reply| match reply {
            Reply::Ready => Ok(Answer { found: (), proven_optimal: false, seconds: 0.0, peak_rss_kb: 0 }),
            _ => Err(Error::Planner(format!("{engine} answered a warm-up with a solve"))),
        });
        // As after a solve: a worker that erred is not kept.
        self.answered(engine, log, &answer);
        answer.map(|_| ())
    }

    /// One PDDL solve (the `Solver` seam, without importing it).
    pub fn solve(&mut self, pddl: &Pddl, engine: Engine, timeout: Duration) -> Result<Solution> {
        self.solve_pddl(pddl, engine, timeout)
    }

    /// One exchange on the worker, started on first use: the request with the time left, the reply
    /// within it and a grace; a reply lost or late ends the worker (and whatever the engine left
    /// running with its tree).
    fn exchange(&mut self, engine: Engine, problem: Problem<'_>, timeout: Duration) -> Result<serde_json::Value> {
        let request = Request { engine, timeout: timeout.as_secs_f64(), problem };
        let what = format!("the planner {engine}");
        let (progress, slot) = (&self.progress, &mut self.worker);
        let reply = crate::process::runtime()?.block_on(async {
            if slot.is_none() {
                *slot = Some(Client::start(Driver::Plan, |_| {})?);
            }
            let worker = slot.as_mut().expect("started above");
            let wait = Wait { time: timeout, grace: grace(timeout), what: &what };
            crate::process::with_heartbeat(worker.call(&request, wait), progress, &what).await
        });
        if reply.is_err() {
            self.worker = None;
        }
        reply
    }

    /// Keeps a reply's log for `take_log`, and ends the worker after an engine error or a memory-out
    /// (a clean process for the next solve); an answer (solved, unsolvable, timeout) keeps it.
    fn answered<T>(&mut self, engine: Engine, log: String, answer: &Result<T>) {
        if !log.is_empty() {
            self.log.push_str(&format!("== {engine}\n{}\n", log.trim_end()));
        }
        if let Err(e) = answer
            && !matches!(e, Error::Unsolvable { .. } | Error::Timeout { .. })
        {
            self.worker = None;
        }
    }
}

impl Solver for PlannerWorker {
    fn solve_pddl(&mut self, pddl: &Pddl, engine: Engine, timeout: Duration) -> Result<Solution> {
        if engine == Engine::Auto || engine == Engine::Cpsat {
            return Err(Error::Internal(format!("the PDDL planner was asked for \"{engine}\"")));
        }
        let start = Instant::now();
        let reply = self.exchange(engine, Problem::Pddl { domain: &pddl.domain, problem: &pddl.problem }, timeout)?;
        let (answer, log) = parse_reply(reply, engine, timeout, |reply| reply.into_plan(engine, &pddl.symbols));
        self.answered(engine, log, &answer);
        let Answer { found: plan, proven_optimal, seconds, peak_rss_kb } = answer?;
        Ok(Solution {
            plan,
            engine,
            proven_optimal,
            solve_seconds: seconds,
            overhead_seconds: (start.elapsed().as_secs_f64() - seconds).max(0.0),
            engine_peak_kb: peak_rss_kb,
        })
    }

    fn solve_routing(&mut self, problem: &RoutingProblem, mission: &Mission, timeout: Duration) -> Result<Routed> {
        let start = Instant::now();
        let request = Problem::Routing { routing: &problem.request };
        let reply = self.exchange(Engine::Cpsat, request, timeout)?;
        let (answer, log) = parse_reply(reply, Engine::Cpsat, timeout, |reply| reply.into_routes(problem, mission));
        self.answered(Engine::Cpsat, log, &answer);
        let Answer { found: routes, seconds, peak_rss_kb, .. } = answer?;
        Ok(Routed {
            routes,
            solve_seconds: seconds,
            overhead_seconds: (start.elapsed().as_secs_f64() - seconds).max(0.0),
            engine_peak_kb: peak_rss_kb,
        })
    }

    fn take_log(&mut self) -> String {
        std::mem::take(&mut self.log)
    }
}

// --- the worker's replies ---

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

/// A worker's reply, and its log: `found` reads a solved one; an unsolvable problem, a missing
/// package, a time-out, a memory-out and an engine error each become their own error.
fn parse_reply<T>(
    reply: serde_json::Value,
    engine: Engine,
    timeout: Duration,
    found: impl FnOnce(Reply) -> Result<Answer<T>>,
) -> (Result<Answer<T>>, String) {
    let mut reply: Reply = match Reply::deserialize(&reply) {
        Ok(reply) => reply,
        Err(e) => return (Err(Error::Planner(format!("unreadable worker reply ({e}): {reply}"))), String::new()),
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
        // The classical move with capacities has four counts after its locations.
        ("move" | "move_from_shared", 3) | ("move", 7) => {
            Step::Move { from: id(Kind::Location, 1)?, to: id(Kind::Location, 2)? }
        }
        // do_risky_task's last two parameters are levels of the classical risk budget.
        ("do_task", 3) | ("do_risky_task", 5) => {
            Step::Do { task: id(Kind::Task, 1)?, location: id(Kind::Location, 2)? }
        }
        _ => return Err(bad()),
    };
    Ok(Action { index, agent: id(Kind::Agent, 0)?, step })
}

#[cfg(test)]
#[path = "planner_tests.rs"]
mod tests;
