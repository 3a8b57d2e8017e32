//! adaptation.json: the decisions of one adaptation session, their atomic saving and their text table.

use crate::error::Error;
use crate::stages::Stage;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DecisionKind {
    #[serde(rename = "none")]
    None,
    A1,
    A2,
    A3,
    #[serde(rename = "no plan")]
    NoPlan,
}

impl std::fmt::Display for DecisionKind {
    /// The name adaptation.json gives it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = serde_json::to_value(self).ok().and_then(|v| v.as_str().map(str::to_string));
        f.write_str(name.as_deref().unwrap_or("?"))
    }
}

/// A monitored change at a time of the schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    #[serde(serialize_with = "super::time::whole", deserialize_with = "super::time::at_or_after_zero")]
    pub time: f64,
    #[serde(flatten)]
    pub change: Change,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "change", rename_all = "snake_case")]
pub enum Change {
    /// C1: an attempt of `task` by `agent` failed.
    TaskFailure { agent: String, task: String },
    /// C2: a new p_succ.
    MissionProbability { value: f64 },
    /// C3: a new gamma.
    AssignmentThreshold { value: f64 },
    /// C4: a new PSuccess of one agent for one task instance.
    AgentProbability { agent: String, task: String, value: f64 },
    /// C4 for every task of a type: a new PSuccess of one agent for the type (a sprayer that degrades).
    AgentTypeProbability { agent: String, task_type: String, value: f64 },
    /// An agent stops for good where it stands (where its move under way ends), blocking that location.
    AgentLost { agent: String },
}

impl Change {
    pub fn name(&self) -> &'static str {
        match self {
            Change::TaskFailure { .. } => "task_failure",
            Change::MissionProbability { .. } => "mission_probability",
            Change::AssignmentThreshold { .. } => "assignment_threshold",
            Change::AgentProbability { .. } => "agent_probability",
            Change::AgentTypeProbability { .. } => "agent_type_probability",
            Change::AgentLost { .. } => "agent_lost",
        }
    }
}

/// What one change set (the events of one time) led to. P and E are the deployed plan's for the rest
/// of the mission (null when no plan was found).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    #[serde(serialize_with = "super::time::whole")]
    pub time: f64,
    /// The change set, in the order given.
    pub changes: Vec<Change>,
    pub decision: DecisionKind,
    /// The stages re-run, in order (up to the failed one, if a stage failed).
    pub stages: Vec<Stage>,
    pub probability_of_success: Option<f64>,
    pub expected_cost: Option<f64>,
    pub latency_ms: f64,
    /// Why no plan was found: an answer (the planner proved the derived mission unsolvable, nothing
    /// feasible, a task no agent may do, re-planning disabled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The stage that failed instead of answering (planner timeout or error, checker failure): whether a
    /// plan exists is unknown. A "no plan" decision has a reason or an error, never both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<StageError>,
    /// The plan deployed after the decision (the old one after "none" and "no plan").
    pub deployed: Deployed,
    /// When that plan finishes given what has happened, on the mission's clock: nominal (every attempt
    /// from now succeeds) and worst case (every attempt its bounds allow); absent after "no plan".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub makespan: Option<crate::plan::schedule::Makespan>,
    /// Why: what the change did to the deployed plan, how the choice went, and what it changed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<Explanation>,
    /// The plan still deployed after the decision gives actions to a lost agent: it cannot be run as
    /// it stands (after a "no plan", until a re-plan succeeds).
    #[serde(default, rename = "unsafe", skip_serializing_if = "std::ops::Not::not")]
    pub unsafe_plan: bool,
    /// A plan deployed by consent (`--degrade`) where none kept p_succ with every task.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degraded: Option<Degraded>,
    /// After an A3: the actions of the plan it replaced that had started by then (the report draws
    /// what was executed before the new plan).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub executed: Vec<Executed>,
    /// `--decentralised`: the agent that decided alone, within its share of p_succ (absent where the
    /// mission decided, an escalation included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decided_by: Option<String>,
}

/// An action of a replaced plan as far as it ran, on the mission's clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Executed {
    pub agent: String,
    #[serde(flatten)]
    pub step: crate::plan::Step,
    /// Start time of each attempt made (a move has one).
    #[serde(serialize_with = "super::time::whole_list")]
    pub attempts: Vec<f64>,
    #[serde(serialize_with = "super::time::whole")]
    pub duration: f64,
    /// A task attempt under way at the re-plan: abandoned, the task left to the new plan.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub abandoned: bool,
}

/// What a degraded plan gives up: the optional tasks it drops, or p_succ itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Degraded {
    /// The optional tasks dropped from the mission (the fewest that let a re-plan keep p_succ).
    pub dropped: Vec<String>,
    /// The plan's P from now is below p_succ: the highest P at hand was deployed instead of none.
    pub below_p_succ: bool,
    /// The p_succ in force at the decision.
    pub p_succ: f64,
}

impl Degraded {
    /// The decision's line in the table.
    pub fn line(&self) -> String {
        let p_succ = crate::template::number(self.p_succ);
        if self.below_p_succ {
            format!(
                "DEGRADED: P from now below p_succ {p_succ}, the highest P at hand, deployed by consent (--degrade)"
            )
        } else {
            format!(
                "DEGRADED: {} dropped (optional) to keep p_succ {p_succ}, by consent (--degrade)",
                self.dropped.join(", ")
            )
        }
    }
}

/// A decision in words. `probability_of_success` and `expected_cost` of a decision are those of the
/// rest of the mission, from the decision's time on; `spent` is what the mission has cost so far.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Explanation {
    /// What the change did to the deployed plan (its P from now against p_succ, a task gamma now
    /// forbids to its agent, values made stale by a changed PSuccess).
    pub trigger: String,
    /// How many plans of the set were left after each step of A1's choice, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub survivors: Vec<Survivors>,
    /// The rule that chose among them (`--prefer`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rule: Option<String>,
    /// Each bound of attempts the decision changed, in total attempts (absent: the task is not the
    /// agent's in that plan).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bounds: Vec<BoundChange>,
    /// The cost of the moves made and the attempts made so far.
    pub spent: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Survivors {
    pub step: String,
    pub left: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundChange {
    pub agent: String,
    pub task: String,
    pub from: Option<u32>,
    pub to: Option<u32>,
}

impl Explanation {
    /// One line of words.
    pub fn line(&self) -> String {
        let mut parts = vec![self.trigger.clone()];
        if !self.survivors.is_empty() {
            let steps: Vec<String> = self.survivors.iter().map(|s| format!("{} {}", s.left, s.step)).collect();
            parts.push(steps.join(", "));
        }
        parts.extend(self.rule.clone());
        if !self.bounds.is_empty() {
            let show = |n: Option<u32>| n.map_or("-".to_string(), |n| n.to_string());
            let changes: Vec<String> = self
                .bounds
                .iter()
                .map(|b| format!("{}.{} {} -> {}", b.agent, b.task, show(b.from), show(b.to)))
                .collect();
            parts.push(format!("bounds {}", changes.join(", ")));
        }
        parts.push(format!("spent so far {}", crate::template::number(self.spent)));
        parts.join("; ")
    }

    /// The bounds that differ between two deployments, agent by agent and task by task.
    pub fn changes(
        old: &BTreeMap<String, BTreeMap<String, u32>>,
        new: &BTreeMap<String, BTreeMap<String, u32>>,
    ) -> Vec<BoundChange> {
        let mut keys: Vec<(&String, &String)> =
            old.iter().chain(new).flat_map(|(a, tasks)| tasks.keys().map(move |t| (a, t))).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter_map(|(a, t)| {
                let (from, to) =
                    (old.get(a).and_then(|m| m.get(t)).copied(), new.get(a).and_then(|m| m.get(t)).copied());
                (from != to).then(|| BoundChange { agent: a.clone(), task: t.clone(), from, to })
            })
            .collect()
    }
}

/// A deployed plan: its file in the run folder (none when it was not kept in a file) and each task's
/// total bound of attempts by agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deployed {
    pub plan: Option<String>,
    pub max_attempts: BTreeMap<String, BTreeMap<String, u32>>,
}

/// The mark of a decision whose plan gives actions to a lost agent.
const UNSAFE: &str = "UNSAFE: the plan deployed gives actions to a lost agent";

impl Decision {
    /// The decision's UNSAFE and DEGRADED marks, as the table words them.
    pub fn marks(&self) -> Vec<String> {
        let unsafe_mark = self.unsafe_plan.then(|| UNSAFE.to_string());
        unsafe_mark.into_iter().chain(self.degraded.as_ref().map(Degraded::line)).collect()
    }

    /// The names of the set's changes, as the table shows them ("task_failure+agent_probability").
    pub fn change_names(&self) -> String {
        self.changes.iter().map(Change::name).collect::<Vec<_>>().join("+")
    }
}

/// A failure as adaptation.json records it: the exit code its kind maps to, and its message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageError {
    pub exit_code: i32,
    pub message: String,
}

impl From<&Error> for StageError {
    fn from(e: &Error) -> Self {
        StageError { exit_code: e.exit_code(), message: e.to_string() }
    }
}

/// adaptation.json.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AdaptationLog {
    pub schema_version: super::SchemaVersion,
    /// The plan deployed when the session started (the plan deployed until the first decision).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Start>,
    pub decisions: Vec<Decision>,
}

/// The plan a session started with: solution `solution` of the run's pareto.json (`adapt --deploy`,
/// else the run's deployed one), with its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub solution: usize,
    pub max_attempts: BTreeMap<String, BTreeMap<String, u32>>,
}

impl AdaptationLog {
    /// The columns of the log's table, text and HTML alike.
    pub const COLUMNS: [&'static str; 7] =
        ["time", "change", "decision", "stages", "P[success]", "E[cost]", "latency ms"];

    /// The log as a text table, one row per decision, then the reason or error of each "no plan".
    pub fn table(&self) -> String {
        let [time, change, decision, stages, p, e, latency] = Self::COLUMNS;
        // Wider where an agent decided alone ("none by worker2").
        let w = self.decisions.iter().map(|d| d.cells()[2].len()).fold(8, usize::max);
        let mut out = format!("{time:>5}  {change:<22} {decision:<w$} {stages:<22} {p:>12} {e:>12} {latency:>10}\n");
        for d in &self.decisions {
            let [time, change, decision, stages, p, e, latency] = d.cells();
            let _ = writeln!(out, "{time:>5}  {change:<22} {decision:<w$} {stages:<22} {p:>12} {e:>12} {latency:>10}");
        }
        for d in &self.decisions {
            if let Some(e) = &d.error {
                let _ = writeln!(
                    out,
                    "at {}: {} failed (exit code {}): {}",
                    d.time,
                    d.change_names(),
                    e.exit_code,
                    e.message
                );
            } else if let Some(why) = &d.reason {
                let _ = writeln!(out, "at {}: {}: no plan: {why}", d.time, d.change_names());
            }
        }
        for d in self.decisions.iter().filter(|d| d.unsafe_plan) {
            let _ = writeln!(out, "at {}: {UNSAFE}", d.time);
        }
        for d in &self.decisions {
            if let Some(degraded) = &d.degraded {
                let _ = writeln!(out, "at {}: {}", d.time, degraded.line());
            }
        }
        for d in &self.decisions {
            if let Some(why) = &d.why {
                let _ = writeln!(out, "why at {} ({}): {}", d.time, d.cells()[2], why.line());
            }
        }
        out
    }
}

impl Decision {
    /// The decision's row of the log's table (see [`AdaptationLog::COLUMNS`]).
    pub fn cells(&self) -> [String; 7] {
        let value = |x: Option<f64>, decimals: usize| x.map_or("-".to_string(), |v| format!("{v:.decimals$}"));
        [
            self.time.to_string(),
            self.change_names(),
            match &self.decided_by {
                Some(agent) => format!("{} by {agent}", self.decision),
                None => self.decision.to_string(),
            },
            self.stages.iter().map(Stage::to_string).collect::<Vec<_>>().join(","),
            value(self.probability_of_success, 9),
            value(self.expected_cost, 6),
            format!("{:.1}", self.latency_ms),
        ]
    }
}
