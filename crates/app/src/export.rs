//! The deployed plan as a behaviour tree of BehaviorTree.CPP v4 (`BTCPP_format="4"`, the trees Nav2
//! executes and Groot2 edits), rendered from templates/behaviortree.xml.j2.
//!
//! Per agent a `Sequence` of its moves and tasks in the plan's order; a task is a `Fallback` of
//! `RetryUntilSuccessful num_attempts="n"` (the deployed bound) around `DoTask` and a `GiveUp` that
//! fails the agent's branch, so the agent stops, as in the verified model (whose give-up step costs
//! CostT, as `GiveUp` should); a stopped agent clears the mission's locations, blocking no one, as the
//! model's independent agents assume. The mission tree runs the agents in a `ParallelAll max_failures="1"`:
//! every agent runs to its own end, as the model's agents do after another has stopped, and the
//! mission succeeds when every agent does. (A `Parallel` would halt the other agents at the first
//! failure, and their costs would no longer be the verified E.) Occupancy ([`Plan::rooms`]) is a
//! `WaitUntilLeft` before a move for each move out of its destination that must be done first (or its
//! agent stopped), and a `WaitUntilRoom` where a location that holds more than one agent needs only
//! some of them.

use crate::error::{Error, Result};
use crate::plan::{Plan, Step};
use crate::run_folder::{Reading, RunFolder};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A deployed plan: the plan, its total bounds of attempts, and where they come from.
#[derive(Debug, Clone)]
pub struct Deployment {
    /// The mission the plan replays against (its times).
    pub mission: crate::mission::Mission,
    pub plan: Plan,
    pub max_attempts: BTreeMap<String, BTreeMap<String, u32>>,
    /// "solution 26 of pareto.json", "the A3 decision at time 10 of adaptation.json", ...
    pub source: String,
    pub probability_of_success: Option<f64>,
    pub expected_cost: Option<f64>,
    /// The files read to make it, which the export must not write over.
    pub inputs: Vec<PathBuf>,
}

/// The plan of a run folder to export: `solution` of pareto.json; else the plan deployed last: the one
/// of adaptation.json's last decision where the run was adapted, the one its session started with
/// (`adapt --deploy`) where it has no decision yet, else pareto.json's deployed one. Every record is
/// read by [`RunFolder`], as strictly as a spec.
pub fn deployment(run: &Path, solution: Option<usize>) -> Result<Deployment> {
    let reading = if solution.is_some() { Reading::Run } else { Reading::WithAdaptation };
    let folder = RunFolder::read(run, reading)?;
    let adaptation = run.join("adaptation.json");
    let log = folder.adaptation.as_ref();
    if let Some(last) = log.and_then(|l| l.decisions.last()) {
        let file = last.deployed.plan.as_deref().ok_or_else(|| {
            Error::invalid(
                adaptation.display().to_string(),
                format!("the plan deployed at time {} was not kept in a file", last.time),
            )
        })?;
        let planned = folder.planned(file).expect("the reader read every plan the log names");
        return Ok(Deployment {
            mission: planned.mission.clone(),
            plan: planned.plan.clone(),
            max_attempts: last.deployed.max_attempts.clone(),
            source: format!("the plan deployed after the decision at time {} of adaptation.json ({file})", last.time),
            probability_of_success: last.probability_of_success,
            expected_cost: last.expected_cost,
            inputs: folder.inputs.clone(),
        });
    }
    let report = &folder.run.report;
    let (index, source) = match (solution, log.and_then(|l| l.start.as_ref())) {
        (Some(i), _) if i < report.solutions.len() => (i, format!("solution {i} of pareto.json")),
        (Some(i), _) => {
            return Err(Error::invalid(
                "solution",
                format!("{i} is not the index of one of the {} solutions of pareto.json", report.solutions.len()),
            ));
        }
        (None, Some(start)) => (
            start.solution,
            format!("solution {} of pareto.json, deployed when adaptation started (adaptation.json)", start.solution),
        ),
        (None, None) => {
            let deployed = report.deployed.ok_or_else(|| {
                Error::NoFeasible(format!("{}: the run deployed no plan (no solution is feasible)", run.display()))
            })?;
            (deployed, format!("solution {deployed} of pareto.json"))
        }
    };
    let chosen = &report.solutions[index];
    Ok(Deployment {
        mission: folder.run.mission.clone(),
        plan: folder.run.plan.clone(),
        max_attempts: chosen.max_attempts.clone(),
        source,
        probability_of_success: Some(chosen.probability_of_success),
        expected_cost: Some(chosen.expected_cost),
        inputs: folder.inputs.clone(),
    })
}

/// Whether a file's first bytes are those of a behaviour tree `export` wrote (its header comment).
pub fn written_by(bytes: &[u8]) -> bool {
    let header = b"<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- Written by orchestrate ";
    bytes.starts_with(header)
}

/// One node of an agent's sequence, as the template reads it.
#[derive(serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Node<'a> {
    Wait {
        location: &'a str,
        occupant: &'a str,
        action: usize,
    },
    /// At least `needed` of the moves out `actions` (`;`-separated) done.
    Room {
        location: &'a str,
        actions: String,
        needed: usize,
    },
    Move {
        from: &'a str,
        to: &'a str,
        action: usize,
        duration: String,
    },
    Task {
        task: &'a str,
        location: &'a str,
        attempts: u32,
        action: usize,
        duration: String,
    },
}

#[derive(serde::Serialize)]
struct AgentTree<'a> {
    id: &'a str,
    /// The tree's ID: the agent's, behind a prefix no other tree has.
    tree: String,
    steps: Vec<Node<'a>>,
}

/// Refuses an id that BehaviorTree.CPP would read as a blackboard key where the tree names it in a
/// port (`{r}`: a value in braces, spaces aside, is a key, and the format has no escape for it).
fn check_port_values(plan: &Plan) -> Result<()> {
    let key = |id: &str| {
        let id = id.trim();
        id.len() >= 3 && id.starts_with('{') && id.ends_with('}')
    };
    let ids = plan.actions.iter().flat_map(|a| {
        let (what, ids): (&str, Vec<&str>) = match &a.step {
            Step::Move { from, to } => ("location", vec![from, to]),
            Step::Do { task, location } => ("task or location", vec![task, location]),
        };
        std::iter::once(("agent", a.agent.as_str())).chain(ids.into_iter().map(move |id| (what, id)))
    });
    match ids.into_iter().find(|(_, id)| key(id)) {
        Some((what, id)) => Err(Error::invalid(
            format!("the {what} id {id:?}"),
            "BehaviorTree.CPP reads a port value in braces as a blackboard key, and its format has no escape \
             for it; rename it in the spec to export the plan",
        )),
        None => Ok(()),
    }
}

/// The BehaviorTree.CPP v4 XML of a deployment (see the module's comment).
pub fn behaviour_tree(deployment: &Deployment) -> Result<String> {
    let plan = &deployment.plan;
    check_port_values(plan)?;
    let mut agents: Vec<AgentTree> =
        plan.agents().into_iter().map(|id| AgentTree { id, tree: format!("agent: {id}"), steps: Vec::new() }).collect();
    let rooms = plan.rooms(&deployment.mission);
    for ((j, action), room) in plan.actions.iter().enumerate().zip(rooms) {
        let k = agents.iter().position(|a| a.id == action.agent).expect("an agent of the plan");
        match &action.step {
            Step::Move { from, to } => {
                let occupant = |i: usize| plan.actions[i].agent.as_str();
                match room {
                    Some(r) if r.needed == r.exits.len() => {
                        for i in r.exits {
                            agents[k].steps.push(Node::Wait { location: to, occupant: occupant(i), action: i });
                        }
                    }
                    Some(r) => agents[k].steps.push(Node::Room {
                        location: to,
                        actions: r.exits.iter().map(usize::to_string).collect::<Vec<_>>().join(";"),
                        needed: r.needed,
                    }),
                    None => {}
                }
                let duration = crate::template::number(deployment.mission.move_time(&action.agent, from, to));
                agents[k].steps.push(Node::Move { from, to, action: j, duration });
            }
            Step::Do { task, location } => {
                let attempts = deployment.max_attempts.get(&action.agent).and_then(|m| m.get(task)).copied();
                let attempts = attempts.ok_or_else(|| {
                    Error::invalid(format!("max_attempts.{}.{task}", action.agent), "no bound for a task of the plan")
                })?;
                let duration = crate::template::number(deployment.mission.attempt_time(&action.agent, task));
                agents[k].steps.push(Node::Task { task, location, attempts, action: j, duration });
            }
        }
    }
    let value = |x: Option<f64>| x.map_or("unknown".to_string(), crate::template::number);
    let context = minijinja::context! {
        version => env!("CARGO_PKG_VERSION"),
        source => &deployment.source,
        probability => value(deployment.probability_of_success),
        cost => value(deployment.expected_cost),
        rooms => agents.iter().flat_map(|a| &a.steps).any(|s| matches!(s, Node::Room { .. })),
        agents => crate::template::value(&agents),
    };
    crate::template::render("behaviortree.xml.j2", include_str!("../../../templates/behaviortree.xml.j2"), context)
}
