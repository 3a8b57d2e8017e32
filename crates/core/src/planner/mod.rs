//! S2: engines pinned by name behind one seam (`Solver`): PDDL engines through unified-planning and
//! the relaxed routing model on CP-SAT (routing.rs, realised under occupancy by realise.rs), all in a
//! long-lived Python worker (worker.rs), and the planning procedures over them (procedure.rs): p_succ-aware,
//! anytime.

pub mod bound;
mod procedure;
pub mod realise;
pub mod routing;

pub use procedure::{KeptPlan, PlannerConfig, PlannerRecord, SolveRecord, check_reachable, plan_mission};

use crate::error::{Error, Result};
use crate::mission::Mission;
use crate::pddl::Pddl;
use crate::plan::Plan;
use routing::{Routes, RoutingProblem};
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// What S2 plans for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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

    /// The engine `auto` stands for: CP-SAT, the fastest optimal engine here (see the planner
    /// table of docs/benchmarks.md), which takes any distance (rounded at a stated resolution where not whole).
    pub fn resolve(self) -> Engine {
        match self {
            Engine::Auto => Engine::Cpsat,
            e => e,
        }
    }

    /// Whether the engine can take the mission's numbers; a refusal names the engine that can.
    pub fn admits(self, mission: &Mission) -> Result<()> {
        let objective = mission.requirements.objective;
        let refuse = |why: String| {
            Err(Error::setting(crate::error::Setting::Planner, Some(&self.to_string()), why).instead("cpsat"))
        };
        if !matches!(self, Engine::Auto | Engine::Cpsat) {
            if !objective.is_travel() {
                return refuse(format!(
                    "the PDDL engines minimise travel only; the objective {objective} is planned by cpsat"
                ));
            }
            if mission.limits_work() {
                return refuse("the PDDL engines do not limit an agent's work; max_work is planned by cpsat".into());
            }
            if mission.requirements.nominal_deadline().is_some() {
                return refuse("the PDDL engines do not plan in time; a deadline is planned by cpsat".into());
            }
        }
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
                            crate::mission::symbols::quoted(&p.from),
                            crate::mission::symbols::quoted(&p.to),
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

display_by_serde_name!(PlannerMode, Engine);

#[cfg(test)]
mod tests;
