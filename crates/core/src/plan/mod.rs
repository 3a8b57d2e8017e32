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
    /// where the agent stands (C1, C2), into a location holding fewer agents than its capacity (C3; one
    /// where the spec gives none; agents that share a start may exceed it until they leave), each task done once by an agent allowed by gamma at the task's location (C4), and every task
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
                    let capacity = mission.location(to).map_or(1, |l| mission.capacities[l]) as usize;
                    let there = count.get(to.as_str()).copied().unwrap_or(0);
                    if there >= capacity {
                        let why = if capacity == 1 { "occupied".to_string() } else { format!("full ({there} agents)") };
                        return Err(Error::invalid(place, format!("{to} is {why}")));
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
        let deadline = mission.requirements.nominal_deadline()?;
        let makespan = schedule::Schedule::nominal(mission, self).makespan;
        (!mission.requirements.meets_deadline(makespan)).then(|| {
            use crate::template::number;
            format!("its nominal makespan {} is past the deadline {}", number(makespan), number(deadline))
        })
    }

    /// What each move waits for under occupancy (C3) where nothing keeps time (a behaviour tree): the
    /// moves out of its destination that other agents made before it in the plan's order, of which
    /// `needed` must be done. With capacity 1 that is every one since the location's last entry (which
    /// waited for those before); with capacity `c`, entering a location that `m` agents hold in plan
    /// order, all but `c - m - 1` of each other agent's last move out (the schedule's rule).
    pub fn rooms(&self, mission: &Mission) -> Vec<Option<Room>> {
        let mut count: HashMap<&str, u32> = HashMap::new();
        for a in &mission.agents {
            *count.entry(&a.location).or_default() += 1;
        }
        // Per location, each agent's last move out, and the last move in.
        let mut exits: HashMap<&str, BTreeMap<&str, usize>> = HashMap::new();
        let mut entered: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::with_capacity(self.actions.len());
        for (j, a) in self.actions.iter().enumerate() {
            let Step::Move { from, to } = &a.step else {
                out.push(None);
                continue;
            };
            let capacity = mission.location(to).map_or(1, |l| mission.capacities[l]);
            let since = entered.get(to.as_str()).filter(|_| capacity == 1).copied();
            let mut listed: Vec<usize> = exits
                .get(to.as_str())
                .into_iter()
                .flatten()
                .filter(|&(&by, &i)| by != a.agent && since.is_none_or(|e| i > e))
                .map(|(_, &i)| i)
                .collect();
            listed.sort_unstable();
            let holding = count.get(to.as_str()).copied().unwrap_or(0);
            let spare = capacity.saturating_sub(holding).saturating_sub(1) as usize;
            let needed = listed.len().saturating_sub(spare);
            out.push((needed > 0).then_some(Room { exits: listed, needed }));
            exits.entry(from).or_default().insert(&a.agent, j);
            entered.insert(to, j);
            let left = count.entry(from).or_default();
            *left = left.saturating_sub(1);
            *count.entry(to).or_default() += 1;
        }
        out
    }
}

/// A move's wait under occupancy: at least `needed` of the moves `exits` (plan indices) done first.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    pub exits: Vec<usize>,
    pub needed: usize,
}

#[cfg(test)]
pub(crate) mod tests;
