//! S1: the PDDL2.1 numeric domain and problem of a mission, rendered from templates/, and (classical)
//! the same mission for engines without numeric fluents.

pub mod classical;

use crate::error::Result;
use crate::mission::Mission;
use crate::mission::psucc::RiskBudget;
use crate::mission::symbols::{Symbols, quoted};
use crate::template::{number, render};
use serde::Serialize;

const DOMAIN_TEMPLATE: &str = include_str!("../../../../templates/domain.pddl.j2");
const PROBLEM_TEMPLATE: &str = include_str!("../../../../templates/problem.pddl.j2");

/// The rendered domain and problem, with the symbols their objects stand for.
#[derive(Debug, Clone, PartialEq)]
pub struct Pddl {
    pub domain: String,
    pub problem: String,
    pub symbols: Symbols,
}

#[derive(Serialize)]
struct Occupancy<'a> {
    id: &'a str,
    count: usize,
    capacity: u32,
}

/// A number of one agent and one task (PSuccess, risk).
#[derive(Serialize)]
struct PairValue<'a> {
    agent: &'a str,
    task: &'a str,
    value: String,
}

#[derive(Serialize)]
pub(crate) struct PathView<'a> {
    pub from: &'a str,
    pub to: &'a str,
    pub distance: String,
}

/// A task or an agent, and its location (an agent's at the start).
#[derive(Serialize)]
pub(crate) struct Placed<'a> {
    id: &'a str,
    location: &'a str,
}

pub(crate) const DOMAIN_NAME: &str = "hybrid_mission";

/// Renders the paper's cost-only domain.pddl and problem.pddl. Gamma (C4) is part of the domain's
/// do_task precondition. Objects are named by their [`Symbols`]; the problem's header lists the ids renamed.
pub fn render_pddl(mission: &Mission) -> Result<Pddl> {
    render_pddl_with(mission, None)
}

/// As [`render_pddl`], and with a budget also the p_succ-aware parts: the risk fluent that do_task
/// increases, the per-(agent, task) risks and the goal that bounds their sum.
pub fn render_pddl_with(mission: &Mission, budget: Option<&RiskBudget>) -> Result<Pddl> {
    let symbols = Symbols::new(mission);
    let domain = render(
        "domain.pddl.j2",
        DOMAIN_TEMPLATE,
        minijinja::context! {
            mission => quoted(&mission.name),
            domain => DOMAIN_NAME,
            gamma => number(mission.requirements.min_assignment_probability),
            budget => budget.is_some(),
            capacities => mission.has_capacities(),
        },
    )?;
    let problem = render_problem(mission, &symbols, budget)?;
    Ok(Pddl { domain, problem, symbols })
}

fn render_problem(mission: &Mission, symbols: &Symbols, budget: Option<&RiskBudget>) -> Result<String> {
    let occupancy: Vec<Occupancy> = mission
        .locations
        .iter()
        .zip(&mission.capacities)
        .map(|(l, &capacity)| Occupancy {
            id: symbols.location(l),
            count: mission.agents.iter().filter(|a| &a.location == l).count(),
            capacity,
        })
        .collect();
    let p_success =
        per_pair(mission, symbols, |a, t| mission.capability(a, t).map_or(0.0, |c| c.probability_of_success));
    let risks = budget.map_or_else(Vec::new, |b| per_pair(mission, symbols, |a, t| b.risk(mission, a, t)));
    let paths: Vec<PathView> = mission
        .paths
        .iter()
        .map(|p| PathView {
            from: symbols.location(&p.from),
            to: symbols.location(&p.to),
            distance: number(p.distance),
        })
        .collect();
    let tasks = placed_tasks(mission, symbols);
    let agents = placed_agents(mission, symbols);
    let locations: Vec<&str> = mission.locations.iter().map(|l| symbols.location(l)).collect();
    render(
        "problem.pddl.j2",
        PROBLEM_TEMPLATE,
        minijinja::context! {
            mission => quoted(&mission.name),
            domain => DOMAIN_NAME,
            problem => problem_name(mission),
            renamed => renamed(symbols),
            locations => crate::template::value(&locations),
            tasks => crate::template::value(&tasks),
            agents => crate::template::value(&agents),
            paths => crate::template::value(&paths),
            occupancy => crate::template::value(&occupancy),
            capacities => mission.has_capacities(),
            p_success => crate::template::value(&p_success),
            risks => crate::template::value(&risks),
            budget => budget.map(|b| number(b.bound)),
        },
    )
}

/// `value` of every agent and task, agents first, in the mission's order.
fn per_pair<'a>(mission: &'a Mission, symbols: &'a Symbols, value: impl Fn(&str, &str) -> f64) -> Vec<PairValue<'a>> {
    mission
        .agents
        .iter()
        .flat_map(|a| mission.tasks.iter().map(move |t| (a, t)))
        .map(|(a, t)| PairValue {
            agent: symbols.agent(&a.id),
            task: symbols.task(&t.id),
            value: number(value(&a.id, &t.id)),
        })
        .collect()
}

/// The tasks, each at its location.
pub(crate) fn placed_tasks<'a>(mission: &'a Mission, symbols: &'a Symbols) -> Vec<Placed<'a>> {
    mission.tasks.iter().map(|t| Placed { id: symbols.task(&t.id), location: symbols.location(&t.location) }).collect()
}

/// The agents, each at its start.
pub(crate) fn placed_agents<'a>(mission: &'a Mission, symbols: &'a Symbols) -> Vec<Placed<'a>> {
    mission
        .agents
        .iter()
        .map(|a| Placed { id: symbols.agent(&a.id), location: symbols.location(&a.location) })
        .collect()
}

/// The header's list of objects named other than in the spec.
pub(crate) fn renamed(symbols: &Symbols) -> Vec<String> {
    symbols.renamed().iter().map(|(s, id)| format!("{s} = {}", quoted(id))).collect()
}

pub(crate) fn problem_name(mission: &Mission) -> String {
    format!("{}_problem", sanitize(&mission.name))
}

/// A PDDL name from a mission name ("m1", "vineyard-rq2" -> "vineyard_rq2").
fn sanitize(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    if s.starts_with(|c: char| c.is_ascii_alphabetic()) { s } else { format!("m_{s}") }
}

#[cfg(test)]
mod tests;
