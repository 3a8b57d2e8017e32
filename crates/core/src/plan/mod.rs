//! The plan of S2: the planner's ordered actions, per-agent sequences, and a replay that checks a plan
//! against the mission's constraints C1-C5.

pub mod schedule;

use crate::error::{Error, Result};
use crate::mission::Mission;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub planner: String,
    pub actions: Vec<Action>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Action {
    pub index: usize,
    pub agent: String,
    #[serde(flatten)]
    pub step: Step,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Step {
    Move { from: String, to: String },
    Do { task: String, location: String },
}

impl Plan {
    /// Agents in order of their first action; agents the plan never uses are absent.
    pub fn agents(&self) -> Vec<&str> {
        let mut seen = BTreeSet::new();
        self.actions.iter().map(|a| a.agent.as_str()).filter(|a| seen.insert(*a)).collect()
    }

    /// The agent's own actions, in plan order.
    pub fn sequence(&self, agent: &str) -> Vec<&Action> {
        self.actions.iter().filter(|a| a.agent == agent).collect()
    }

    /// (agent, task) of every task the plan does, in plan order.
    pub fn tasks(&self) -> impl Iterator<Item = (&str, &str)> {
        self.actions.iter().filter_map(|a| match &a.step {
            Step::Do { task, .. } => Some((a.agent.as_str(), task.as_str())),
            Step::Move { .. } => None,
        })
    }

    /// The distance the plan's moves cover (a move along no path counts nothing: replay refuses it).
    pub fn travel(&self, mission: &Mission) -> f64 {
        self.actions
            .iter()
            .filter_map(|a| match &a.step {
                Step::Move { from, to } => mission.distance(from, to),
                Step::Do { .. } => None,
            })
            .sum()
    }

    /// The SequentialPlan text, as unified-planning prints it.
    pub fn to_text(&self) -> String {
        let mut out = String::from("SequentialPlan:\n");
        for a in &self.actions {
            match &a.step {
                Step::Move { from, to } => out.push_str(&format!("    move({}, {from}, {to})\n", a.agent)),
                Step::Do { task, location } => out.push_str(&format!("    do_task({}, {task}, {location})\n", a.agent)),
            }
        }
        out
    }

    /// Replays the plan from the mission's initial state and checks C1-C5: every move along a path from
    /// where the agent stands (C1, C2), no two agents on one location once they have left the start
    /// (C3), each task done once by an agent allowed by gamma at the task's location (C4), and every task
    /// of the mission done (C5).
    pub fn replay(&self, mission: &Mission) -> Result<()> {
        let mut at: HashMap<&str, &str> = mission.agents.iter().map(|a| (a.id.as_str(), a.location.as_str())).collect();
        let mut count: HashMap<&str, usize> = HashMap::new();
        for l in at.values() {
            *count.entry(l).or_default() += 1;
        }
        let mut done: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, a) in self.actions.iter().enumerate() {
            let place = format!("plan.actions[{i}]");
            if a.index != i {
                return Err(Error::invalid(place, format!("index {} out of order", a.index)));
            }
            let here = *at
                .get(a.agent.as_str())
                .ok_or_else(|| Error::invalid(&place, format!("unknown agent \"{}\"", a.agent)))?;
            match &a.step {
                Step::Move { from, to } => {
                    if here != from {
                        return Err(Error::invalid(place, format!("{} is at {here}, not {from}", a.agent)));
                    }
                    if mission.distance(from, to).is_none() {
                        return Err(Error::invalid(place, format!("no path from {from} to {to}")));
                    }
                    if count.get(to.as_str()).copied().unwrap_or(0) > 0 {
                        return Err(Error::invalid(place, format!("{to} is occupied")));
                    }
                    *count.get_mut(from.as_str()).expect("agent's location is counted") -= 1;
                    *count.entry(to).or_default() += 1;
                    at.insert(&a.agent, to);
                }
                Step::Do { task, location } => {
                    let t =
                        mission.task(task).ok_or_else(|| Error::invalid(&place, format!("unknown task \"{task}\"")))?;
                    if &t.location != location || here != location {
                        return Err(Error::invalid(
                            place,
                            format!(
                                "{task} is at {}, {} is at {here}, the action says {location}",
                                t.location, a.agent
                            ),
                        ));
                    }
                    if !mission.can_allocate(&a.agent, task) {
                        return Err(Error::invalid(place, format!("{} may not be allocated {task} (C4)", a.agent)));
                    }
                    let n = done.entry(task).or_default();
                    *n += 1;
                    if *n > 1 {
                        return Err(Error::invalid(place, format!("{task} is done twice")));
                    }
                }
            }
        }
        if let Some(t) = mission.tasks.iter().find(|t| !done.contains_key(t.id.as_str())) {
            return Err(Error::invalid("plan", format!("task {} is never done (C5)", t.id)));
        }
        if let Some((agent, work, limit)) = mission.over_work(self.tasks()) {
            return Err(Error::invalid(
                "plan",
                format!("{agent}'s tasks are {work} of work, above its max_work {limit}"),
            ));
        }
        if let Some(late) = self.past_deadline(mission) {
            return Err(Error::invalid("plan", late));
        }
        Ok(())
    }

    /// Why the plan misses the mission's deadline, if it does: its nominal makespan is later.
    pub fn past_deadline(&self, mission: &Mission) -> Option<String> {
        let deadline = mission.requirements.deadline?;
        let makespan = schedule::Schedule::nominal(mission, self).makespan;
        (!mission.requirements.meets_deadline(makespan)).then(|| {
            use crate::template::number;
            format!("its nominal makespan {} is past the deadline {}", number(makespan), number(deadline))
        })
    }
}

#[cfg(test)]
pub(crate) mod tests;
