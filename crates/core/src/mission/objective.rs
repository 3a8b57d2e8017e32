//! What S2 minimises: the paper's travel, travel plus the expected cost of each task by the agent
//! that does it, or the nominal makespan (when the last agent is done if every first attempt
//! succeeds, in the schedule's time: plan::schedule).
//!
//! The cost of an assignment is the expected cost of the task's attempts and give-up when its agent
//! may use its largest bound: cost * sum_{k<=n} (1-p)^k (closed_form::task_measure), which tends to
//! the cost per success, cost / p. It is what S4's E counts for a task that is reached, and the same
//! for every order, so it is linear in the assignment: a robot whose attempts are cheaper and surer
//! than a worker's gets the task unless travel outweighs the difference. S4's E weighs each task by the
//! probability that its agent gets to it, which depends on the order; the term is an upper bound on
//! that part of E, equal to it where every earlier task of the agent succeeds.

use super::Mission;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The travel of every agent's moves (the paper's).
    #[default]
    Travel,
    /// The travel plus each task's expected cost by its agent at the agent's largest bound.
    Cost,
    /// The nominal makespan: when the last agent is done if every first attempt succeeds, waits for
    /// occupied locations included.
    Makespan,
}

impl Objective {
    pub fn is_travel(&self) -> bool {
        *self == Objective::Travel
    }

    /// Whether each assignment adds its expected cost to the travel.
    pub fn adds_cost(&self) -> bool {
        *self == Objective::Cost
    }

    /// What the objective adds to the travel for `agent` doing `task` (0 for travel; None where the
    /// agent cannot do it).
    pub fn assignment(&self, mission: &Mission, agent: &str, task: &str) -> Option<f64> {
        let c = mission.capability(agent, task)?;
        Some(match self {
            Objective::Travel | Objective::Makespan => 0.0,
            Objective::Cost => crate::closed_form::task_measure(c.probability_of_success, c.cost, c.max_attempts).1,
        })
    }

    /// The objective's value of an allocation of the given travel (not the makespan's: that is the
    /// plan's schedule's).
    pub fn value<'a>(
        &self,
        mission: &Mission,
        travel: f64,
        allocation: impl IntoIterator<Item = (&'a str, &'a str)>,
    ) -> f64 {
        travel + allocation.into_iter().map(|(a, t)| self.assignment(mission, a, t).unwrap_or(0.0)).sum::<f64>()
    }

    /// No allocation's assignments add less: each task by the agent, among those gamma lets do it, for
    /// which it adds least.
    pub fn least_assignments(&self, mission: &Mission) -> f64 {
        mission
            .tasks
            .iter()
            .map(|t| {
                mission
                    .agents
                    .iter()
                    .filter(|a| mission.can_allocate(&a.id, &t.id))
                    .filter_map(|a| self.assignment(mission, &a.id, &t.id))
                    .fold(f64::INFINITY, f64::min)
            })
            .filter(|c| c.is_finite())
            .sum()
    }
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Objective::Travel => "travel",
            Objective::Cost => "cost",
            Objective::Makespan => "makespan",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_assignment_adds_its_expected_attempts_and_give_up_at_the_largest_bound() {
        let spec = r#"{"locations": [{"id": "a"}, {"id": "b"}],
            "paths": [{"start_location": "a", "end_location": "b", "distance": 2}],
            "tasks": [{"id": "t", "instances": [{"id": "t1", "location": "b"}]}],
            "agents": [{"id": "r", "initial_location": "a", "tasks": [
                {"type": "t", "probability_of_success": 0.8, "cost": 3, "number_of_retries": 2}]}],
            "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}}"#;
        let mission = Mission::parse("m", spec).unwrap();
        // Two attempts at most: the first always, the second after a failure (0.2), the give-up
        // after two (0.04).
        let expected = 3.0 * (1.0 + 0.2 + 0.04);
        crate::assert_near!(Objective::Cost.assignment(&mission, "r", "t1").unwrap(), expected, 1e-12);
        assert_eq!(Objective::Travel.assignment(&mission, "r", "t1"), Some(0.0));
        assert_eq!(Objective::Cost.assignment(&mission, "nobody", "t1"), None);
        crate::assert_near!(Objective::Cost.value(&mission, 2.0, [("r", "t1")]), 2.0 + expected, 1e-12);
        crate::assert_near!(Objective::Cost.least_assignments(&mission), expected, 1e-12);
    }
}
