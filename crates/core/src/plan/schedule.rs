//! The timeline of a plan: agents act in parallel; a move takes its path's distance over the agent's
//! speed, an attempt the capability's duration (one time unit each where the spec gives none, the
//! paper's).
//!
//! The sequential plan fixes each agent's order and, through occupancy (C3), some cross-agent order: an
//! agent may enter a location only after the agent that left it before (in plan order) has finished
//! moving out. Everything else runs as early as possible. The schedule is also schedule.json, a record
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
        // For each location, when the last agent to leave it has finished leaving.
        let mut vacated: HashMap<&str, f64> = HashMap::new();
        let mut actions = Vec::with_capacity(plan.actions.len());
        for (a, &n) in plan.actions.iter().zip(attempts) {
            let mut start = ready.get(a.agent.as_str()).copied().unwrap_or(0.0);
            let duration = match &a.step {
                Step::Move { from, to } => {
                    start = start.max(vacated.get(to.as_str()).copied().unwrap_or(0.0));
                    mission.move_time(&a.agent, from, to)
                }
                Step::Do { task, .. } => mission.attempt_time(&a.agent, task),
            };
            let attempts = (0..n.max(1)).map(|k| start + f64::from(k) * duration).collect();
            let scheduled = ScheduledAction { index: a.index, agent: a.agent.clone(), attempts, duration };
            let end = scheduled.end();
            if let Step::Move { from, .. } = &a.step {
                vacated.insert(from, end);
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
