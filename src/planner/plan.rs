//! S1-S2 as a procedure: which encodings to solve, in what order, and what the plan kept proves.
//!
//! - Paper mode: one cost-only solve, as the paper.
//! - p_succ mode: the cost-only problem first, since a least-travel plan whose best P (closed form)
//!   reaches p_succ is also least travel among the plans that reach it, and keeping it keeps the paper
//!   mode's choice among equal plans. Else, on the numeric encoding, the risk budget in the PDDL (its plan
//!   checked by the closed form again: the planner sums rounded logarithms, so the budget is tightened
//!   after a plan a few ulps short); on the classical one, the budget in whole units of risk rounded down
//!   (a relaxation: a plan of it that reaches p_succ is least travel) and then up (every plan of it reaches
//!   p_succ), and the numeric budget with enhsp-opt where neither gives a plan that reaches p_succ.
//! - Anytime (a budget of seconds): a quick plan from ENHSP's satisficing search first, then the
//!   engine's own procedure in the time left; the better plan proven is kept, else the quick one with the
//!   gap to the best lower bound known.
//!
//! A plan is proven optimal when its travel equals a proven lower bound: an optimal engine's least
//! travel on the cost-only problem or on a relaxation, or the admissible bound of bound.rs.

use super::{Encoding, Engine, Planner, PlannerMode, Solution, bound};
use crate::error::{Error, Result};
use crate::output::{OutputDir, to_json};
use crate::pddl::Pddl;
use crate::pddl::classical::{Rounding, Units, render_classical};
use crate::plan::Plan;
use crate::spec::Mission;
use crate::spec::psucc::{self, Budget};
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
    pub budget: Option<Duration>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            engine: Engine::default(),
            timeout: Duration::from_secs(300),
            mode: PlannerMode::default(),
            budget: None,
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
    /// The classical budget of whole units of risk.
    RiskUnits(Units),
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
pub struct Planned {
    pub plan: Plan,
    pub engine: Engine,
    pub travel: f64,
    /// The largest proven lower bound on the travel of any plan that meets the mode's requirement.
    pub lower_bound: f64,
    pub solves: Vec<SolveRecord>,
}

impl Planned {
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

/// One planning of a mission: its solves share the deadline and the worker.
struct Planning<'a> {
    mission: &'a Mission,
    planner: &'a mut Planner,
    dir: &'a OutputDir,
    stages: &'a mut Stages,
    solves: Vec<SolveRecord>,
    /// Proven lower bounds found on the way.
    lower_bound: f64,
    deadline: Instant,
    /// The time all solves share, named in a time-out.
    allowed: Duration,
}

/// A solved plan, the PDDL it solves, and whether it meets p_succ by the closed form.
struct Candidate {
    solution: Solution,
    pddl: Pddl,
    travel: f64,
    reaches: bool,
}

impl Planning<'_> {
    fn solve(&mut self, engine: Engine, constraint: Constraint) -> Result<Candidate> {
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(self.timed_out(engine));
        }
        let mission = self.mission;
        let pddl = self.stages.time(Stage::S1, || match (engine.encoding(), constraint) {
            (Encoding::Numeric, Constraint::RiskBudget { bound }) => {
                crate::pddl::render_pddl_with(mission, Some(&Budget { bound }))
            }
            (Encoding::Classical, Constraint::RiskUnits(units)) => render_classical(mission, Some(units)),
            _ => engine.cost_only_pddl(mission),
        })?;
        let (planner, dir) = (&mut *self.planner, self.dir);
        let solution =
            self.stages.time(Stage::S2, || planner.solve(&pddl, dir.path(), engine, left)).map_err(|e| match e {
                Error::Timeout { .. } => self.timed_out(engine),
                e => e,
            })?;
        solution
            .plan
            .replay(mission)
            .map_err(|e| Error::Planner(format!("the planner's plan breaks the mission's constraints: {e}")))?;
        let travel = solution.plan.travel(mission);
        let best = psucc::probability_of(mission, solution.plan.tasks());
        // A tightened budget restricts the problem, so only the untightened one bounds travel below.
        let relaxation = match constraint {
            Constraint::CostOnly => true,
            Constraint::RiskUnits(units) => units.rounding == Rounding::Down,
            Constraint::RiskBudget { bound } => bound >= Budget::new(mission).bound,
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
        Ok(Candidate { solution, pddl, travel, reaches })
    }

    fn timed_out(&self, engine: Engine) -> Error {
        Error::Timeout { what: format!("the planner {engine}"), seconds: self.allowed.as_secs_f64() }
    }

    /// The engine's procedure for the mode (see the module's comment).
    fn procedure(&mut self, engine: Engine, mode: PlannerMode) -> Result<Candidate> {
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
        let budget = Budget::new(self.mission);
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
        let end = self.deadline;
        self.deadline = Instant::now() + budget / 2;
        // The quick plan is a head start: whatever stops it, the engine's own procedure decides.
        let quick = self.procedure(Engine::Enhsp, mode).ok();
        self.deadline = end;
        if engine == Engine::Enhsp {
            return quick.ok_or_else(|| self.timed_out(engine));
        }
        match (self.procedure(engine, mode), quick) {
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

/// S1-S2 into `dir`: the PDDL of the plan kept (domain.pddl, problem.pddl), plan.txt and plan.json;
/// every plan is replayed against the mission before anything trusts it. Callers check p_succ's
/// reachability first (exit 5 with the best P, before S1).
pub fn plan_mission(
    mission: &Mission,
    config: &PlannerConfig,
    planner: &mut Planner,
    dir: &OutputDir,
    stages: &mut Stages,
) -> Result<Planned> {
    let allowed = config.budget.unwrap_or(config.timeout);
    let mut planning = Planning {
        mission,
        planner,
        dir,
        stages,
        solves: Vec::new(),
        lower_bound: bound::travel_lower_bound(mission),
        deadline: Instant::now() + allowed,
        allowed,
    };
    let engine = config.engine.resolve(mission);
    let kept = match config.budget {
        Some(budget) => planning.anytime(engine, config.mode, budget)?,
        None => planning.procedure(engine, config.mode)?,
    };
    // Every solve wrote its PDDL there; the files left are the kept plan's.
    dir.write("domain.pddl", &kept.pddl.domain)?;
    dir.write("problem.pddl", &kept.pddl.problem)?;
    dir.write("plan.txt", kept.solution.plan.to_text())?;
    dir.write("plan.json", to_json(&kept.solution.plan)?)?;
    Ok(Planned {
        plan: kept.solution.plan,
        engine: kept.solution.engine,
        travel: kept.travel,
        lower_bound: planning.lower_bound,
        solves: planning.solves,
    })
}
