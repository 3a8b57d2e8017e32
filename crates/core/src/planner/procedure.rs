//! S1-S2 as a procedure: which encodings to solve, in what order, and what the plan kept proves: the
//! paper's one cost-only solve; p_succ-aware (cost-only first, then the risk budget: numeric, tightened
//! after a plan at the rounding edge; classical, in units rounded down then up); cpsat's routing
//! relaxation realised under occupancy with the proof past it (cpsat.rs); anytime. docs/model.md's
//! "Planning that knows p_succ" and "The planner portfolio" say why each step is sound, once;
//! `procedure/tests.rs` pins each step with a scripted solver.
//!
//! A plan is proven optimal when its travel equals a proven lower bound: an optimal engine's least
//! travel on the cost-only problem or on a relaxation, the proof of cpsat.rs, or the admissible bound
//! of bound.rs. Every solve is recorded, those that found nothing too: a proof is checkable from its
//! record.

mod cpsat;

use super::realise::{Method, Settled};
use super::routing::{Routes, RoutingProblem};
use super::{Encoding, Engine, PlannerMode, Solver, bound};
use crate::clock::{Deadline, Timer};
use crate::error::{Error, Result};
use crate::mission::graph::{Graph, Scaling};
use crate::mission::psucc::{self, RiskBudget};
use crate::mission::{Mission, Objective};
use crate::pddl::Pddl;
use crate::pddl::classical::{Rounding, Units, render_classical};
use crate::plan::Plan;
use crate::progress::{Event, Progress};
use crate::record::to_json;
use crate::stages::{Stage, Stages};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// How S1-S2 run.
#[derive(Debug, Clone)]
pub struct PlannerConfig {
    pub engine: Engine,
    /// Seconds all solves of one planning may take together.
    pub timeout: Duration,
    pub mode: PlannerMode,
    /// Anytime: the best plan found within this many seconds, proven optimal or with its gap.
    pub anytime: Option<Duration>,
    /// What S2 minimises, where it is not the spec's.
    pub objective: Option<Objective>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            engine: Engine::default(),
            timeout: Duration::from_secs(300),
            mode: PlannerMode::default(),
            anytime: None,
            objective: None,
        }
    }
}

/// Re-solves of the numeric encoding with a tightened budget after a plan at the rounding edge, at most.
const TIGHTENINGS: u32 = 3;

/// What one solve asked for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Constraint {
    /// Least travel, p_succ not part of the problem.
    CostOnly,
    /// The numeric risk fluent within `bound` = -ln(p_succ), tightened after plans at the rounding edge.
    RiskBudget { bound: f64 },
    /// The classical budget of whole units of risk, or cpsat's fine one.
    RiskUnits(Units),
    /// The routing relaxation with the `tried` routings found before forbidden: the proof's
    /// enumeration (its proven bound is the least travel of every routing not yet tried; an infeasible
    /// answer, that none is left).
    OtherRouting { budget: Option<Units>, tried: usize },
}

impl Constraint {
    /// What the solve is for, in words (its progress line).
    fn purpose(&self, objective: Objective) -> String {
        let budget = |b: &Option<Units>| match b {
            None => String::new(),
            Some(u) => format!(", p_succ's budget rounded {}", rounding(u.rounding)),
        };
        match self {
            Constraint::CostOnly if objective.is_travel() => "least travel, cost only".into(),
            Constraint::CostOnly => format!("least {objective}, p_succ aside"),
            Constraint::RiskBudget { bound } => format!("least {objective} within the risk budget {bound}"),
            Constraint::RiskUnits(u) => {
                format!("least {objective} within p_succ's budget rounded {}", rounding(u.rounding))
            }
            Constraint::OtherRouting { budget: b, tried } => {
                format!("the best routing other than the {tried} tried, for the proof{}", budget(b))
            }
        }
    }
}

fn rounding(r: Rounding) -> &'static str {
    match r {
        Rounding::Down => "down (a relaxation)",
        Rounding::Up => "up (every plan within it reaches p_succ)",
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveOutcome {
    Solved,
    /// The engine proved that the problem has no solution.
    Infeasible,
    TimedOut,
}

/// One solve, for run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    pub engine: Engine,
    pub encoding: Encoding,
    pub constraint: Constraint,
    pub outcome: SolveOutcome,
    /// Why this engine was asked, where it was not the one configured (a fallback).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub solve_seconds: f64,
    pub overhead_seconds: f64,
    /// The solution's travel (a routing's in the mission's distance), where one was found.
    pub travel: Option<f64>,
    pub best_probability_of_success: Option<f64>,
    pub proven_optimal: bool,
    pub engine_peak_kb: u64,
}

/// One realisation of a routing under occupancy (cpsat), for run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealisationRecord {
    /// The solve (its place in `solves`) whose routes these are; none for routes of the local search.
    pub solve: Option<usize>,
    /// The routes' own travel, without occupancy.
    pub routes_travel: f64,
    /// The plan found, and by which search.
    pub travel: Option<f64>,
    pub method: Option<Method>,
    /// No plan of these routes travels less (None: no plan does them at all).
    pub least: Option<f64>,
    pub settled: Settled,
    /// Joint states the exhaustive search kept.
    pub states: usize,
    pub seconds: f64,
    /// The plan's allocation reaches p_succ at its largest bounds (a plan that does not is not kept).
    pub reaches_p_succ: bool,
}

/// The plan S2 keeps and what is known of it.
#[derive(Debug, Clone)]
pub struct KeptPlan {
    pub plan: Plan,
    pub engine: Engine,
    pub travel: f64,
    /// What the plan is optimised for, and its value (the travel, for travel).
    pub objective: Objective,
    pub value: f64,
    /// The largest proven lower bound on the objective of any plan that meets the mode's requirement.
    pub lower_bound: f64,
    /// How far the travel may be above an optimum it is proven equal to, where distances were rounded.
    pub tolerance: f64,
    pub solves: Vec<SolveRecord>,
    pub realisations: Vec<RealisationRecord>,
    /// Every routing of the relaxation up to this travel was tried (cpsat's proof).
    pub enumerated_to: Option<f64>,
    pub scaling: Option<Scaling>,
    /// What the plan solved.
    problem: Problem,
}

impl KeptPlan {
    /// The files of the plan, by name: what it solved (domain.pddl and problem.pddl, or routing.json),
    /// plan.txt and plan.json.
    pub fn files(&self) -> Result<Vec<(&'static str, String)>> {
        let mut files = match &self.problem {
            Problem::Pddl(pddl) => vec![("domain.pddl", pddl.domain.clone()), ("problem.pddl", pddl.problem.clone())],
            Problem::Routing(problem) => vec![("routing.json", to_json(&problem.request)?)],
        };
        files.push(("plan.txt", self.plan.to_text()));
        files.push(("plan.json", to_json(&self.plan)?));
        Ok(files)
    }

    pub fn proven_optimal(&self) -> bool {
        proven(self.value, self.lower_bound, self.tolerance)
    }

    fn solve_seconds(&self) -> f64 {
        self.solves.iter().map(|s| s.solve_seconds).sum()
    }

    fn overhead_seconds(&self) -> f64 {
        self.solves.iter().map(|s| s.overhead_seconds).sum()
    }

    /// run.json's record of S2.
    pub fn record(&self) -> PlannerRecord {
        let gap = (self.value - self.lower_bound).max(0.0);
        PlannerRecord {
            engine: self.engine,
            proven_optimal: self.proven_optimal(),
            travel: self.travel,
            objective: self.objective,
            value: (!self.objective.is_travel()).then_some(self.value),
            // 0.0, never -0.0, where every distance is 0.
            lower_bound: self.lower_bound + 0.0,
            gap: gap + 0.0,
            relative_gap: (self.lower_bound > 0.0).then(|| gap / self.lower_bound),
            tolerance: self.tolerance,
            scaling: self.scaling,
            enumerated_to: self.enumerated_to,
            solve_seconds: self.solve_seconds(),
            overhead_seconds: self.overhead_seconds(),
            solves: self.solves.clone(),
            realisations: self.realisations.clone(),
        }
    }
}

/// A value equal to a lower bound, up to the rounding of floating point and of distances.
fn proven(value: f64, lower_bound: f64, tolerance: f64) -> bool {
    value <= lower_bound * (1.0 + 1e-12) + 1e-12 + tolerance
}

/// S2 in run.json: the engine that made the plan kept, what is proven of it, and every solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerRecord {
    pub engine: Engine,
    pub proven_optimal: bool,
    pub travel: f64,
    /// The objective S2 minimised; with `cost`, `value` is the plan's (travel plus its assignments'
    /// expected costs) and `lower_bound`, `gap`, the solves' `travel` and `enumerated_to` are of it.
    #[serde(default, skip_serializing_if = "Objective::is_travel")]
    pub objective: Objective,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    pub lower_bound: f64,
    pub gap: f64,
    /// gap / lower_bound, where the bound is positive.
    pub relative_gap: Option<f64>,
    /// How far the travel may be above the optimum when proven, for distances rounded to whole units.
    pub tolerance: f64,
    /// How cpsat made distances whole.
    pub scaling: Option<Scaling>,
    /// cpsat's proof: every routing of the relaxation up to this travel was tried.
    pub enumerated_to: Option<f64>,
    /// The engines' own solve time, over every solve.
    pub solve_seconds: f64,
    /// The worker's start, parsing and pipes, over every solve.
    pub overhead_seconds: f64,
    pub solves: Vec<SolveRecord>,
    pub realisations: Vec<RealisationRecord>,
}

/// One planning of a mission: its solves share the deadline and the solver.
struct Procedure<'a> {
    mission: &'a Mission,
    solver: &'a mut dyn Solver,
    stages: &'a mut Stages,
    progress: Progress,
    solves: Vec<SolveRecord>,
    realisations: Vec<RealisationRecord>,
    enumerated_to: Option<f64>,
    scaling: Option<Scaling>,
    tolerance: f64,
    /// Proven lower bounds found on the way.
    lower_bound: f64,
    deadline: Deadline,
    /// The time all solves share, named in a time-out.
    allowed: Duration,
    /// An anytime budget: cpsat goes on improving its plan until then.
    anytime: bool,
    /// Why the next solve is asked of another engine than the one configured.
    reason: Option<String>,
    mode: PlannerMode,
}

/// A solved plan, the problem it solves, and whether it meets p_succ by the closed form.
struct Candidate {
    plan: Plan,
    engine: Engine,
    problem: Problem,
    travel: f64,
    /// The objective's value (the travel, for travel: the PDDL engines plan nothing else).
    value: f64,
    reaches: bool,
}

/// What a kept plan solved, written beside it.
#[derive(Debug, Clone)]
enum Problem {
    Pddl(Pddl),
    Routing(Box<RoutingProblem>),
}

impl Procedure<'_> {
    fn time_left(&self, engine: Engine) -> Result<Duration> {
        let left = self.deadline.left();
        if left.is_zero() { Err(self.timed_out(engine)) } else { Ok(left) }
    }

    /// The solve's line on stderr, sent once S2 has started.
    fn announcement(&self, engine: Engine, constraint: &Constraint) -> Event {
        let why = self.reason.as_ref().map_or(String::new(), |r| format!(" ({r})"));
        Event::Detail(format!("{engine}: {}{why}", constraint.purpose(self.mission.requirements.objective)))
    }

    fn failed_solve(&mut self, engine: Engine, constraint: Constraint, error: &Error, seconds: f64) {
        let outcome = match error {
            Error::Unsolvable { .. } => SolveOutcome::Infeasible,
            Error::Timeout { .. } => SolveOutcome::TimedOut,
            _ => return,
        };
        self.solves.push(SolveRecord {
            engine,
            encoding: engine.encoding(),
            constraint,
            outcome,
            reason: self.reason.clone(),
            solve_seconds: seconds,
            overhead_seconds: 0.0,
            travel: None,
            best_probability_of_success: None,
            proven_optimal: false,
            engine_peak_kb: 0,
        });
    }

    fn solve(&mut self, engine: Engine, constraint: Constraint) -> Result<Candidate> {
        let left = self.time_left(engine)?;
        let mission = self.mission;
        let pddl = self.stages.time(Stage::S1, || match (engine.encoding(), constraint) {
            (Encoding::Numeric, Constraint::RiskBudget { bound }) => {
                crate::pddl::render_pddl_with(mission, Some(&RiskBudget { bound }))
            }
            (Encoding::Classical, Constraint::RiskUnits(units)) => render_classical(mission, Some(units)),
            _ => engine.cost_only_pddl(mission),
        })?;
        let (line, progress) = (self.announcement(engine, &constraint), self.progress.clone());
        let solver = &mut *self.solver;
        let started = Timer::start(self.deadline.clock());
        let solution = match self.stages.time(Stage::S2, || {
            progress.send(line);
            solver.solve_pddl(&pddl, engine, left)
        }) {
            Ok(s) => s,
            Err(e) => {
                self.failed_solve(engine, constraint, &e, started.seconds());
                return Err(match e {
                    Error::Timeout { .. } => self.timed_out(engine),
                    e => e,
                });
            }
        };
        replayed(mission, &solution.plan)?;
        let travel = solution.plan.travel(mission);
        let best = psucc::probability_of(mission, solution.plan.tasks());
        // A tightened budget restricts the problem, so only the untightened one bounds travel below.
        let relaxation = match constraint {
            Constraint::CostOnly => true,
            Constraint::RiskUnits(units) => units.rounding == Rounding::Down,
            Constraint::RiskBudget { bound } => bound >= RiskBudget::new(mission).bound,
            Constraint::OtherRouting { .. } => false,
        };
        if solution.proven_optimal && relaxation {
            self.lower_bound = self.lower_bound.max(travel);
        }
        self.solves.push(SolveRecord {
            engine,
            encoding: engine.encoding(),
            constraint,
            outcome: SolveOutcome::Solved,
            reason: self.reason.clone(),
            solve_seconds: solution.solve_seconds,
            overhead_seconds: solution.overhead_seconds,
            travel: Some(travel),
            best_probability_of_success: Some(best),
            proven_optimal: solution.proven_optimal,
            engine_peak_kb: solution.engine_peak_kb,
        });
        let reaches = best >= mission.requirements.mission_probability_of_success;
        Ok(Candidate { plan: solution.plan, engine, problem: Problem::Pddl(pddl), travel, value: travel, reaches })
    }

    /// One solve of a routing problem; a relaxation's proven bound (cost-only or rounded down, nothing
    /// forbidden) bounds the least travel below. The routes and the solve's place in `solves`.
    fn route(&mut self, problem: &RoutingProblem, constraint: Constraint) -> Result<(Routes, usize)> {
        let left = self.time_left(Engine::Cpsat)?;
        let (line, progress) = (self.announcement(Engine::Cpsat, &constraint), self.progress.clone());
        let (mission, solver) = (self.mission, &mut *self.solver);
        let started = Timer::start(self.deadline.clock());
        let routed = match self.stages.time(Stage::S2, || {
            progress.send(line);
            solver.solve_routing(problem, mission, left)
        }) {
            Ok(r) => r,
            Err(e) => {
                self.failed_solve(Engine::Cpsat, constraint, &e, started.seconds());
                return Err(match e {
                    Error::Timeout { .. } => self.timed_out(Engine::Cpsat),
                    e => e,
                });
            }
        };
        let routes = routed.routes;
        let relaxation = match constraint {
            Constraint::CostOnly => true,
            Constraint::RiskUnits(units) => units.rounding == Rounding::Down,
            Constraint::RiskBudget { .. } | Constraint::OtherRouting { .. } => false,
        };
        // A relaxation of another objective (the makespan's look at the least travel's) bounds nothing here.
        if relaxation && problem.objective == mission.requirements.objective {
            self.lower_bound = self.lower_bound.max(routes.bound);
        }
        self.solves.push(SolveRecord {
            engine: Engine::Cpsat,
            encoding: Encoding::Routing,
            constraint,
            outcome: SolveOutcome::Solved,
            reason: None,
            solve_seconds: routed.solve_seconds,
            overhead_seconds: routed.overhead_seconds,
            travel: Some(routes.travel),
            best_probability_of_success: Some(psucc::probability_of(mission, routes.tasks())),
            proven_optimal: routes.optimal,
            engine_peak_kb: routed.engine_peak_kb,
        });
        Ok((routes, self.solves.len() - 1))
    }

    fn timed_out(&self, engine: Engine) -> Error {
        Error::Timeout { what: format!("the planner {engine}"), seconds: self.allowed.as_secs_f64() }
    }

    /// The engine's procedure for the mode (see the module's comment).
    fn run_engine(&mut self, engine: Engine, mode: PlannerMode) -> Result<Candidate> {
        if engine == Engine::Cpsat {
            return self.routing(mode);
        }
        let first = self.solve(engine, Constraint::CostOnly)?;
        if mode == PlannerMode::Paper || first.reaches {
            return Ok(first);
        }
        if engine.encoding() == Encoding::Classical {
            let relaxed =
                self.solve(engine, Constraint::RiskUnits(Units::for_mission(self.mission, Rounding::Down)))?;
            if relaxed.reaches {
                return Ok(relaxed);
            }
            let up = Constraint::RiskUnits(Units::for_mission(self.mission, Rounding::Up));
            let mut conservative = match self.solve(engine, up) {
                Ok(c) if c.reaches => Some(c),
                Ok(_) | Err(Error::Unsolvable { .. }) => None,
                Err(e) => return Err(e),
            };
            let proven = self.lower_bound;
            if let Some(c) = conservative.take_if(|c| c.value <= proven) {
                return Ok(c);
            }
            // The exact budget closes the gap if ENHSP-opt can in the time left; else the conservative
            // plan stands, with its gap.
            self.reason = Some("the exact risk budget, to close the rounded budgets' gap".into());
            let exact = self.risk_budget(Engine::EnhspOpt);
            self.reason = None;
            return match (exact, conservative) {
                (Ok(exact), Some(c)) => Ok(if c.value <= exact.value { c } else { exact }),
                (Ok(exact), None) => Ok(exact),
                (Err(Error::Timeout { .. }), Some(c)) => Ok(c),
                (Err(e), _) => Err(e),
            };
        }
        self.risk_budget(engine)
    }

    /// The numeric risk budget, tightened after plans at the rounding edge.
    fn risk_budget(&mut self, engine: Engine) -> Result<Candidate> {
        let budget = RiskBudget::new(self.mission);
        for k in 0..=TIGHTENINGS {
            let bound = budget.tightened(self.mission, k).bound;
            let c = self.solve(engine, Constraint::RiskBudget { bound })?;
            if c.reaches {
                return Ok(c);
            }
        }
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let best = self.solves.last().and_then(|s| s.best_probability_of_success).unwrap_or(0.0);
        Err(Error::Planner(format!(
            "the plan within risk {} has best P = {best:.17} < {p_succ}",
            budget.tightened(self.mission, TIGHTENINGS).bound
        )))
    }

    /// A quick satisficing plan, then the engine's procedure in the time left. cpsat is anytime itself.
    fn anytime(&mut self, engine: Engine, mode: PlannerMode, budget: Duration) -> Result<Candidate> {
        if engine == Engine::Cpsat {
            return self.run_engine(engine, mode);
        }
        let end = self.deadline.clone();
        self.deadline = self.deadline.within(budget / 2);
        // The quick plan is a head start: whatever stops it, the engine's own procedure decides.
        self.reason = Some("a quick plan first (anytime)".into());
        let quick = self.run_engine(Engine::Enhsp, mode).ok();
        self.reason = None;
        self.deadline = end;
        if engine == Engine::Enhsp {
            return quick.ok_or_else(|| self.timed_out(engine));
        }
        match (self.run_engine(engine, mode), quick) {
            (Ok(best), Some(quick)) if quick.value < best.value => Ok(quick),
            (Ok(best), _) => Ok(best),
            (Err(Error::Timeout { .. }), Some(quick)) => Ok(quick),
            (Err(e), _) => Err(e),
        }
    }
}

/// In psucc mode, exit 5 (NoFeasible) when no allocation can make the mission reach p_succ, with the
/// best reachable P; callers check this before S1, so that such a mission is never planned.
pub fn check_reachable(mission: &Mission, config: &PlannerConfig) -> Result<()> {
    match config.mode {
        PlannerMode::Paper => Ok(()),
        PlannerMode::Psucc => psucc::check_reachable(mission),
    }
}

/// S1-S2: the plan kept (every plan is replayed against the mission before anything trusts it), or why
/// none, and the engines' logs (also when no plan is found). Nothing is written: [`KeptPlan::files`]
/// are the files of the plan. Callers check p_succ's reachability first (exit 5 with the best P, before
/// S1).
pub fn plan_mission(
    mission: &Mission,
    config: &PlannerConfig,
    solver: &mut dyn Solver,
    stages: &mut Stages,
) -> (Result<KeptPlan>, String) {
    let objective = config.objective.unwrap_or(mission.requirements.objective);
    let chosen;
    let mission = if objective == mission.requirements.objective {
        mission
    } else {
        let mut m = mission.clone();
        m.requirements.objective = objective;
        chosen = m;
        &chosen
    };
    let allowed = config.anytime.unwrap_or(config.timeout);
    let engine = config.engine.resolve();
    if config.mode == PlannerMode::Paper && !objective.is_travel() {
        let why = "the paper's planning (--planner-mode paper) minimises travel";
        let e = Error::setting(crate::error::Setting::Objective, Some(&objective.to_string()), why).instead("travel");
        return (Err(e), String::new());
    }
    if let Err(e) = engine.admits(mission) {
        return (Err(e), String::new());
    }
    let deadline = Deadline::after(stages.clock(), allowed);
    let mut planning = Procedure {
        mission,
        solver,
        progress: stages.progress().clone(),
        stages,
        solves: Vec::new(),
        realisations: Vec::new(),
        enumerated_to: None,
        scaling: None,
        tolerance: 0.0,
        lower_bound: match objective {
            Objective::Makespan => cpsat::least_makespan(mission),
            _ => bound::travel_lower_bound(mission, &Graph::new(mission)) + objective.least_assignments(mission),
        },
        deadline,
        allowed,
        anytime: config.anytime.is_some(),
        reason: None,
        mode: config.mode,
    };
    let kept = match config.anytime {
        Some(budget) => planning.anytime(engine, config.mode, budget),
        None => planning.run_engine(engine, config.mode),
    };
    let log = planning.solver.take_log();
    let planned = kept.map(|kept| KeptPlan {
        // A plan by another engine keeps its own proof; the tolerance is cpsat's rounding.
        tolerance: if kept.engine == Engine::Cpsat { planning.tolerance } else { 0.0 },
        plan: kept.plan,
        engine: kept.engine,
        travel: kept.travel,
        objective: mission.requirements.objective,
        value: kept.value,
        lower_bound: planning.lower_bound,
        solves: planning.solves,
        realisations: planning.realisations,
        enumerated_to: planning.enumerated_to,
        scaling: planning.scaling,
        problem: kept.problem,
    });
    (planned, log)
}

/// The plan, checked against C1-C5 before anything trusts it.
fn replayed(mission: &Mission, plan: &Plan) -> Result<()> {
    plan.replay(mission)
        .map_err(|e| Error::Planner(format!("the planner's plan breaks the mission's constraints: {e}")))
}

#[cfg(test)]
mod tests;
