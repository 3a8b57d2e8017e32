//! S1 for engines without numeric fluents (SymK): classical PDDL with action costs, from
//! templates/classical-*.pddl.j2. Travel becomes integer action costs (the distances scaled by a power
//! of ten, exactly), occupancy the predicate `empty` (counts of agents where a location holds more than
//! one), and p_succ an optional budget of whole units of
//! risk, rounded down (a relaxation: its optimum is a lower bound) or up (every plan within it reaches
//! p_succ).

use super::{DOMAIN_NAME, PathView, Pddl, problem_name};
use crate::error::{Error, Result};
use crate::mission::Mission;
use crate::mission::graph::{Scaling, Unfit};
use crate::mission::psucc::RiskBudget;
use crate::mission::symbols::{Symbols, quoted};
use crate::template::{number, render, value};
use serde::Serialize;

const DOMAIN_TEMPLATE: &str = include_str!("../../../../templates/classical-domain.pddl.j2");
const PROBLEM_TEMPLATE: &str = include_str!("../../../../templates/classical-problem.pddl.j2");

/// The most decimals a distance may have, and the largest scaled distance: SymK adds costs in 32-bit
/// integers, so a plan of 2,000 moves of the largest distance still fits.
const MAX_DECIMALS: usize = 6;
const MAX_SCALED: u64 = 1_000_000;

/// Whether p_succ's units of risk are rounded down or up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Rounding {
    /// A relaxation: every plan reaching p_succ is within the budget, so its optimum bounds travel below.
    Down,
    /// Conservative: every plan within the budget reaches p_succ.
    Up,
}

/// p_succ as `units` whole units of risk, each task's risk rounded as `rounding`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Units {
    pub units: u32,
    pub rounding: Rounding,
}

impl Units {
    /// Enough units that rounding moves a plan's total by at most a sixteenth of the budget per task.
    pub fn for_mission(mission: &Mission, rounding: Rounding) -> Units {
        Units { units: (16 * mission.tasks.len() as u32).clamp(64, 512), rounding }
    }

    /// The units of one (agent, task), None where its risk alone exceeds the budget (or it may not do it).
    pub(crate) fn of(&self, budget: &RiskBudget, mission: &Mission, agent: &str, task: &str) -> Option<u32> {
        let risk = budget.risk(mission, agent, task);
        if risk > budget.bound {
            return None;
        }
        let scaled = risk / budget.bound * f64::from(self.units);
        let units = match self.rounding {
            Rounding::Down => scaled.floor(),
            Rounding::Up => scaled.ceil(),
        };
        (units <= f64::from(self.units)).then_some(units as u32)
    }
}

/// The integer travel costs of the mission's paths: each distance times 10^k, k the fewest decimals
/// that make every distance whole (the mission's exact [`Scaling`]). Distances that need more
/// decimals, or grow too large, cannot be solved exactly by an engine with integer costs.
pub fn integer_costs(mission: &Mission) -> Result<(u64, Vec<u64>)> {
    let unfit = |path: usize, why: String| {
        let p = &mission.paths[path];
        Error::setting(
            crate::error::Setting::Planner,
            None,
            format!(
                "the path {}-{} has distance {}, {why}; symk-opt, whose costs are whole numbers, cannot plan \
                 this mission exactly",
                quoted(&p.from),
                quoted(&p.to),
                number(p.distance)
            ),
        )
        .instead("cpsat")
    };
    let scaling = Scaling::exact(mission, MAX_DECIMALS, MAX_SCALED as f64).map_err(|unfit_by| match unfit_by {
        Unfit::Decimals { path } => unfit(path, format!("more than {MAX_DECIMALS} decimals")),
        Unfit::Units { path, units } => unfit(path, format!("which times {units} exceeds {MAX_SCALED}")),
    })?;
    Ok((scaling.units as u64, mission.paths.iter().map(|p| scaling.cost(p.distance)).collect()))
}

#[derive(Serialize)]
struct Pair<'a> {
    agent: &'a str,
    task: &'a str,
}

#[derive(Serialize)]
struct Step<'a> {
    agent: &'a str,
    task: &'a str,
    from: String,
    to: String,
}

#[derive(Serialize)]
struct LevelsView<'a> {
    units: u32,
    bound: String,
    rounding: Rounding,
    meaning: &'static str,
    names: Vec<String>,
    steps: Vec<Step<'a>>,
}

/// A level's object name; the underscore keeps it apart from every symbol of the mission's ids.
fn level(i: u32) -> String {
    format!("risk_{i}")
}

/// Occupancy by counting, where some location holds more than one agent: the counts 0 to the number
/// of agents (no location holds more), and each location's count at the start and capacity (at
/// most the number of agents: a larger one allows nothing more).
#[derive(Serialize)]
struct CountsView<'a> {
    names: Vec<String>,
    locations: Vec<Counted<'a>>,
}

#[derive(Serialize)]
struct Counted<'a> {
    id: &'a str,
    count: usize,
    capacity: usize,
}

impl<'a> CountsView<'a> {
    fn new(mission: &'a Mission, symbols: &'a Symbols) -> CountsView<'a> {
        let agents = mission.agents.len();
        CountsView {
            names: (0..=agents).map(|n| format!("count_{n}")).collect(),
            locations: mission
                .locations
                .iter()
                .zip(&mission.capacities)
                .map(|(l, &c)| Counted {
                    id: symbols.location(l),
                    count: mission.agents.iter().filter(|a| &a.location == l).count(),
                    capacity: (c as usize).min(agents),
                })
                .collect(),
        }
    }
}

/// Renders the classical domain and problem, with p_succ as units of risk when `units` is given.
pub fn render_classical(mission: &Mission, units: Option<Units>) -> Result<Pddl> {
    let (scale, costs) = integer_costs(mission)?;
    let symbols = &Symbols::new(mission);
    let budget = RiskBudget::new(mission);
    let domain = render(
        "classical-domain.pddl.j2",
        DOMAIN_TEMPLATE,
        minijinja::context! {
            mission => quoted(&mission.name),
            domain => DOMAIN_NAME,
            gamma => number(mission.requirements.min_assignment_probability),
            scale => scale,
            levels => units.is_some(),
            counts => mission.has_capacities(),
        },
    )?;
    let pairs = || {
        mission
            .agents
            .iter()
            .flat_map(|a| mission.tasks.iter().map(move |t| (a.id.as_str(), t.id.as_str())))
            .filter(|(a, t)| mission.can_allocate(a, t))
    };
    let pair_units = |a: &str, t: &str| units.map_or(Some(0), |u| u.of(&budget, mission, a, t));
    let may_do: Vec<Pair> = pairs()
        .filter(|(a, t)| pair_units(a, t) == Some(0))
        .map(|(a, t)| Pair { agent: symbols.agent(a), task: symbols.task(t) })
        .collect();
    let levels = units.map(|u| LevelsView {
        units: u.units,
        bound: number(budget.bound),
        rounding: u.rounding,
        meaning: match u.rounding {
            Rounding::Down => "a relaxation: its least travel bounds the true one from below",
            Rounding::Up => "conservative: every plan within it reaches p_succ",
        },
        names: (0..=u.units).map(level).collect(),
        steps: pairs()
            .filter_map(|(a, t)| pair_units(a, t).filter(|&n| n > 0).map(|n| (a, t, n)))
            .flat_map(|(a, t, n)| {
                (0..=u.units - n).map(move |from| Step {
                    agent: symbols.agent(a),
                    task: symbols.task(t),
                    from: level(from),
                    to: level(from + n),
                })
            })
            .collect(),
    });
    let paths: Vec<PathView> = mission
        .paths
        .iter()
        .zip(&costs)
        .map(|(p, c)| PathView {
            from: symbols.location(&p.from),
            to: symbols.location(&p.to),
            distance: c.to_string(),
        })
        .collect();
    let empty: Vec<&str> = mission
        .locations
        .iter()
        .filter(|l| !mission.agents.iter().any(|a| &a.location == *l))
        .map(|l| symbols.location(l))
        .collect();
    let problem = render(
        "classical-problem.pddl.j2",
        PROBLEM_TEMPLATE,
        minijinja::context! {
            mission => quoted(&mission.name),
            domain => DOMAIN_NAME,
            problem => problem_name(mission),
            renamed => super::renamed(symbols),
            scale => scale,
            levels => levels.as_ref().map(value),
            locations => value(&mission.locations.iter().map(|l| symbols.location(l)).collect::<Vec<_>>()),
            tasks => value(&super::placed_tasks(mission, symbols)),
            agents => value(&super::placed_agents(mission, symbols)),
            paths => value(&paths),
            empty => value(&empty),
            counts => mission.has_capacities().then(|| value(&CountsView::new(mission, symbols))),
            may_do => value(&may_do),
        },
    )?;
    Ok(Pddl { domain, problem, symbols: symbols.clone() })
}
