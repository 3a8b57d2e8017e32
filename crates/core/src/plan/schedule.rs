//! The timeline of a plan: agents act in parallel; a move takes its path's distance over the agent's
//! speed, an attempt the capability's duration (one time unit each where the spec gives none, the
//! paper's).
//!
//! The sequential plan fixes each agent's order and, through occupancy (C3), some cross-agent order: an
//! agent enters a location holding `m` agents (in plan order) of capacity `c` only once all but `c - m -
//! 1` of the moves out of it before (in plan order) have ended; with the paper's capacity 1, once every
//! agent that left it before has finished moving out. Then, at any time, a location holds at most its
//! capacity (or the agents that start there). Everything else runs as early as possible. The schedule is also schedule.json, a record
//! with its `schema_version`.

use super::{Plan, Step};
use crate::mission::Mission;
use crate::record::SchemaVersion;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    pub schema_version: SchemaVersion,
    pub actions: Vec<ScheduledAction>,
    /// The time the last action ends.
    #[serde(serialize_with = "crate::record::time::whole")]
    pub makespan: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScheduledAction {
    pub index: usize,
    pub agent: String,
    /// Start time of each attempt (a move has one).
    #[serde(serialize_with = "crate::record::time::whole_list")]
    pub attempts: Vec<f64>,
    /// How long each attempt takes: the action ends this long after its last attempt starts.
    #[serde(serialize_with = "crate::record::time::whole")]
    pub duration: f64,
}

impl ScheduledAction {
    pub fn start(&self) -> f64 {
        self.attempts[0]
    }

    pub fn end(&self) -> f64 {
        self.attempts.last().expect("at least one attempt") + self.duration
    }
}

impl Schedule {
    /// The schedule when action i makes `attempts[i]` attempts (a move one; the attempts made for a
    /// task), each as long as the mission says.
    pub fn new(mission: &Mission, plan: &Plan, attempts: &[u32]) -> Schedule {
        let mut ready: HashMap<&str, f64> = HashMap::new();
        // For each location, the ends of the moves out of it so far, latest first, as many as its
        // capacity (the later ones decide), and the agents on it in plan order.
        let mut vacated: HashMap<&str, Vec<f64>> = HashMap::new();
        let mut count: HashMap<&str, u32> = HashMap::new();
        for agent in &mission.agents {
            *count.entry(&agent.location).or_default() += 1;
        }
        let capacity = |l: &str| mission.location(l).map_or(1, |i| mission.capacities[i]);
        let mut actions = Vec::with_capacity(plan.actions.len());
        for (a, &n) in plan.actions.iter().zip(attempts) {
            let mut start = ready.get(a.agent.as_str()).copied().unwrap_or(0.0);
            let duration = match &a.step {
                Step::Move { from, to } => {
                    let room = capacity(to).saturating_sub(count.get(to.as_str()).copied().unwrap_or(0));
                    let ends = vacated.get(to.as_str()).map_or(&[][..], Vec::as_slice);
                    if let Some(&end) = ends.get(room.max(1) as usize - 1) {
                        start = start.max(end);
                    }
                    mission.move_time(&a.agent, from, to)
                }
                Step::Do { task, .. } => mission.attempt_time(&a.agent, task),
            };
            let attempts = (0..n.max(1)).map(|k| start + f64::from(k) * duration).collect();
            let scheduled = ScheduledAction { index: a.index, agent: a.agent.clone(), attempts, duration };
            let end = scheduled.end();
            if let Step::Move { from, to } = &a.step {
                let ends = vacated.entry(from).or_default();
                let at = ends.partition_point(|&e| e >= end);
                ends.insert(at, end);
                ends.truncate(capacity(from) as usize);
                let left = count.entry(from).or_default();
                *left = left.saturating_sub(1);
                *count.entry(to).or_default() += 1;
            }
            ready.insert(&a.agent, end);
            actions.push(scheduled);
        }
        let makespan = actions.iter().map(ScheduledAction::end).fold(0.0, f64::max);
        Schedule { schema_version: SchemaVersion::default(), actions, makespan }
    }

    /// The nominal schedule: every task succeeds at its first attempt.
    pub fn nominal(mission: &Mission, plan: &Plan) -> Schedule {
        Schedule::new(mission, plan, &vec![1; plan.actions.len()])
    }

    /// The longest successful execution: every task takes every attempt its bound allows, by agent
    /// and task (a task without a bound takes one).
    pub fn worst_case(mission: &Mission, plan: &Plan, bounds: &BTreeMap<String, BTreeMap<String, u32>>) -> Schedule {
        let attempts: Vec<u32> = plan
            .actions
            .iter()
            .map(|a| match &a.step {
                Step::Do { task, .. } => bounds.get(&a.agent).and_then(|b| b.get(task)).copied().unwrap_or(1),
                Step::Move { .. } => 1,
            })
            .collect();
        Schedule::new(mission, plan, &attempts)
    }
}

impl Schedule {
    /// A schedule read back (schedule.json), checked against its plan: for each of the plan's actions,
    /// its agent and between one attempt (a move: exactly one) and as many as the spec allows, at the
    /// times that the plan's schedule with those attempts gives. Places are the record's.
    pub fn check(&self, mission: &Mission, plan: &Plan) -> crate::error::Result<()> {
        use crate::error::Error;
        if self.actions.len() != plan.actions.len() {
            let why = format!("{} actions for a plan of {}", self.actions.len(), plan.actions.len());
            return Err(Error::invalid("actions", why));
        }
        let mut counts = Vec::with_capacity(plan.actions.len());
        for (i, (s, a)) in self.actions.iter().zip(&plan.actions).enumerate() {
            let place = |field: &str| format!("actions[{i}].{field}");
            if s.index != i || s.agent != a.agent {
                let why = format!("is action {} of {}, where the plan's action {i} is {}'s", s.index, s.agent, a.agent);
                return Err(Error::invalid(place("index"), why));
            }
            let allowed = match &a.step {
                Step::Move { .. } => 1,
                Step::Do { task, .. } => mission.capability(&a.agent, task).map_or(1, |c| c.max_attempts),
            };
            if s.attempts.is_empty() || s.attempts.len() > allowed as usize {
                let why = format!("{} attempts, where the action allows 1 to {allowed}", s.attempts.len());
                return Err(Error::invalid(place("attempts"), why));
            }
            counts.push(s.attempts.len() as u32);
        }
        let expected = Schedule::new(mission, plan, &counts);
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1.0);
        for (i, (s, e)) in self.actions.iter().zip(&expected.actions).enumerate() {
            if let Some(k) = (0..s.attempts.len()).find(|&k| !near(s.attempts[k], e.attempts[k])) {
                let why = format!("{} is not the time the plan's schedule gives ({})", s.attempts[k], e.attempts[k]);
                return Err(Error::invalid(format!("actions[{i}].attempts[{k}]"), why));
            }
            if !near(s.duration, e.duration) {
                let why = format!("{} is not the mission's duration of the action ({})", s.duration, e.duration);
                return Err(Error::invalid(format!("actions[{i}].duration"), why));
            }
        }
        if !near(self.makespan, expected.makespan) {
            let why = format!("{} is not when the last action ends ({})", self.makespan, expected.makespan);
            return Err(Error::invalid("makespan", why));
        }
        Ok(())
    }
}

/// How long the deployed plan takes, in the schedule's time units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Makespan {
    /// Every task succeeds at its first attempt.
    #[serde(serialize_with = "crate::record::time::whole")]
    pub nominal: f64,
    /// Every task succeeds at the last attempt its bound allows.
    #[serde(serialize_with = "crate::record::time::whole")]
    pub worst_case: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::tests::{example3, vineyard};

    #[test]
    fn example3_runs_both_agents_in_parallel() {
        let plan = example3();
        let s = Schedule::nominal(&vineyard(), &plan);
        let start = |i: usize| s.actions[i].start();
        // worker2: move 0, t1l4 1, t3l4 2, move l4-l7 3, ...
        assert_eq!((start(0), start(1), start(2), start(3)), (0.0, 1.0, 2.0, 3.0));
        // r1 may enter l4 only once worker2 has left it (at 4), though its own first action is ready at 0.
        assert_eq!(start(6), 4.0);
        // r1 then continues at its own pace.
        assert_eq!((start(7), start(8)), (5.0, 6.0));
        // worker2's last action, t1l6a, is its 12th: it starts at 11.
        assert_eq!(start(17), 11.0);
        assert_eq!(s.makespan, 12.0);
    }

    /// l1 - l2 - l3 and l4 - l1, unit paths; agents (id, start), one task type `work` that takes
    /// `duration` a try; `actions` as (agent, "move", from, to) or (agent, "do", task, location).
    fn mission_and_plan(
        capacities: [u32; 4],
        agents: &[(&str, &str)],
        tasks: &[(&str, &str)],
        duration: f64,
        actions: &[(&str, &str, &str, &str)],
    ) -> (Mission, Plan) {
        let locations: Vec<_> = ["l1", "l2", "l3", "l4"]
            .iter()
            .zip(capacities)
            .map(|(l, c)| serde_json::json!({"id": l, "capacity": c}))
            .collect();
        let paths: Vec<_> = [["l1", "l2"], ["l2", "l3"], ["l4", "l1"]]
            .iter()
            .map(|[a, b]| serde_json::json!({"start_location": a, "end_location": b, "distance": 1}))
            .collect();
        let spec = serde_json::json!({
            "locations": locations,
            "paths": paths,
            "tasks": [{"id": "work", "duration": duration, "instances": tasks.iter().map(|(t, l)| serde_json::json!({"id": t, "location": l})).collect::<Vec<_>>()}],
            "agents": agents.iter().map(|(a, l)| serde_json::json!({"id": a, "type": "robot", "initial_location": l,
                "tasks": [{"type": "work", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 1}]})).collect::<Vec<_>>(),
            "constraints": {"mission_probability_of_success": 0.1, "min_assignment_probability": 0.5}
        });
        let mission = Mission::parse("m", &spec.to_string()).unwrap();
        let actions = actions
            .iter()
            .enumerate()
            .map(|(index, &(agent, kind, a, b))| super::super::Action {
                index,
                agent: agent.into(),
                step: match kind {
                    "move" => Step::Move { from: a.into(), to: b.into() },
                    _ => Step::Do { task: a.into(), location: b.into() },
                },
            })
            .collect();
        let plan = Plan { planner: "test".into(), actions };
        plan.replay(&mission).unwrap();
        (mission, plan)
    }

    #[test]
    fn a_location_that_holds_two_lets_agents_cross_on_it_at_once() {
        let (m, plan) = mission_and_plan(
            [1, 2, 1, 1],
            &[("a", "l1"), ("b", "l3")],
            &[("t1", "l3"), ("t2", "l1")],
            1.0,
            &[
                ("a", "move", "l1", "l2"),
                ("b", "move", "l3", "l2"),
                ("a", "move", "l2", "l3"),
                ("b", "move", "l2", "l1"),
                ("a", "do", "t1", "l3"),
                ("b", "do", "t2", "l1"),
            ],
        );
        let s = Schedule::nominal(&m, &plan);
        let starts: Vec<f64> = s.actions.iter().map(ScheduledAction::start).collect();
        // Both on l2 during [0, 1]; each then enters the location the other has left at 1.
        assert_eq!(starts, vec![0.0, 0.0, 1.0, 1.0, 2.0, 2.0]);
        assert_eq!(s.makespan, 3.0);
    }

    /// a and b start on l1 (of capacity `l1`), a's task there taking 5; c enters l1 from l4 after both
    /// moved out of it in plan order.
    fn shared_start(l1: u32) -> (Mission, Plan) {
        mission_and_plan(
            [l1, 2, 1, 1],
            &[("a", "l1"), ("b", "l1"), ("c", "l4")],
            &[("t1", "l1"), ("t2", "l2")],
            5.0,
            &[
                ("a", "do", "t1", "l1"),
                ("a", "move", "l1", "l2"),
                ("b", "move", "l1", "l2"),
                ("c", "move", "l4", "l1"),
                ("b", "do", "t2", "l2"),
            ],
        )
    }

    #[test]
    fn an_agent_enters_a_shared_start_once_every_agent_on_it_has_left() {
        // a and b start on l1; a's task there takes 5, so a leaves at 5-6 though its move comes before
        // b's in the plan (b leaves at 0-1; l2 holds both). c then enters l1 after both have left (6),
        // not when the last to leave in plan order has (1); with room for two on l1, after one (1).
        let run = |l1: u32| {
            let (m, plan) = shared_start(l1);
            Schedule::nominal(&m, &plan).actions.iter().map(ScheduledAction::start).collect::<Vec<f64>>()
        };
        assert_eq!(run(1), vec![0.0, 5.0, 0.0, 6.0, 1.0]);
        assert_eq!(run(2), vec![0.0, 5.0, 0.0, 1.0, 1.0]);
    }

    #[test]
    fn rooms_name_the_moves_out_that_the_schedule_waits_for() {
        let rooms = |l1: u32| {
            let (m, plan) = shared_start(l1);
            plan.rooms(&m)
        };
        use super::super::Room;
        // c waits for both moves out of l1 (the last in plan order alone is not enough: a is still
        // there), or for one of them where l1 holds two; nobody waits to enter the empty bay l2.
        assert_eq!(rooms(1), vec![None, None, None, Some(Room { exits: vec![1, 2], needed: 2 }), None]);
        assert_eq!(rooms(2)[3], Some(Room { exits: vec![1, 2], needed: 1 }));
    }

    #[test]
    fn the_worst_case_spends_every_bound() {
        let plan = example3();
        let (agent, task) = match &plan.actions[1].step {
            Step::Do { task, .. } => (plan.actions[1].agent.clone(), task.clone()),
            Step::Move { .. } => unreachable!("action 1 of Example 3 is t1l4"),
        };
        // No bound given: one attempt each, worker2's twelve actions end at 12.
        assert_eq!(Schedule::worst_case(&vineyard(), &plan, &BTreeMap::new()).makespan, 12.0);
        // t1l4 bounded by 3 (a bound of another agent's for it changes nothing): worker2's chain, and
        // with it its last action, two units later.
        let bounds =
            BTreeMap::from([(agent, BTreeMap::from([(task.clone(), 3)])), ("r1".into(), BTreeMap::from([(task, 9)]))]);
        let s = Schedule::worst_case(&vineyard(), &plan, &bounds);
        assert_eq!(s.actions[1].attempts, vec![1.0, 2.0, 3.0]);
        assert_eq!((s.actions[17].start(), s.makespan), (13.0, 14.0));
    }

    #[test]
    fn retries_delay_the_agent_and_those_waiting_for_its_location() {
        let plan = example3();
        let mut attempts = vec![1; plan.actions.len()];
        attempts[1] = 3; // t1l4 takes three attempts
        let s = Schedule::new(&vineyard(), &plan, &attempts);
        assert_eq!(s.actions[1].attempts, vec![1.0, 2.0, 3.0]);
        assert_eq!(s.actions[2].start(), 4.0);
        assert_eq!(s.actions[6].start(), 6.0, "r1 waits for l4 to be vacated");
        // No two agents on one location: every move into a location starts after the previous
        // occupant's move out of it has ended.
        for (i, a) in plan.actions.iter().enumerate() {
            if let Step::Move { to, .. } = &a.step {
                for (j, b) in plan.actions[..i].iter().enumerate() {
                    if let Step::Move { from, .. } = &b.step
                        && from == to
                        && b.agent != a.agent
                    {
                        assert!(s.actions[i].start() >= s.actions[j].end());
                    }
                }
            }
        }
    }
}
