//! What p_succ asks of an allocation. A plan's best P is at its largest bounds (every factor below
//! grows with n), so with R(a, t) the spec's number_of_retries (the most attempts),
//! P = product over the plan's tasks t, done by agent a, of 1 - (1 - p(a, t))^R(a, t), exactly.
//! That gives the best P any allocation can reach (checked before planning) and the risk budget of the
//! p_succ-aware PDDL (S1), whose plans S2 checks again by this closed form.

use super::{Mission, Reach};
use crate::closed_form::success;
use crate::error::{Error, Result};
use crate::template::number;

/// 1 - (1 - p)^R for the agent and task (0 if the agent has no capability for it).
pub fn best_factor(mission: &Mission, agent: &str, task: &str) -> f64 {
    mission.capability(agent, task).map_or(0.0, |c| success(c.probability_of_success, f64::from(c.max_attempts)))
}

/// The best P of an allocation, given as (agent, task) pairs.
pub fn probability_of<'a>(mission: &Mission, allocation: impl IntoIterator<Item = (&'a str, &'a str)>) -> f64 {
    allocation.into_iter().map(|(a, t)| best_factor(mission, a, t)).product()
}

/// The best P over all allocations, and each task's best factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Reachable {
    pub probability: f64,
    /// (task, the largest factor of an agent that may do it), in the mission's task order.
    pub factors: Vec<(String, f64)>,
}

/// Tasks are independent in P, so the best allocation gives each task the agent with the largest
/// factor among those that may do it (PSuccess >= gamma, C4) and can reach its location (C1).
pub fn best_reachable(mission: &Mission) -> Reachable {
    let reach = Reach::new(mission);
    let factors: Vec<(String, f64)> = mission
        .tasks
        .iter()
        .map(|t| {
            let best = mission
                .agents
                .iter()
                .filter(|a| reach.may_do(&a.id, &t.id))
                .map(|a| best_factor(mission, &a.id, &t.id))
                .fold(0.0, f64::max);
            (t.id.clone(), best)
        })
        .collect();
    Reachable { probability: factors.iter().map(|(_, f)| f).product(), factors }
}

/// Tasks named in the message, at most.
const NAMED: usize = 5;

/// Exit 5 (NoFeasible) when no allocation can reach p_succ, naming the best P and the tasks that
/// limit it (best factor below 1, smallest first).
pub fn check_reachable(mission: &Mission) -> Result<()> {
    let p_succ = mission.requirements.mission_probability_of_success;
    let best = best_reachable(mission);
    if best.probability >= p_succ {
        return Ok(());
    }
    let mut limiting: Vec<&(String, f64)> = best.factors.iter().filter(|(_, f)| *f < 1.0).collect();
    limiting.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut named: Vec<String> =
        limiting.iter().take(NAMED).map(|(t, f)| format!("{} {}", super::symbols::quoted(t), number(*f))).collect();
    if limiting.len() > NAMED {
        named.push(format!("and {} more", limiting.len() - NAMED));
    }
    Err(Error::NoFeasible(format!(
        "no allocation can reach P >= {p_succ}: the best is P = {:.9} (limited by {})",
        best.probability,
        named.join(", ")
    )))
}

/// The risk budget of the p_succ-aware PDDL: do_task adds risk(a, t) = -ln(1 - (1 - p)^R), and the
/// goal asks for a total of at most `bound` = -ln(p_succ), i.e. the plan's best P >= p_succ.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskBudget {
    pub bound: f64,
}

impl RiskBudget {
    pub fn new(mission: &Mission) -> RiskBudget {
        RiskBudget { bound: -mission.requirements.mission_probability_of_success.ln() }
    }

    /// The risk of one task done by one agent. A factor whose risk alone exceeds the bound (including
    /// 0, whose risk is infinite) is written as bound + 1: risks are never negative, so that excludes
    /// the same plans and keeps every number finite.
    pub fn risk(&self, mission: &Mission, agent: &str, task: &str) -> f64 {
        let failure = mission
            .capability(agent, task)
            .map_or(1.0, |c| (1.0 - c.probability_of_success).powi(c.max_attempts.try_into().unwrap_or(i32::MAX)));
        // -ln(1 - failure), accurate when failure is small.
        let risk = -(-failure).ln_1p();
        if risk <= self.bound { risk.max(0.0) } else { self.bound + 1.0 }
    }

    /// The bound after `k` plans at the rounding edge (accepted by the planner's float sum, below
    /// p_succ by the closed form): smaller by a relative margin growing 16-fold a try, from
    /// (tasks + 2) * 16 ulps, above the error of summing `tasks` rounded logarithms; k = 0 is the bound.
    pub fn tightened(&self, mission: &Mission, k: u32) -> RiskBudget {
        if k == 0 {
            return self.clone();
        }
        let margin = (mission.tasks.len() as f64 + 2.0) * f64::EPSILON * 16f64.powi(k as i32);
        RiskBudget { bound: self.bound * (1.0 - margin) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A line of locations l0..l3, agents at l0 (l3 cut off when `island`), tasks t1@l1, t2@l2, t3@l3.
    fn mission(p: [[f64; 3]; 3], retries: [u32; 3], gamma: f64, p_succ: f64, island: bool) -> Mission {
        let locations: Vec<_> =
            (0..4).map(|i| json!({"id": format!("l{i}"), "coordinates": {"x": i, "y": 0}})).collect();
        let paths: Vec<_> = (0..if island { 2 } else { 3 })
            .map(|i| json!({"start_location": format!("l{i}"), "end_location": format!("l{}", i + 1), "distance": 1}))
            .collect();
        let tasks: Vec<_> = (1..=3)
            .map(
                |i| json!({"id": format!("k{i}"), "instances": [{"id": format!("t{i}"), "location": format!("l{i}")}]}),
            )
            .collect();
        let agents: Vec<_> = (0..3)
            .map(|a| {
                let caps: Vec<_> = (0..3)
                    .filter(|&t| p[a][t] > 0.0)
                    .map(|t| json!({"type": format!("k{}", t + 1), "probability_of_success": p[a][t], "cost": 1, "number_of_retries": retries[a]}))
                    .collect();
                json!({"id": format!("a{a}"), "type": "robot", "initial_location": if a == 2 && island { "l3" } else { "l0" }, "tasks": caps})
            })
            .collect();
        let spec = json!({"locations": locations, "paths": paths, "tasks": tasks, "agents": agents,
            "constraints": {"mission_probability_of_success": p_succ, "min_assignment_probability": gamma}});
        Mission::parse("m", &spec.to_string()).unwrap()
    }

    /// The best P by enumerating every allocation of tasks to agents that may do them and reach them.
    fn brute_force(m: &Mission) -> f64 {
        let n = m.agents.len();
        let mut best = 0.0f64;
        for code in 0..n.pow(m.tasks.len() as u32) {
            let allocation: Vec<(&str, &str)> = m
                .tasks
                .iter()
                .enumerate()
                .map(|(i, t)| (m.agents[code / n.pow(i as u32) % n].id.as_str(), t.id.as_str()))
                .collect();
            let allowed = allocation.iter().all(|(a, t)| {
                let start = &m.agent(a).unwrap().location;
                let reachable = m.reachable(m.location(start).unwrap());
                m.can_allocate(a, t) && reachable[m.location(&m.task(t).unwrap().location).unwrap()]
            });
            if allowed {
                best = best.max(probability_of(m, allocation));
            }
        }
        best
    }

    #[test]
    fn the_best_reachable_p_is_the_best_allocation() {
        let cases = [
            ([[0.8, 0.9, 0.7], [0.95, 0.6, 0.99], [0.4, 0.99, 0.999]], [1, 2, 3], 0.5, false),
            // gamma rules out a2's 0.4 and a1's 0.6; with the island, a2 alone reaches t3 (l3).
            ([[0.8, 0.9, 0.7], [0.95, 0.6, 0.99], [0.4, 0.99, 0.999]], [2, 1, 1], 0.65, true),
            ([[1.0, 0.3, 0.0], [0.5, 1.0, 0.9], [0.0, 0.2, 0.6]], [3, 1, 2], 0.1, true),
        ];
        for (p, r, gamma, island) in cases {
            let m = mission(p, r, gamma, 0.9, island);
            let best = best_reachable(&m);
            assert_near!(best.probability, brute_force(&m), 1e-12, "{best:?} vs {}", brute_force(&m));
        }
    }

    #[test]
    fn an_unreachable_p_succ_names_the_best_p_and_the_limiting_tasks() {
        let m = mission([[0.8, 0.9, 0.7], [0.95, 0.6, 0.99], [0.4, 0.99, 0.999]], [1, 1, 1], 0.5, 0.99, false);
        // t1: max(0.8, 0.95) = 0.95; t2: 0.99 (a2); t3: 0.999 (a2).
        let expected = 0.95 * 0.99 * 0.999;
        let message = check_reachable(&m).unwrap_err().to_string();
        assert!(
            message.starts_with(&format!(
                "no allocation can reach P >= 0.99: the best is P = {expected:.9} (limited by \"t1\" 0.95, \"t2\" 0.99, \"t3\" 0.999)"
            )),
            "{message}"
        );
        let reachable = mission([[0.8, 0.9, 0.7], [0.95, 0.6, 0.99], [0.4, 0.99, 0.999]], [3, 3, 3], 0.5, 0.99, false);
        assert!(check_reachable(&reachable).is_ok());
    }

    #[test]
    fn risks_sum_to_minus_ln_p_and_stay_finite() {
        let m = mission([[1.0, 0.9, 0.0], [0.5, 0.6, 0.99], [0.0, 0.2, 0.6]], [1, 2, 1], 0.1, 0.9, false);
        let budget = RiskBudget::new(&m);
        assert_eq!(budget.bound, -(0.9f64.ln()));
        assert_eq!(budget.risk(&m, "a0", "t1"), 0.0);
        let r = budget.risk(&m, "a1", "t3");
        assert!((r + (1.0 - 0.01f64 * 0.01).ln()).abs() < 1e-15, "{r}");
        // a0 cannot do t3, and a2's t2 alone (risk -ln 0.2) exceeds the bound: both become bound + 1.
        assert_eq!(budget.risk(&m, "a0", "t3"), budget.bound + 1.0);
        assert_eq!(budget.risk(&m, "a2", "t2"), budget.bound + 1.0);
        assert_eq!(budget.tightened(&m, 0), budget);
        assert!(budget.tightened(&m, 1).bound < budget.bound);
    }
}
