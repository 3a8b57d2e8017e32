//! Decentralised adaptation (`adapt --decentralised`), after DECIDE (Calinescu et al., 2015): with the
//! per-agent composition the mission's P from now is the product of the agents' own, so once each
//! agent holds a share of p_succ (shares whose product is at least p_succ, each at most the agent's P
//! from now) an agent that keeps its P from now at or above its share keeps the mission's guarantee
//! whatever the others do within theirs. A change to one agent's own tasks is decided by that agent
//! alone, from its own front; where no bounds of its front keep its share, the mission decides
//! (Algorithm 1) and hands out the shares anew.

use super::Adaptation;
use crate::checker::native::agent_measure;
use crate::clock::SharedClock;
use crate::error::Result;
use crate::plan::schedule::Makespan;
use crate::record::{Change, DecisionKind, Event, Explanation, ReportedSolution, Survivors, attempts_of};
use crate::search::exact::{FrontBudget, agent_pareto_front};
use std::time::Duration;

/// The most an agent's own front may take: past it, the mission decides.
const LOCAL_BUDGET: FrontBudget = FrontBudget { points: 100_000, time: Duration::from_millis(50) };

/// What a local decision leaves: "none" or "A1", by whom; or why the mission must decide.
pub(super) enum Local {
    Decided(DecisionKind, String),
    Escalated(String),
    /// Not an agent's own change, or not decentralised.
    Mission,
}

impl Adaptation {
    /// Each agent's share of p_succ from the deployed plan at `time`: its P from now times the same
    /// root of the slack p_succ / P (made a hair stricter so that the rounded product of the shares
    /// stays at or above p_succ). None where the plan does not reach p_succ from now: then every
    /// change goes to the mission.
    pub(super) fn share_out(&mut self, time: f64) -> Result<()> {
        self.shares.clear();
        if !self.config.decentralised {
            return Ok(());
        }
        let now = self.snapshot(time);
        let rest = now.remaining()?;
        let Some(vector) = rest.attempts(self.deployed()) else { return Ok(()) };
        let own: Vec<(String, f64)> =
            rest.model.agents.iter().map(|a| (a.agent.clone(), agent_measure(a, &vector[a.genes.clone()]).0)).collect();
        let p: f64 = own.iter().map(|(_, p)| p).product();
        let p_succ = self.mission.requirements.mission_probability_of_success;
        if own.is_empty() || p <= 0.0 || p < p_succ {
            return Ok(());
        }
        let n = own.len() as f64;
        let factor = (p_succ / p).powf(1.0 / n) * (1.0 + 4.0 * n * f64::EPSILON);
        self.shares = own.into_iter().map(|(agent, p)| (agent, (p * factor).min(p))).collect();
        Ok(())
    }

    /// The agent whose own tasks every change of the set is about, where it holds a share.
    fn own_agent<'a>(&self, set: &'a [Event]) -> Option<&'a str> {
        let agent = |e: &'a Event| match &e.change {
            Change::TaskFailure { agent, .. }
            | Change::AgentProbability { agent, .. }
            | Change::AgentTypeProbability { agent, .. } => Some(agent.as_str()),
            _ => None,
        };
        let first = agent(set.first()?)?;
        set.iter().all(|e| agent(e) == Some(first)).then_some(first).filter(|a| self.shares.contains_key(*a))
    }

    /// The agent's own decision on a change to its own tasks: "none" while its P from now keeps its
    /// share, else A1 to the bounds of its own front from now that keep it (chosen by `--prefer`,
    /// the others' bounds as they are), else an escalation saying why.
    pub(super) fn decide_locally(
        &mut self,
        time: f64,
        set: &[Event],
        why: &mut Explanation,
        clock: &SharedClock,
    ) -> Result<Local> {
        let Some(agent) = self.own_agent(set).map(str::to_string) else { return Ok(Local::Mission) };
        let share = self.shares[&agent];
        let now = self.snapshot(time);
        // A task gamma now forbids, or a lost agent, is the mission's to re-plan.
        if self.stranded(time).is_some() || now.undone_tasks().any(|(_, a, t)| !self.mission.can_allocate(a, t)) {
            return Ok(Local::Mission);
        }
        let rest = now.remaining()?;
        let Some(k) = rest.model.agents.iter().position(|a| a.agent == agent) else {
            why.trigger = format!("{agent} has no task left: its share is kept");
            return Ok(Local::Decided(DecisionKind::None, agent));
        };
        let model = &rest.model.agents[k];
        let genes = model.genes.clone();
        // The deployed bounds from now (a task failed past its bound has none left).
        let mut vector: Vec<u32> = attempts_of(&rest.model, self.deployed())?
            .iter()
            .zip(&rest.used)
            .map(|(n, u)| n.saturating_sub(*u))
            .collect();
        let requirements = &self.mission.requirements;
        let start = self.start;
        let totals = |v: &[u32]| rest.totals(&crate::record::attempts_by_agent(&rest.model, v));
        let worst = |v: &[u32]| start + now.makespan(&totals(v)).worst_case;
        // A schedule per candidate only where a worst-case deadline asks for it.
        let in_time =
            |v: &[u32]| requirements.worst_case_deadline.is_none() || requirements.meets_worst_case_deadline(worst(v));
        let kept = vector[genes.clone()].iter().all(|&n| n >= 1);
        let p = if kept { agent_measure(model, &vector[genes.clone()]).0 } else { 0.0 };
        let share_text = format!(
            "{agent}'s share {share:.6} of p_succ {}",
            crate::template::number(requirements.mission_probability_of_success)
        );
        if kept && p >= share && in_time(&vector) {
            why.trigger = format!("{agent}'s P from now {p:.6} keeps {share_text}");
            return Ok(Local::Decided(DecisionKind::None, agent));
        }
        why.trigger = match kept {
            true => format!("{agent}'s P from now {p:.6} fell below {share_text}"),
            false => format!("{agent}'s bounds are no longer consistent with the progress ({share_text})"),
        };
        let front = match agent_pareto_front(&rest.model, k, LOCAL_BUDGET, clock) {
            Ok(front) => front,
            Err(e) => {
                return Ok(Local::Escalated(format!("{}; {agent}'s own front exceeds its budget ({e})", why.trigger)));
            }
        };
        let best = front.iter().map(|s| s.probability_of_success).fold(0.0, f64::max);
        let candidates: Vec<(Vec<u32>, crate::search::Solution)> = front
            .into_iter()
            .filter(|s| s.probability_of_success >= share)
            .filter_map(|s| {
                vector[genes.clone()].copy_from_slice(&s.attempts);
                in_time(&vector).then(|| (vector.clone(), s))
            })
            .collect();
        why.survivors =
            vec![Survivors { step: format!("bounds of {agent}'s front keeping its share"), left: candidates.len() }];
        why.rule = Some(format!("--prefer {}", self.config.search.preference));
        let own: Vec<crate::search::Solution> = candidates.iter().map(|(_, s)| s.clone()).collect();
        let Some(j) = self.config.search.preference.select(&own, share, &|j| worst(&candidates[j].0)) else {
            let reason = match best {
                0.0 => "one of its tasks has no attempt left".to_string(),
                _ => format!("no bounds of its own front keep it (its best P from now {best:.6})"),
            };
            return Ok(Local::Escalated(format!("{}; {reason}", why.trigger)));
        };
        let chosen = &candidates[j].0;
        // The others keep their shares, so the mission keeps p_succ; checked, not assumed.
        let Some(mission) = rest.evaluate(std::slice::from_ref(chosen))?.pop() else { return Ok(Local::Mission) };
        if !mission.feasible(requirements.mission_probability_of_success) {
            let p = mission.probability_of_success;
            return Ok(Local::Escalated(format!(
                "{}; with its new bounds the mission's P from now {p:.6} falls below p_succ",
                why.trigger
            )));
        }
        let mut max_attempts = self.deployed().max_attempts.clone();
        let totals = totals(chosen);
        for gene in &rest.model.genes[genes] {
            if let Some(n) = totals.get(&gene.agent).and_then(|m| m.get(&gene.task)) {
                max_attempts.entry(gene.agent.clone()).or_default().insert(gene.task.clone(), *n);
            }
        }
        let m = now.makespan(&max_attempts);
        let solution = ReportedSolution {
            probability_of_success: mission.probability_of_success,
            expected_cost: mission.expected_cost,
            feasible: true,
            merged: None,
            makespan: Some(Makespan { nominal: start + m.nominal, worst_case: start + m.worst_case }),
            max_attempts,
        };
        drop(now);
        // Its bounds join the set, where a later A1 weighs them like any other.
        self.set.push(solution);
        self.deployed = self.set.len() - 1;
        Ok(Local::Decided(DecisionKind::A1, agent))
    }
}
