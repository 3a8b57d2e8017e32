//! The full MDP of a mission (the paper's RQ1 baseline), in the PRISM language from templates/mdp.pm.j2.
//!
//! Nothing is fixed in advance: which agent moves where, which task it starts, the bound on its attempts
//! (chosen once, when it starts the task) and when it stops are all choices of the policy. The retry
//! semantics are those of the plan model (docs/ARCHITECTURE.md): each attempt costs CostT and succeeds with
//! PSuccess; after the last failed attempt a give-up step, also costing CostT, halts the agent.
//!
//! Labels: "success" = every task done; "done" = success, or every agent halted (stopped or failed).
//! Both only grow along a path, as Storm needs to turn R[F "done"] into a total reward. A halted agent
//! stays where it is and keeps occupying its location (C3), so a task whose agent failed there cannot be
//! taken over unless another agent shares that (start) location.
//!
//! The model is kept small: an agent tracks only the attempts it still allows on the task in hand (the
//! bound minus its failures), nothing for finished tasks; the first attempt is taken together with the
//! choice of the bound; stopped and failed agents share one state, as nothing tells them apart later.

use crate::error::Result;
use crate::mission::symbols::{Symbols, quoted};
use crate::mission::{Mission, Reach};
use crate::template::number;
use serde::Serialize;

const TEMPLATE: &str = include_str!("../../../../templates/mdp.pm.j2");

#[derive(Serialize)]
struct TaskView {
    /// The global index of the task; the agent's `_task` variable holds it plus one while attempting.
    index: usize,
    id: String,
    done: String,
    location: String,
}

#[derive(Serialize)]
struct MoveView {
    from: usize,
    to: usize,
    from_name: String,
    to_name: String,
    distance: String,
    /// The guard that no other agent is at the destination, e.g. ` & r1_loc!=3`.
    free: String,
}

#[derive(Serialize)]
struct AttemptView {
    index: usize,
    id: String,
    done: String,
    location: usize,
    probability: String,
    certain: bool,
    cost: String,
    bounds: Vec<u32>,
    /// The guard that no other agent is attempting the task already, e.g. ` & r1_task!=2`.
    unclaimed: String,
}

#[derive(Serialize)]
struct AgentView {
    id: String,
    start: usize,
    left_max: u32,
    moves: Vec<MoveView>,
    tasks: Vec<AttemptView>,
}

/// Renders the full MDP of the mission.
pub fn full_mdp(mission: &Mission) -> Result<String> {
    let symbols = Symbols::new(mission);
    let location = |id: &str| mission.locations.iter().position(|l| l == id).expect("validated location");
    let tasks: Vec<TaskView> = mission
        .tasks
        .iter()
        .enumerate()
        .map(|(index, t)| TaskView {
            index,
            id: symbols.task(&t.id).to_string(),
            done: format!("{}_done", symbols.task(&t.id)),
            location: symbols.location(&t.location).to_string(),
        })
        .collect();
    // Only what an agent can reach gets commands, so that every command can fire.
    let reach = Reach::new(mission);
    // Who may attempt which task: C4, at a reachable location.
    let may: Vec<Vec<bool>> =
        mission.agents.iter().map(|a| mission.tasks.iter().map(|t| reach.may_do(&a.id, &t.id)).collect()).collect();

    let agents = mission
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let others: Vec<&str> =
                mission.agents.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, b)| symbols.agent(&b.id)).collect();
            let moves = mission
                .paths
                .iter()
                .filter(|p| reach.reaches(&a.id, &p.from))
                .flat_map(|p| [(&p.from, &p.to), (&p.to, &p.from)].map(|(from, to)| (from, to, p.distance)))
                .map(|(from, to, distance)| {
                    let to_index = location(to);
                    MoveView {
                        from: location(from),
                        to: to_index,
                        from_name: symbols.location(from).to_string(),
                        to_name: symbols.location(to).to_string(),
                        distance: number(distance),
                        free: others.iter().map(|b| format!(" & {b}_loc!={to_index}")).collect(),
                    }
                })
                .collect();
            let tasks: Vec<AttemptView> = mission
                .tasks
                .iter()
                .enumerate()
                .filter(|&(k, _)| may[i][k])
                .map(|(k, t)| {
                    let c = mission.capability(&a.id, &t.id).expect("allocatable");
                    let certain = c.probability_of_success >= 1.0;
                    let rivals = mission.agents.iter().enumerate().filter(|&(j, _)| j != i && may[j][k]);
                    AttemptView {
                        index: k,
                        id: tasks[k].id.clone(),
                        done: tasks[k].done.clone(),
                        location: location(&t.location),
                        probability: number(c.probability_of_success),
                        certain,
                        cost: number(c.cost),
                        // A certain task never needs a second attempt, so larger bounds would be copies.
                        bounds: if certain { vec![1] } else { (1..=c.max_attempts).collect() },
                        unclaimed: rivals
                            .map(|(_, b)| format!(" & {}_task!={}", symbols.agent(&b.id), k + 1))
                            .collect(),
                    }
                })
                .collect();
            let left_max = tasks.iter().flat_map(|t| t.bounds.iter().map(|n| n - 1)).max().unwrap_or(0);
            AgentView { id: symbols.agent(&a.id).to_string(), start: location(&a.location), left_max, moves, tasks }
        })
        .collect::<Vec<_>>();

    let complete = tasks.iter().map(|t| t.done.as_str()).collect::<Vec<_>>().join(" & ");
    let halted = agents.iter().map(|a| format!("{}_halted", a.id)).collect::<Vec<_>>().join(" & ");
    let context = minijinja::context! {
        mission => quoted(&mission.name),
        renamed => symbols.renamed().iter().map(|(s, id)| format!("{s} = {}", quoted(id))).collect::<Vec<_>>(),
        locations => mission.locations.iter().map(|l| symbols.location(l).to_string()).collect::<Vec<_>>(),
        location_max => mission.locations.len() - 1,
        task_max => mission.tasks.len(),
        tasks => crate::template::value(&tasks),
        agents => crate::template::value(&agents),
        complete => complete,
        halted => halted,
    };
    crate::template::render("mdp.pm.j2", TEMPLATE, context)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"{
      "locations": [{"id": "a"}, {"id": "b"}],
      "paths": [{"start_location": "a", "end_location": "b", "distance": 2}],
      "tasks": [{"id": "x", "instances": [{"id": "tb", "location": "b"}]}],
      "agents": [
        {"id": "r", "initial_location": "a", "tasks": [{"type": "x", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 2}]},
        {"id": "h", "initial_location": "a", "tasks": [{"type": "x", "probability_of_success": 1.0, "cost": 4, "number_of_retries": 3}]}
      ],
      "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}
    }"#;

    #[test]
    fn every_choice_is_a_command_with_its_own_reward() {
        let text = full_mdp(&Mission::parse("tiny", TINY).unwrap()).unwrap();
        for line in [
            "global tb_done : bool init false;",
            "[r_move_0_1] !r_halted & r_task=0 & !complete & r_loc=0 & h_loc!=1 -> (r_loc'=1);",
            "[r_start_0_2] !r_halted & r_task=0 & r_loc=1 & !tb_done & h_task!=1 -> 0.9:(tb_done'=true) + (1-0.9):(r_task'=1) & (r_left'=1);",
            "[r_retry_0] r_task=1 & r_left>0 -> 0.9:(tb_done'=true) & (r_task'=0) & (r_left'=0) + (1-0.9):(r_left'=r_left-1);",
            "[r_giveup_0] r_task=1 & r_left=0 -> (r_task'=0) & (r_halted'=true);",
            "[h_start_0_1] !h_halted & h_task=0 & h_loc=1 & !tb_done & r_task!=1 -> 1:(tb_done'=true);",
            "[r_move_0_1] true : 2;",
            "[r_giveup_0] true : 1;",
            "label \"done\" = complete | (r_halted & h_halted);",
        ] {
            assert!(text.contains(line), "missing {line:?} in\n{text}");
        }
        // A certain task gets one bound and no retry; the left counter of such an agent is [0..0].
        assert!(!text.contains("h_start_0_2") && !text.contains("h_retry_0"), "{text}");
        assert!(text.contains("h_left : [0..0] init 0;"), "{text}");
    }
}
