//! S1-S2 as a procedure: which encodings to solve, in what order, and what the plan kept proves: the
//! paper's one cost-only solve; p_succ-aware (cost-only first, then the risk budget: numeric, tightened
//! after a plan at the rounding edge; classical, in units rounded down then up); cpsat's routing
//! relaxation, realised under occupancy, with its proof past the relaxation or its fallback; anytime.
//! The README's "Planning that knows p_succ" and "The planner portfolio" say why each step is sound,
//! once; `procedure/tests.rs` pins each step with a scripted solver.
//!
//! A plan is proven optimal when its travel equals a proven lower bound: an optimal engine's least
//! travel on the cost-only problem or on a relaxation, the proof of `routing`, or the admissible bound
//! of bound.rs.

use super::graph::Graph;
use super::realise::{Blocked, realise};
use super::routing::{Routes, RoutingProblem};
use super::{Encoding, Engine, PlannerMode, Solver, bound};
use crate::error::{Error, Result};
use crate::output::to_json;
use crate::pddl::Pddl;
use crate::pddl::classical::{Rounding, Units, render_classical};
use crate::plan::Plan;
use crate::spec::Mission;
use crate::spec::psucc::{self, RiskBudget};
use crate::stages::{Stage, Stages};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// How S1-S2 run.
#[derive(Debug, Clone)]
pub struct PlannerConfig {
    pub engine: Engine,
    /// Seconds all solves of one planning may take together.
    pub timeout: Duration,
    pub mode: PlannerMode,
    /// Anytime: the best plan found within this many seconds, proven optimal or with its gap.
    pub anytime: Option<Duration>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            engine: Engine::default(),
            timeout: Duration::from_secs(300),
            mode: PlannerMode::default(),
            anytime: None,
        }
    }
}

/// Re-solves of the numeric encoding with a tightened budget after a plan at the rounding edge, at most.
const TIGHTENINGS: u32 = 3;

/// Other optima of the routing relaxation asked for when one is not realised under occupancy.
const OTHER_OPTIMA: usize = 16;

/// The most tasks of a mission on which cpsat falls back to symk-opt when occupancy costs travel:
/// past it SymK's search does not finish in minutes (README, Planners), so the gap is stated instead.
const SYMK_FALLBACK_TASKS: usize = 12;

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
    /// The routing relaxation asked for an optimum other than those found before (as good, at most).
    OtherOptimum(Units),
    /// The routing problem with distinct ends (no two agents staying on one location): not a relaxation.
    DistinctEnds(Units),
}

/// One solve, for run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    pub engine: Engine,
    pub encoding: Encoding,
    pub constraint: Constraint,
    pub solve_seconds: f64,
    pub overhead_seconds: f64,
    pub travel: f64,
    pub best_probability_of_success: f64,
    pub proven_optimal: bool,
    pub engine_peak_kb: u64,
}

/// The plan S2 keeps and what is known of it.
#[derive(Debug, Clone)]
pub struct KeptPlan {
    pub plan: Plan,
    pub engine: Engine,
    pub travel: f64,
    /// The largest proven lower bound on the travel of any plan that meets the mode's requirement.
    pub lower_bound: f64,
    pub solves: Vec<SolveRecord>,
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
        self.travel <= self.lower_bound * (1.0 + 1e-12) + 1e-12
    }

    fn solve_seconds(&self) -> f64 {
        self.solves.iter().map(|s| s.solve_seconds).sum()
    }

    fn overhead_seconds(&self) -> f64 {
        self.solves.iter().map(|s| s.overhead_seconds).sum()
    }

    /// run.json's record of S2.
    pub fn record(&self) -> PlannerRecord {
        PlannerRecord {
            engine: self.engine,
            proven_optimal: self.proven_optimal(),
            travel: self.travel,
            lower_bound: self.lower_bound,
            gap: self.travel - self.lower_bound,
            solve_seconds: self.solve_seconds(),
            overhead_seconds: self.overhead_seconds(),
            solves: self.solves.clone(),
        }
    }
}

/// S2 in run.json: the engine that made the plan kept, what is proven of it, and every solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerRecord {
    pub engine: Engine,
    pub proven_optimal: bool,
    pub travel: f64,
    pub lower_bound: f64,
    pub gap: f64,
    /// The engines' own solve time, over every solve.
    pub solve_seconds: f64,
    /// The worker's start, parsing and pipes, over every solve.
    pub overhead_seconds: f64,
    pub solves: Vec<SolveRecord>,
}

/// One planning of a mission: its solves share the deadline and the solver.
struct Procedure<'a> {
    mission: &'a Mission,
    solver: &'a mut dyn Solver,
    stages: &'a mut Stages,
    solves: Vec<SolveRecord>,
    /// Proven lower bounds found on the way.
    lower_bound: f64,
    deadline: Instant,
    /// The time all solves share, named in a time-out.
    allowed: Duration,
}

/// A solved plan, the problem it solves, and whether it meets p_succ by the closed form.
struct Candidate {
    plan: Plan,
    engine: Engine,
    problem: Problem,
    travel: f64,
    reaches: bool,
}

/// What a kept plan solved, written beside it.
#[derive(Debug, Clone)]
enum Problem {
    Pddl(Pddl),
    Routing(Box<RoutingProblem>),
}

impl Procedure<'_> {
    fn solve(&mut self, engine: Engine, constraint: Constraint) -> Result<Candidate> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(self.timed_out(engine));
        }
        let mission = self.mission;
        let pddl = self.stages.time(Stage::S1, || match (engine.encoding(), constraint) {
            (Encoding::Numeric, Constraint::RiskBudget { bound }) => {
                crate::pddl::render_pddl_with(mission, Some(&RiskBudget { bound }))
            }
            (Encoding::Classical, Constraint::RiskUnits(units)) => render_classical(mission, Some(units)),
            _ => engine.cost_only_pddl(mission),
        })?;
        let solver = &mut *self.solver;
        let solution = self.stages.time(Stage::S2, || solver.solve_pddl(&pddl, engine, left)).map_err(|e| match e {
            Error::Timeout { .. } => self.timed_out(engine),
            e => e,
        })?;
        replayed(mission, &solution.plan)?;
        let travel = solution.plan.travel(mission);
        let best = psucc::probability_of(mission, solution.plan.tasks());
        // A tightened budget restricts the problem, so only the untightened one bounds travel below.
        let relaxation = match constraint {
            Constraint::CostOnly => true,
            Constraint::RiskUnits(units) => units.rounding == Rounding::Down,
            Constraint::RiskBudget { bound } => bound >= RiskBudget::new(mission).bound,
            Constraint::OtherOptimum(_) | Constraint::DistinctEnds(_) => false,
        };
        if solution.proven_optimal && relaxation {
            self.lower_bound = self.lower_bound.max(travel);
        }
        self.solves.push(SolveRecord {
            engine,
            encoding: engine.encoding(),
            constraint,
            solve_seconds: solution.solve_seconds,
            overhead_seconds: solution.overhead_seconds,
            travel,
            best_probability_of_success: best,
            proven_optimal: solution.proven_optimal,
            engine_peak_kb: solution.engine_peak_kb,
        });
        let reaches = best >= mission.requirements.mission_probability_of_success;
        Ok(Candidate { plan: solution.plan, engine, problem: Problem::Pddl(pddl), travel, reaches })
    }

    /// One solve of the routing relaxation; a relaxation's bound (cost-only or rounded down) bounds the
    /// least travel below.
    fn route(&mut self, problem: &RoutingProblem, constraint: Constraint) -> Result<Routes> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(self.timed_out(Engine::Cpsat));
        }
        let (mission, solver) = (self.mission, &mut *self.solver);
        let routed =
            self.stages.time(Stage::S2, || solver.solve_routing(problem, mission, left)).map_err(|e| match e {
                Error::Timeout { .. } => self.timed_out(Engine::Cpsat),
                e => e,
            })?;
        let mut routes = routed.routes;
        let units = (routes.travel * problem.scale as f64).round() as u64;
        if problem.max_travel_proven && problem.request.max_travel.is_some_and(|m| units <= m) {
            routes.optimal = true;
        }
        let relaxation = match constraint {
            Constraint::CostOnly => true,
            Constraint::RiskUnits(units) => units.rounding == Rounding::Down,
            Constraint::RiskBudget { .. } | Constraint::OtherOptimum(_) | Constraint::DistinctEnds(_) => false,
        };
        if relaxation {
            self.lower_bound = self.lower_bound.max(routes.bound);
        }
        self.solves.push(SolveRecord {
            engine: Engine::Cpsat,
            encoding: Encoding::Routing,
            constraint,
            solve_seconds: routed.solve_seconds,
            overhead_seconds: routed.overhead_seconds,
            travel: routes.travel,
            best_probability_of_success: psucc::probability_of(mission, routes.tasks()),
            proven_optimal: routes.optimal,
            engine_peak_kb: routed.engine_peak_kb,
        });
        Ok(routes)
    }

    /// The routing procedure of cpsat (see the module's comment).
    fn routing(&mut self, mode: PlannerMode) -> Result<Candidate> {
        let mission = self.mission;
        let p_succ = mission.requirements.mission_probability_of_success;
        let graph = Graph::new(mission)?;
        let reaches = |routes: &Routes| psucc::probability_of(mission, routes.tasks()) >= p_succ;
        let mut units = RoutingProblem::units(Rounding::Down);
        let budget = |units| if mode == PlannerMode::Paper { None } else { Some(units) };
        let constraint = |units| budget(units).map_or(Constraint::CostOnly, Constraint::RiskUnits);
        let mut problem = RoutingProblem::new(mission, &graph, budget(units))?;
        let mut routes = self.route(&problem, constraint(units))?;
        let relaxed = routes.travel;
        if mode == PlannerMode::Psucc && !reaches(&routes) {
            units = RoutingProblem::units(Rounding::Up);
            problem = RoutingProblem::new(mission, &graph, Some(units))?;
            routes = self.route(&problem, Constraint::RiskUnits(units))?;
        }
        // The travel of the first routes: a plan that realises it is kept at once (proven, or with the
        // rounding's gap); one that travels more is an incumbent.
        let target = routes.travel * (1.0 + 1e-12);
        // The same travel in the problem's integer units: the other routes asked for travel no more.
        let within = (routes.travel * problem.scale as f64).round() as u64;
        let within_proven = routes.optimal;
        let mut incumbent: Option<(Plan, RoutingProblem)> = None;
        let mut first_arcs = Vec::new();
        let mut blocked: Option<Blocked> = None;
        // Whether every routes tried so far is a relaxation's solution that no plan does at its travel,
        // and the least travel (in the problem's integer units) among them.
        let mut exhausted = units.rounding == Rounding::Down;
        let mut least_tried = u64::MAX;
        let mut enumerated = false;
        for other in 0..=OTHER_OPTIMA {
            let realised = realise(mission, &graph, &routes);
            exhausted &= realised.exhausted;
            least_tried = least_tried.min((routes.travel * problem.scale as f64).round() as u64);
            match realised.plan {
                // Routes of the budget rounded down may miss p_succ: such a plan is not kept, and the
                // routes' arcs with another allocation might have been.
                Ok(_) if mode == PlannerMode::Psucc && !reaches(&routes) => exhausted = false,
                Ok(plan) => {
                    replayed(mission, &plan)?;
                    let travel = plan.travel(mission);
                    if travel <= target {
                        return Ok(self.routed(plan, problem));
                    }
                    if incumbent.as_ref().is_none_or(|(p, _)| travel < p.travel(mission)) {
                        incumbent = Some((plan, problem.clone()));
                    }
                }
                Err(b) => blocked = Some(b),
            }
            // Routes whose ends occupancy allows, then other optima of those, may realise the travel;
            // where those with distinct ends travel more, other optima of the relaxation.
            let constraint = if other == 0 {
                first_arcs = routes.arcs.clone();
                problem.request.distinct_ends = true;
                Constraint::DistinctEnds(units)
            } else if other == OTHER_OPTIMA {
                break;
            } else if routes.optimal && routes.travel <= target {
                problem.request.forbid.push(routes.arcs.clone());
                problem.request.max_travel = Some(within);
                problem.max_travel_proven = within_proven;
                Constraint::OtherOptimum(units)
            } else if problem.request.distinct_ends {
                Self::relax_ends(&mut problem, &mut first_arcs, within, within_proven);
                Constraint::OtherOptimum(units)
            } else {
                break;
            };
            let mut answer = self.route(&problem, constraint);
            if matches!(answer, Err(Error::Unsolvable { .. })) && problem.request.distinct_ends {
                // No more routes with distinct ends at this travel: other optima of the relaxation.
                Self::relax_ends(&mut problem, &mut first_arcs, within, within_proven);
                answer = self.route(&problem, Constraint::OtherOptimum(units));
            }
            match answer {
                Ok(r) => routes = r,
                Err(Error::Unsolvable { .. }) => {
                    // The relaxation (distinct ends were relaxed above) has no solution within
                    // `within` but those tried.
                    enumerated = true;
                    break;
                }
                Err(Error::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        if exhausted && enumerated {
            // Every plan's routes are a solution of the relaxation: one tried, which no plan does at its
            // travel, so a plan of them travels one integer unit more at least; or another, which
            // travels more than `within` (no less than the least tried, which is within at most).
            let proven = (least_tried + 1) as f64 / problem.scale as f64;
            self.lower_bound = self.lower_bound.max(proven);
        }
        let mut detoured = incumbent.map(|(plan, problem)| self.routed(plan, problem));
        if let Some(proven) = detoured.take_if(|d| d.travel <= self.lower_bound * (1.0 + 1e-12)) {
            return Ok(proven);
        }
        if mission.tasks.len() > SYMK_FALLBACK_TASKS {
            return detoured.ok_or_else(|| {
                Error::Planner(format!(
                    "the least travel without the one-agent-per-location rule is {relaxed}, but no order of the \
                     routes keeps it: {}; the mission has more than {SYMK_FALLBACK_TASKS} tasks, past symk-opt's \
                     reach",
                    blocked.map_or_else(|| "no route realised".to_string(), |b| b.to_string())
                ))
            });
        }
        match (self.run_engine(Engine::SymkOpt, mode), detoured) {
            (Ok(exact), Some(d)) => Ok(if d.travel < exact.travel { d } else { exact }),
            (Ok(exact), None) => Ok(exact),
            (Err(Error::Timeout { .. }), Some(d)) => Ok(d),
            (Err(Error::Unsolvable { reason }), None) => Err(Error::Unsolvable {
                reason: format!(
                    "without the one-agent-per-location rule the least travel would be {relaxed}; with it there is \
                     no plan{} ({reason})",
                    blocked.map_or_else(String::new, |b| format!(": {b}"))
                ),
            }),
            (Err(e), _) => Err(e),
        }
    }

    /// From routes with distinct ends back to the relaxation's other optima within `within`, the
    /// relaxation's own first routes forbidden too.
    fn relax_ends(
        problem: &mut RoutingProblem,
        first_arcs: &mut Vec<(usize, usize, usize)>,
        within: u64,
        proven: bool,
    ) {
        problem.request.distinct_ends = false;
        problem.request.forbid.push(std::mem::take(first_arcs));
        problem.request.max_travel = Some(within);
        problem.max_travel_proven = proven;
    }

    fn routed(&self, plan: Plan, problem: RoutingProblem) -> Candidate {
        let travel = plan.travel(self.mission);
        let reaches = psucc::probability_of(self.mission, plan.tasks())
            >= self.mission.requirements.mission_probability_of_success;
        Candidate { plan, engine: Engine::Cpsat, problem: Problem::Routing(Box::new(problem)), travel, reaches }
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
            if let Some(c) = conservative.take_if(|c| c.travel <= proven) {
                return Ok(c);
            }
            // The exact budget closes the gap if ENHSP-opt can in the time left; else the conservative
            // plan stands, with its gap.
            return match (self.risk_budget(Engine::EnhspOpt), conservative) {
                (Ok(exact), Some(c)) => Ok(if c.travel <= exact.travel { c } else { exact }),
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
        let best = self.solves.last().map_or(0.0, |s| s.best_probability_of_success);
        Err(Error::Planner(format!(
            "the plan within risk {} has best P = {best:.17} < {p_succ}",
            budget.tightened(self.mission, TIGHTENINGS).bound
        )))
    }

    /// A quick satisficing plan, then the engine's procedure in the time left.
    fn anytime(&mut self, engine: Engine, mode: PlannerMode, budget: Duration) -> Result<Candidate> {
        if engine == Engine::Cpsat {
            return self.run_engine(engine, mode);
        }
        let end = self.deadline;
        self.deadline = Instant::now() + budget / 2;
        // The quick plan is a head start: whatever stops it, the engine's own procedure decides.
        let quick = self.run_engine(Engine::Enhsp, mode).ok();
        self.deadline = end;
        if engine == Engine::Enhsp {
            return quick.ok_or_else(|| self.timed_out(engine));
        }
        match (self.run_engine(engine, mode), quick) {
            (Ok(best), Some(quick)) if quick.travel < best.travel => Ok(quick),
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
    let allowed = config.anytime.unwrap_or(config.timeout);
    let mut planning = Procedure {
        mission,
        solver,
        stages,
        solves: Vec::new(),
        lower_bound: bound::travel_lower_bound(mission),
        deadline: Instant::now() + allowed,
        allowed,
    };
    let engine = config.engine.resolve(mission);
    let kept = match config.anytime {
        Some(budget) => planning.anytime(engine, config.mode, budget),
        None => planning.run_engine(engine, config.mode),
    };
    let log = planning.solver.take_log();
    let planned = kept.map(|kept| KeptPlan {
        plan: kept.plan,
        engine: kept.engine,
        travel: kept.travel,
        lower_bound: planning.lower_bound,
        solves: planning.solves,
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
