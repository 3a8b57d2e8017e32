//! S1: the PDDL2.1 numeric domain and problem of a mission, rendered from templates/.

use crate::error::Result;
use crate::spec::Mission;
use crate::template::{number, render};
use serde::Serialize;

const DOMAIN_TEMPLATE: &str = include_str!("../../templates/domain.pddl.j2");
const PROBLEM_TEMPLATE: &str = include_str!("../../templates/problem.pddl.j2");

#[derive(Debug, Clone, PartialEq)]
pub struct Pddl {
    pub domain: String,
    pub problem: String,
}

#[derive(Serialize)]
struct Occupancy<'a> {
    id: &'a str,
    count: usize,
}

#[derive(Serialize)]
struct PSuccess<'a> {
    agent: &'a str,
    task: &'a str,
    value: String,
}

#[derive(Serialize)]
struct PathView<'a> {
    from: &'a str,
    to: &'a str,
    distance: String,
}

/// Renders domain.pddl and problem.pddl. Gamma (C4) is part of the domain's do_task precondition.
pub fn render_pddl(mission: &Mission) -> Result<Pddl> {
    let domain_name = "hybrid_mission";
    let domain = render(
        "domain.pddl.j2",
        DOMAIN_TEMPLATE,
        minijinja::context! {
            mission => mission.name.clone(),
            domain => domain_name,
            gamma => number(mission.requirements.min_assignment_probability),
        },
    )?;
    let occupancy: Vec<Occupancy> = mission
        .locations
        .iter()
        .map(|l| Occupancy { id: l, count: mission.agents.iter().filter(|a| &a.location == l).count() })
        .collect();
    let p_success: Vec<PSuccess> = mission
        .agents
        .iter()
        .flat_map(|a| {
            mission.tasks.iter().map(move |t| PSuccess {
                agent: &a.id,
                task: &t.id,
                value: number(mission.capability(&a.id, &t.id).map_or(0.0, |c| c.probability_of_success)),
            })
        })
        .collect();
    let paths: Vec<PathView> =
        mission.paths.iter().map(|p| PathView { from: &p.from, to: &p.to, distance: number(p.distance) }).collect();
    let problem = render(
        "problem.pddl.j2",
        PROBLEM_TEMPLATE,
        minijinja::context! {
            mission => mission.name.clone(),
            domain => domain_name,
            problem => format!("{}_problem", sanitize(&mission.name)),
            locations => crate::template::value(&mission.locations),
            tasks => crate::template::value(&mission.tasks),
            agents => crate::template::value(&mission.agents),
            paths => crate::template::value(&paths),
            occupancy => crate::template::value(&occupancy),
            p_success => crate::template::value(&p_success),
        },
    )?;
    Ok(Pddl { domain, problem })
}

/// A PDDL name from a file stem ("m1", "vineyard-rq2" -> "vineyard_rq2").
fn sanitize(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    if s.starts_with(|c: char| c.is_ascii_alphabetic()) { s } else { format!("m_{s}") }
}

#[cfg(test)]
mod tests;
