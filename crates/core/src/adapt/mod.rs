//! Runtime adaptation (A1-A3): Algorithm 1 of the paper, run on the knowledge an earlier run left
//! (spec.json, plan.json, pareto.json) and on the execution state that the monitored events advance.
//!
//! Events are C1 `task_failure` (agent, task), C2 `mission_probability` (p_succ), C3
//! `assignment_threshold` (gamma) and C4 `agent_probability` (agent, task, PSuccess), one per JSON line
//! or in a JSON array. Each gets a [`Decision`]: "none", "A1", "A2", "A3" or "no plan".
//!
//! The choices where the paper leaves one open (time, the values of the rest of the mission, one
//! REDUCE for every change, what A3 re-plans, change sets, failures that are no answers, bad events)
//! are written once, in docs/adaptation.md; `tests.rs` pins each.

mod execution;
mod local;
#[cfg(test)]
mod tests;

pub use crate::record::{AdaptationLog, Change, Decision, DecisionKind, Degraded, Deployed, Event, StageError};
pub use execution::timeline;

use crate::checker::CheckerKind;
use crate::clock::Timer;
use crate::engines::Engines;
use crate::error::{Error, Result};
use crate::mission::{Mission, ProbabilityOverride, check_fraction};
use crate::model::RetryModel;
use crate::pipeline::Artifacts;
use crate::plan::schedule::Makespan;
use crate::plan::{Plan, Step};
use crate::planner::{Engine, PlannerConfig};
use crate::record::{Explanation, Origin, ParetoReport, ReportedSolution, Survivors, attempts_of, to_json};
use crate::search::SearchConfig;
use crate::search::Solution;
use crate::stages::Stage;
use crate::template::number;
use execution::{Phase, Snapshot, unallocatable};
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone)]
pub struct AdaptConfig {
    /// S3-S4 of A2 and A3 (the native checker by default) and the plan-selection policy.
    pub search: SearchConfig,
    /// S1-S2 of A3.
    pub planner: PlannerConfig,
    /// Whether A3 may call the planner; if not, an empty PS' gives "no plan".
    pub replan: bool,
    /// The plan deployed at the start, by its index in pareto.json (default: pareto.json's `deployed`).
    pub deploy: Option<usize>,
    /// A3's files are kept by the caller, in a folder `a3-t<time>` beside pareto.json, whose plan the
    /// log then names as the one deployed (else they are not kept, and the log names none).
    pub keep_replans: bool,
    /// `--degrade`: where no plan keeps p_succ, deploy a degraded one by consent ([`Degraded`]).
    pub degrade: bool,
    /// `--decentralised`: a change to one agent's own tasks is that agent's to decide, within its
    /// share of p_succ (see `local`).
    pub decentralised: bool,
}

impl Default for AdaptConfig {
    fn default() -> Self {
        AdaptConfig {
            search: SearchConfig { checker: CheckerKind::Native, ..SearchConfig::default() },
            planner: PlannerConfig::default(),
            replan: true,
            deploy: None,
            keep_replans: false,
            degrade: false,
            decentralised: false,
        }
    }
}

/// The execution state, as the knowledge holds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct State {
    /// The time of the last event (none before the first).
    #[serde(serialize_with = "crate::record::time::whole_option")]
    pub time: Option<f64>,
    pub agents: Vec<AgentState>,
    /// Tasks of the deployed plan's mission done so far, in plan order.
    pub done_tasks: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentState {
    pub agent: String,
    /// Where the agent is once its moves done so far have ended.
    pub location: String,
    /// How many of its actions in the deployed plan are done.
    pub actions_done: usize,
    /// Failed attempts per task it has started.
    pub failures: BTreeMap<String, u32>,
    /// Its tasks not done yet, in order.
    pub tasks_left: Vec<String>,
}

/// A decision's kind, its reason where it is "no plan", and an A3's files.
type Decided = (DecisionKind, Option<String>, Option<Replanned>);

/// What an A3 plans beyond the derived mission's own: without some tasks, or for a lower p_succ
/// (both only for a degraded plan).
#[derive(Debug, Default)]
struct Scope {
    dropped: Vec<String>,
    p_succ: Option<f64>,
}

/// At most this many re-plans that drop optional tasks for one degraded decision (each bounded by
/// the planner's timeout).
const DROPPING_REPLANS: usize = 3;

/// What a change did to the verified values of the set: stale ones need A2's re-synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Values {
    Current,
    Stale,
}

/// The knowledge of the MAPE-K loop: mission, deployed plan and its Pareto set, execution state.
#[derive(Debug, Clone)]
pub struct Adaptation {
    pub(crate) config: AdaptConfig,
    /// The mission the plan was made for, with the requirements and PSuccess in force.
    mission: Mission,
    plan: Plan,
    /// When the plan's schedule starts (0, or one unit after the A3 that made it).
    pub(crate) start: f64,
    /// Failed attempts per plan action.
    failures: Vec<u32>,
    /// PS: total attempt bounds per agent and task (P and E as synthesised, from the plan's start or
    /// from the state that A2 re-synthesised it in).
    set: Vec<ReportedSolution>,
    deployed: usize,
    time: Option<f64>,
    received: usize,
    log: AdaptationLog,
    /// The deployed plan's file in the run folder: plan.json, then an A3's; none when not kept.
    plan_file: Option<String>,
    /// What the plans before this one cost (moves and attempts made), up to the A3s that ended them.
    spent_before: f64,
    /// The agents lost, each with its time.
    lost: Vec<(String, f64)>,
    /// What ran of the plan an A3 has just replaced, for its decision.
    replaced: Vec<crate::record::Executed>,
    /// `--decentralised`: each agent's share of p_succ, handed out at each mission decision (none
    /// where the deployed plan does not reach p_succ).
    shares: std::collections::BTreeMap<String, f64>,
}

/// A decision, the error of a stage that failed after the change set was recorded (the caller's exit
/// status), and an A3's files to keep, where the configuration keeps them.
#[derive(Debug)]
pub struct Applied {
    pub decision: Decision,
    pub failure: Option<Error>,
    pub replanned: Option<Replanned>,
}

/// What an A3 made: the folder's name (`a3-t<time>`) and what a run folder holds.
#[derive(Debug)]
pub struct Replanned {
    pub folder: String,
    pub artifacts: Artifacts,
}

impl Adaptation {
    /// The knowledge an earlier run left (its mission, plan and pareto.json): the deployed solution is
    /// the configuration's, else the run's; `run` names the run in a message.
    pub fn of_run(
        mission: Mission,
        plan: Plan,
        report: ParetoReport,
        config: AdaptConfig,
        run: &str,
    ) -> Result<Adaptation> {
        let deployed = config
            .deploy
            .or(report.deployed)
            .ok_or_else(|| Error::NoFeasible(format!("{run}: the run deployed no plan (no solution is feasible)")))?;
        Adaptation::new(mission, plan, report.solutions, deployed, config)
    }

    /// Knowledge from parts: the plan must replay against the mission and every solution bound every
    /// task of the plan.
    pub fn new(
        mission: Mission,
        plan: Plan,
        set: Vec<ReportedSolution>,
        deployed: usize,
        config: AdaptConfig,
    ) -> Result<Adaptation> {
        plan.replay(&mission)?;
        let model = RetryModel::new(&mission, &plan)?;
        for s in &set {
            model.check_attempts(&attempts_of(&model, s)?)?;
        }
        if deployed >= set.len() {
            return Err(Error::invalid(
                "deploy",
                format!("{deployed} is not the index of one of the {} solutions", set.len()),
            ));
        }
        let failures = vec![0; plan.actions.len()];
        let start = crate::record::Start { solution: deployed, max_attempts: set[deployed].max_attempts.clone() };
        let mut adaptation = Adaptation {
            config,
            mission,
            plan,
            start: 0.0,
            spent_before: 0.0,
            lost: Vec::new(),
            replaced: Vec::new(),
            shares: Default::default(),
            failures,
            set,
            deployed,
            time: None,
            received: 0,
            log: AdaptationLog { start: Some(start), ..AdaptationLog::default() },
            plan_file: Some("plan.json".to_string()),
        };
        adaptation.share_out(0.0)?;
        Ok(adaptation)
    }

    /// The engine an A3 would plan with, if A3 may run.
    pub fn replan_engine(&self) -> Option<Engine> {
        self.config.replan.then(|| self.config.planner.engine.resolve())
    }

    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The deployed solution: total bounds per agent and task.
    pub fn deployed(&self) -> &ReportedSolution {
        &self.set[self.deployed]
    }

    /// The time of the last event applied.
    pub fn time(&self) -> Option<f64> {
        self.time
    }

    /// P and E of the deployed plan from the plan's start, verified by the native checker.
    pub fn verified(&self) -> Result<Solution> {
        let fresh = vec![0; self.plan.actions.len()];
        let rest = Snapshot::new(&self.mission, &self.plan, &fresh, -1.0).remaining()?;
        let bounds = rest
            .attempts(self.deployed())
            .ok_or_else(|| Error::Internal("the deployed solution lacks a bound".into()))?;
        Ok(rest.evaluate(&[bounds])?.remove(0))
    }

    /// The decisions so far.
    /// The events received so far, refused ones included: the next one's number.
    pub fn received(&self) -> usize {
        self.received
    }

    /// Counts a line of the live mode that is no event at all (too long, not text), returning its
    /// number among the events.
    pub fn count_unreadable(&mut self) -> usize {
        self.received += 1;
        self.received - 1
    }

    pub fn config(&self) -> &AdaptConfig {
        &self.config
    }

    pub fn log(&self) -> &AdaptationLog {
        &self.log
    }

    /// The execution state at the last event.
    pub fn state(&self) -> State {
        let now = self.snapshot(self.time.unwrap_or(0.0));
        let at = now.positions(false);
        let agents = self
            .mission
            .agents
            .iter()
            .map(|a| {
                let mine = || self.plan.actions.iter().enumerate().filter(|(_, x)| x.agent == a.id);
                AgentState {
                    agent: a.id.clone(),
                    location: at[a.id.as_str()].to_string(),
                    actions_done: mine().filter(|(i, _)| now.phases[*i] == Phase::Done).count(),
                    failures: mine()
                        .filter(|(i, _)| now.phases[*i] != Phase::Pending)
                        .filter_map(|(i, x)| match &x.step {
                            Step::Do { task, .. } => Some((task.clone(), self.failures[i])),
                            Step::Move { .. } => None,
                        })
                        .collect(),
                    tasks_left: now
                        .undone_tasks()
                        .filter(|(_, agent, _)| *agent == a.id)
                        .map(|(_, _, t)| t.to_string())
                        .collect(),
                }
            })
            .collect();
        let done_tasks = self
            .plan
            .actions
            .iter()
            .zip(&now.phases)
            .filter_map(|(x, p)| match &x.step {
                Step::Do { task, .. } if *p == Phase::Done => Some(task.clone()),
                _ => None,
            })
            .collect();
        State { time: self.time, agents, done_tasks }
    }

    /// Algorithm 1 for one event: a change set of one (see `apply_set`). A stage that failed after
    /// the change was recorded is this call's error (its "no plan" decision is in the log), never
    /// dropped.
    pub fn apply(&mut self, event: &Event, engines: &mut dyn Engines) -> Result<Decision> {
        let applied = self.apply_set(std::slice::from_ref(event), engines)?;
        match applied.failure {
            Some(e) => Err(e),
            None => Ok(applied.decision),
        }
    }

    /// Parses one line of the live mode, an event or a JSON array of the events of one time, and
    /// applies it as [`Adaptation::apply_set`] does; a blank line is no event. A set at the time of the
    /// set before is refused: one instant, one decision.
    pub fn apply_line(&mut self, line: &str, engines: &mut dyn Engines) -> Result<Option<Applied>> {
        if line.trim().is_empty() {
            return Ok(None);
        }
        let set = match parse_line(line, self.received) {
            Ok(set) => set,
            Err((e, count)) => {
                self.received += count;
                return Err(e);
            }
        };
        if let Some(last) = self.log.decisions.last().map(|d| d.time).filter(|&t| set[0].time == t) {
            let error = decided_already(self.received, last);
            self.received += set.len();
            return Err(error);
        }
        self.apply_set(&set, engines).map(Some)
    }

    /// Algorithm 1 for one change set, the events of one time: each is checked on the state that the
    /// ones before it make, then one decision is made on the state after all of them, with the
    /// strongest tactic any of them needs (A3 over A2 over A1). A bad member refuses the whole set and
    /// changes nothing; a stage that fails after the set was recorded gives a "no plan" decision with
    /// its error, returned beside it (the caller's exit status).
    pub fn apply_set(&mut self, set: &[Event], engines: &mut dyn Engines) -> Result<Applied> {
        let clock = Timer::start(engines.clock());
        let first = self.received;
        self.received += set.len();
        let Some(time) = set.first().map(|e| e.time) else {
            return Err(Error::invalid(format!("events[{first}]"), "an empty change set"));
        };
        // The set is tried on a copy of the knowledge; the log, which only grows, is not copied.
        let log = std::mem::take(&mut self.log);
        let mut next = self.clone();
        self.log = log;
        let mut values = Values::Current;
        for (k, event) in set.iter().enumerate() {
            let place = format!("events[{}]", first + k);
            if event.time != time {
                return Err(Error::invalid(
                    format!("{place}.time"),
                    format!(
                        "{} differs from the set's time {time}: a change set is the events of one time",
                        event.time
                    ),
                ));
            }
            next.check(&place, event)?;
            next.time = Some(time);
            if next.learn(event) == Values::Stale {
                values = Values::Stale;
            }
        }
        next.log = std::mem::take(&mut self.log);
        *self = next;
        // From here on the knowledge has changed, so every outcome, a failure included, is a decision.
        let mut stages = Vec::new();
        let before = self.deployed().max_attempts.clone();
        // Tasks done by the time, in the plan before the decision (an A3's plan has none of them).
        let done_before: Vec<String> = {
            let now = self.snapshot(time);
            self.mission.tasks.iter().filter(|t| now.is_done(&t.id)).map(|t| t.id.clone()).collect()
        };
        let mut why = Explanation::default();
        let mut decided_by = None;
        let outcome = self
            .decide_locally(time, set, &mut why, engines.clock())
            .and_then(|local| match local {
                local::Local::Decided(kind, agent) => {
                    decided_by = Some(agent);
                    Ok((kind, None, None))
                }
                local::Local::Escalated(reason) => {
                    let decided = self.decide(time, values, &mut stages, &mut why, engines);
                    why.trigger = format!("{reason}: escalated to the mission, {}", why.trigger);
                    decided
                }
                local::Local::Mission => self.decide(time, values, &mut stages, &mut why, engines),
            })
            .and_then(|decided| match decided {
                (DecisionKind::NoPlan, Some(reason), replanned) if self.config.degrade => {
                    self.degrade(time, &mut stages, reason, replanned, engines)
                }
                decided => Ok((decided, None)),
            })
            .and_then(|((decision, reason, replanned), degraded)| {
                let measured = match decision {
                    DecisionKind::NoPlan => None,
                    _ => self.deployed_measure(time)?,
                };
                Ok((decision, reason, measured, replanned, degraded))
            });
        let (decision, reason, measured, replanned, degraded, failure) = match outcome {
            Ok((decision, reason, measured, replanned, degraded)) => {
                (decision, reason, measured, replanned, degraded, None)
            }
            Err(e) => (DecisionKind::NoPlan, None, None, None, None, Some(e)),
        };
        // A mission decision hands out the shares anew (a model that cannot be built leaves none,
        // so that every later change goes to the mission).
        if decided_by.is_none() && self.share_out(time).is_err() {
            self.shares.clear();
        }
        let decision = Decision {
            time,
            changes: set.iter().map(|e| e.change.clone()).collect(),
            decision,
            stages,
            probability_of_success: measured.as_ref().map(|s| s.probability_of_success),
            expected_cost: measured.as_ref().map(|s| s.expected_cost),
            latency_ms: clock.seconds() * 1e3,
            reason,
            error: failure.as_ref().map(StageError::from),
            deployed: Deployed { plan: self.plan_file.clone(), max_attempts: self.deployed().max_attempts.clone() },
            makespan: measured.as_ref().map(|_| {
                let m = self.snapshot(time).makespan(&self.deployed().max_attempts);
                Makespan { nominal: self.start + m.nominal, worst_case: self.start + m.worst_case }
            }),
            unsafe_plan: self.stranded(time).is_some(),
            degraded,
            executed: std::mem::take(&mut self.replaced),
            decided_by,
            why: Some(Explanation {
                // The bounds of tasks done no longer matter (a re-synthesised set leaves them out).
                bounds: Explanation::changes(&before, &self.deployed().max_attempts)
                    .into_iter()
                    .filter(|b| !(self.snapshot(time).is_done(&b.task) || done_before.contains(&b.task)))
                    .collect(),
                spent: self.spent_before + self.snapshot(time).spent(),
                ..why
            }),
        };
        self.log.decisions.push(decision.clone());
        Ok(Applied { decision, failure, replanned: replanned.filter(|_| self.config.keep_replans) })
    }

    /// The plan's progress at an absolute time.
    fn snapshot(&self, time: f64) -> Snapshot<'_> {
        Snapshot::new(&self.mission, &self.plan, &self.failures, time - self.start)
    }

    /// Rejects a bad event before anything changes.
    fn check(&self, place: &str, event: &Event) -> Result<()> {
        if let Some(last) = self.time.filter(|&t| event.time < t) {
            return Err(Error::invalid(
                format!("{place}.time"),
                format!("{} is earlier than the previous event's time {last}", event.time),
            ));
        }
        let fraction = |value: f64, zero_allowed: bool| check_fraction(format!("{place}.value"), value, zero_allowed);
        let named = match &event.change {
            Change::TaskFailure { agent, .. }
            | Change::AgentProbability { agent, .. }
            | Change::AgentTypeProbability { agent, .. }
            | Change::AgentLost { agent } => Some(agent),
            Change::MissionProbability { .. } | Change::AssignmentThreshold { .. } => None,
        };
        if let Some((agent, at)) = named.and_then(|a| self.lost.iter().find(|(l, _)| l == a)) {
            return Err(Error::invalid(format!("{place}.agent"), format!("{agent} was lost at {at}")));
        }
        match &event.change {
            Change::AgentLost { agent } => {
                if self.mission.agent(agent).is_none() {
                    return Err(Error::invalid(format!("{place}.agent"), format!("unknown agent \"{agent}\"")));
                }
                Ok(())
            }
            Change::TaskFailure { agent, task } => {
                self.check_names(place, agent, task)?;
                let now = self.snapshot(event.time);
                let Some(i) = now.task_action(agent, task) else {
                    return Err(Error::invalid(
                        format!("{place}.task"),
                        format!("{agent} does not do {task} in the deployed plan"),
                    ));
                };
                // The attempt under way: with one time unit per attempt, the one starting at the time.
                let next = now.schedule.actions[i].attempts.last().expect("an attempt") + self.start;
                if now.phases[i] != Phase::Current || event.time < next {
                    let when = match now.phases[i] {
                        Phase::Done => "it is done".to_string(),
                        _ => format!("its next attempt starts at {next}"),
                    };
                    return Err(Error::invalid(
                        place,
                        format!("{task} is not being attempted by {agent} at time {} ({when})", event.time),
                    ));
                }
                Ok(())
            }
            Change::MissionProbability { value } | Change::AssignmentThreshold { value } => fraction(*value, false),
            Change::AgentProbability { agent, task, value } => {
                self.check_names(place, agent, task)?;
                if self.mission.capability(agent, task).is_none() {
                    let kind = &self.mission.task(task).expect("checked").task_type;
                    return Err(Error::invalid(
                        format!("{place}.task"),
                        format!("{agent} has no capability for {task} (task type {kind})"),
                    ));
                }
                fraction(*value, true)
            }
            Change::AgentTypeProbability { agent, task_type, value } => {
                let Some(a) = self.mission.agent(agent) else {
                    return Err(Error::invalid(format!("{place}.agent"), format!("unknown agent \"{agent}\"")));
                };
                if !a.capabilities.iter().any(|c| &c.task_type == task_type) {
                    return Err(Error::invalid(
                        format!("{place}.task_type"),
                        format!("{agent} has no capability for the task type \"{task_type}\""),
                    ));
                }
                fraction(*value, true)
            }
        }
    }

    fn check_names(&self, place: &str, agent: &str, task: &str) -> Result<()> {
        if self.mission.agent(agent).is_none() {
            return Err(Error::invalid(format!("{place}.agent"), format!("unknown agent \"{agent}\"")));
        }
        if self.mission.task(task).is_none() {
            return Err(Error::invalid(format!("{place}.task"), format!("unknown task \"{task}\"")));
        }
        Ok(())
    }

    /// Applies the change to the knowledge, and says what it did to the set's verified values: a C4 on
    /// a task of the plan not done yet makes them stale.
    fn learn(&mut self, event: &Event) -> Values {
        match &event.change {
            Change::TaskFailure { agent, task } => {
                let i = self.snapshot(event.time).task_action(agent, task).expect("checked");
                self.failures[i] += 1;
                Values::Current
            }
            Change::MissionProbability { value } => {
                self.mission.requirements.mission_probability_of_success = *value;
                Values::Current
            }
            Change::AgentLost { agent } => {
                self.lost.push((agent.clone(), event.time));
                Values::Current
            }
            Change::AssignmentThreshold { value } => {
                self.mission.requirements.min_assignment_probability = *value;
                Values::Current
            }
            Change::AgentProbability { agent, task, value } => {
                self.mission.overrides.retain(|o| !(&o.agent == agent && &o.task == task));
                self.mission.overrides.push(ProbabilityOverride {
                    agent: agent.clone(),
                    task: task.clone(),
                    probability_of_success: *value,
                });
                let planned = self.snapshot(event.time).undone_tasks().any(|(_, a, t)| a == agent && t == task);
                if planned { Values::Stale } else { Values::Current }
            }
            Change::AgentTypeProbability { agent, task_type, value } => {
                // The capability itself changes, for the instances planned and those an A3 may give it;
                // the instances' own overrides of the type give way to it.
                let m = &mut self.mission;
                let of_type = |t: &str| m.task(t).is_some_and(|t| &t.task_type == task_type);
                let dropped: Vec<usize> = (0..m.overrides.len())
                    .filter(|&i| &m.overrides[i].agent == agent && of_type(&m.overrides[i].task))
                    .collect();
                for i in dropped.into_iter().rev() {
                    m.overrides.remove(i);
                }
                let a = m.agents.iter_mut().find(|a| &a.id == agent).expect("checked");
                for c in a.capabilities.iter_mut().filter(|c| &c.task_type == task_type) {
                    c.probability_of_success = *value;
                }
                let m = &self.mission;
                let planned = self
                    .snapshot(event.time)
                    .undone_tasks()
                    .any(|(_, a, t)| a == agent && m.task(t).is_some_and(|t| &t.task_type == task_type));
                if planned { Values::Stale } else { Values::Current }
            }
        }
    }

    /// Lines 9-18 of Algorithm 1 on the updated knowledge; `why` gets the trigger and, for A1, how the
    /// choice went.
    fn decide(
        &mut self,
        time: f64,
        values: Values,
        stages: &mut Vec<Stage>,
        why: &mut Explanation,
        engines: &mut dyn Engines,
    ) -> Result<Decided> {
        if let Some((agent, at, left)) = self.stranded(time) {
            let reason = format!("{agent} was lost at {at} with {left} actions of the deployed plan still to do");
            why.trigger = reason.clone();
            return self.replan(time, stages, reason, &Scope::default(), engines);
        }
        let gamma = self.mission.requirements.min_assignment_probability;
        let misallocated = self
            .snapshot(time)
            .undone_tasks()
            .find(|(_, a, t)| !self.mission.can_allocate(a, t))
            .map(|(_, agent, task)| format!("{agent} may no longer be allocated {task}"));
        if let Some(reason) = misallocated {
            why.trigger = format!("gamma {}: {reason}, a task of the deployed plan still to do", number(gamma));
            return self.replan(time, stages, reason, &Scope::default(), engines);
        }
        if values == Values::Stale {
            why.trigger = "a PSuccess of a task of the deployed plan still to do changed: the set's verified values \
                           are stale"
                .into();
            if self.resynthesise(time, stages, engines)? {
                return Ok((DecisionKind::A2, None, None));
            }
            return self.replan(time, stages, "A2 found no feasible solution".into(), &Scope::default(), engines);
        }
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let now = self.snapshot(time);
        let rest = now.remaining()?;
        let (members, vectors): (Vec<usize>, Vec<Vec<u32>>) = self
            .set
            .iter()
            .enumerate()
            .filter(|(_, s)| now.consistent(s))
            .filter_map(|(i, s)| rest.attempts(s).map(|v| (i, v)))
            .unzip();
        let values = rest.evaluate(&vectors)?;
        // On the mission's clock; a member past the worst-case deadline is no choice.
        let worst_case = |k: usize| self.start + now.makespan(&self.set[members[k]].max_attempts).worst_case;
        let requirements = &self.mission.requirements;
        let in_time: Vec<usize> = match requirements.worst_case_deadline {
            None => (0..members.len()).collect(),
            Some(_) => (0..members.len()).filter(|&k| requirements.meets_worst_case_deadline(worst_case(k))).collect(),
        };
        let deployed = members.iter().position(|&i| i == self.deployed);
        why.trigger = match deployed {
            None => "the deployed plan is no longer consistent with the progress (a task has failed more often \
                     than its bound allows)"
                .into(),
            Some(k) => {
                let p = values[k].probability_of_success;
                let (verb, late) = match (values[k].feasible(p_succ), in_time.contains(&k)) {
                    (true, true) => ("still reaches", String::new()),
                    (false, _) => ("fell below", String::new()),
                    (true, false) => ("still reaches", ", but it may finish past the worst-case deadline".into()),
                };
                format!("the deployed plan's P from now {p:.6} {verb} p_succ {}{late}", number(p_succ))
            }
        };
        if deployed.is_some_and(|k| in_time.contains(&k) && values[k].feasible(p_succ)) {
            return Ok((DecisionKind::None, None, None));
        }
        why.survivors = vec![
            Survivors { step: "plans in the set".into(), left: self.set.len() },
            Survivors { step: "consistent with the progress".into(), left: members.len() },
            Survivors {
                step: "reaching p_succ from now".into(),
                left: values.iter().filter(|v| v.feasible(p_succ)).count(),
            },
        ];
        if requirements.worst_case_deadline.is_some() {
            let left = in_time.iter().filter(|&&k| values[k].feasible(p_succ)).count();
            why.survivors.push(Survivors { step: "done by the worst-case deadline".into(), left });
        }
        why.rule = Some(format!("--prefer {}", self.config.search.preference));
        let candidates: Vec<Solution> = in_time.iter().map(|&k| values[k].clone()).collect();
        let chosen =
            self.config.search.preference.select(&candidates, p_succ, &|j| worst_case(in_time[j])).map(|j| in_time[j]);
        drop(now);
        match chosen {
            Some(k) => {
                self.deployed = members[k];
                Ok((DecisionKind::A1, None, None))
            }
            None => {
                let why = match requirements.worst_case_deadline {
                    Some(d) => format!(
                        "no plan of the set is consistent with the progress, feasible and done by the worst-case \
                         deadline {}",
                        crate::template::number(d)
                    ),
                    None => "no plan of the set is consistent with the progress and feasible".into(),
                };
                self.replan(time, stages, why, &Scope::default(), engines)
            }
        }
    }

    /// A2: S3-S4 for the rest of the plan; true if a feasible solution was deployed.
    fn resynthesise(&mut self, time: f64, stages: &mut Vec<Stage>, engines: &mut dyn Engines) -> Result<bool> {
        stages.extend([Stage::S3, Stage::S4]);
        let rest = self.snapshot(time).remaining()?;
        if rest.model.genes.iter().any(|g| g.max_attempts == 0) {
            return Ok(false);
        }
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let now = self.snapshot(time);
        let start = self.start;
        let report = self.synthesise(&rest.model, p_succ, engines, &|bounds| {
            let m = now.makespan(&rest.totals(bounds));
            Makespan { nominal: start + m.nominal, worst_case: start + m.worst_case }
        })?;
        drop(now);
        // The rest's search knows no clock: the deployed plan must also be done by the worst-case
        // deadline, else the preferred one of those that are.
        let requirements = &self.mission.requirements;
        let in_time =
            |s: &ReportedSolution| s.makespan.is_none_or(|m| requirements.meets_worst_case_deadline(m.worst_case));
        let k = match report.deployed {
            Some(k) if in_time(&report.solutions[k]) => k,
            _ => {
                let eligible: Vec<usize> =
                    (0..report.solutions.len()).filter(|&i| in_time(&report.solutions[i])).collect();
                let values: Vec<Solution> = eligible
                    .iter()
                    .map(|&i| Solution {
                        attempts: Vec::new(),
                        probability_of_success: report.solutions[i].probability_of_success,
                        expected_cost: report.solutions[i].expected_cost,
                    })
                    .collect();
                let worst = |j: usize| report.solutions[eligible[j]].makespan.map_or(0.0, |m| m.worst_case);
                match self.config.search.preference.select(&values, p_succ, &worst) {
                    Some(j) => eligible[j],
                    None => return Ok(false),
                }
            }
        };
        let mut set = report.solutions;
        set.iter_mut().for_each(|s| rest.to_totals(s));
        self.set = set;
        self.deployed = k;
        Ok(true)
    }

    /// S4 on a model with the configured search and the engines' checker, as a report (with the
    /// selected solution).
    fn synthesise(
        &self,
        model: &RetryModel,
        p_succ: f64,
        engines: &mut dyn Engines,
        makespan: &dyn Fn(&BTreeMap<String, BTreeMap<String, u32>>) -> Makespan,
    ) -> Result<ParetoReport> {
        let config = &SearchConfig {
            checker: self.config.search.checker.resolve(model, self.config.search.composition).0,
            ..self.config.search.clone()
        };
        let (set, _, _) = engines.synthesise(model, config, p_succ)?;
        Ok(ParetoReport::new(
            &self.mission.name,
            model,
            &set,
            config.checker,
            config.composition,
            config.search,
            config.preference,
            makespan,
        ))
    }

    /// A3: S0-S4 for the derived mission (in the scope given), by the pipeline of a run; "no plan"
    /// when it has no plan or no feasible solution.
    fn replan(
        &mut self,
        time: f64,
        stages: &mut Vec<Stage>,
        why: String,
        scope: &Scope,
        engines: &mut dyn Engines,
    ) -> Result<Decided> {
        if !self.config.replan {
            return Ok((DecisionKind::NoPlan, Some(format!("{why}; re-planning (A3) is disabled")), None));
        }
        stages.push(Stage::S0);
        let derived = self.snapshot(time).derived_mission().without_tasks(&scope.dropped);
        let mut mission = match self.without_lost(derived) {
            Ok(mission) => mission,
            Err(reason) => return Ok((DecisionKind::NoPlan, Some(format!("{why}; {reason}")), None)),
        };
        let r = &mut mission.requirements;
        if let Some(p) = scope.p_succ {
            r.mission_probability_of_success = p;
        }
        // The deadlines count from the mission's start; the new plan starts one unit after the time.
        for d in [r.deadline.as_mut(), r.worst_case_deadline.as_mut()].into_iter().flatten() {
            *d -= time + 1.0;
            if *d < 0.0 {
                let why = format!("{why}; the deadline has passed for a plan starting at {}", time + 1.0);
                return Ok((DecisionKind::NoPlan, Some(why), None));
            }
        }
        if let Some(why) = unallocatable(&mission) {
            return Ok((DecisionKind::NoPlan, Some(why), None));
        }
        if let Err(e) = crate::planner::check_reachable(&mission, &self.config.planner) {
            return Ok((DecisionKind::NoPlan, Some(e.to_string()), None));
        }
        // The derived mission in the spec's format: what the plan replays against (export), and what
        // a user can plan again (`orchestrate run --spec a3-t<time>/spec.json`).
        let spec = to_json(&mission.to_spec())?;
        let origin = Origin::Replanned { replanned_at: time };
        let run = crate::pipeline::run(
            &mission,
            spec,
            &self.config.planner,
            &self.config.search,
            origin,
            engines.stages(),
            engines,
        );
        let artifacts = match run {
            Ok(artifacts) => {
                stages.extend(artifacts.run.stages.keys().copied());
                artifacts
            }
            Err(incomplete) => {
                stages.extend(incomplete.stages);
                return match incomplete.error {
                    // A proof that no plan exists is an answer; a timeout or a crash is a failure.
                    e @ Error::Unsolvable { .. } => Ok((DecisionKind::NoPlan, Some(e.to_string()), None)),
                    e => Err(e),
                };
            }
        };
        let folder = format!("a3-t{time}");
        let Some(k) = artifacts.report.deployed else {
            let p_succ = mission.requirements.mission_probability_of_success;
            let why = format!("no solution of the new plan reaches P >= {p_succ}");
            return Ok((DecisionKind::NoPlan, Some(why), Some(Replanned { folder, artifacts })));
        };
        Ok(self.adopt(time, Replanned { folder, artifacts }, k))
    }

    /// Deploys solution `k` of an A3's plan from one unit after the time. The mission keeps the
    /// p_succ in force (a degraded re-plan was made for a lower one).
    fn adopt(&mut self, time: f64, replanned: Replanned, k: usize) -> Decided {
        let artifacts = &replanned.artifacts;
        let p_succ = self.mission.requirements.mission_probability_of_success;
        self.spent_before += self.snapshot(time).spent();
        self.replaced = self.snapshot(time).executed(self.start);
        self.failures = vec![0; artifacts.plan.actions.len()];
        self.mission = artifacts.mission.clone();
        self.mission.requirements.mission_probability_of_success = p_succ;
        self.plan = artifacts.plan.clone();
        self.plan_file = self.config.keep_replans.then(|| format!("{}/plan.json", replanned.folder));
        self.start = time + 1.0;
        self.set = artifacts.report.solutions.clone();
        self.deployed = k;
        (DecisionKind::A3, None, Some(replanned))
    }

    /// `--degrade`, where a decision found no plan. First the fewest optional tasks left whose
    /// dropping lets an allocation reach p_succ, re-planned by A3 without them. Else the highest P
    /// at hand, below p_succ: an A3 for the best P any allocation of the rest can reach (the closed
    /// form's), then the re-plan that reached no p_succ, then the deployed plan at its largest
    /// bounds, whichever is highest. Nothing at hand (a task nobody may do): still no plan.
    fn degrade(
        &mut self,
        time: f64,
        stages: &mut Vec<Stage>,
        reason: String,
        replanned: Option<Replanned>,
        engines: &mut dyn Engines,
    ) -> Result<(Decided, Option<Degraded>)> {
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let degraded = |dropped: Vec<String>, below_p_succ| Some(Degraded { dropped, below_p_succ, p_succ });
        let (droppable, best) = self.droppable(time);
        for dropped in droppable.into_iter().take(DROPPING_REPLANS) {
            let scope = Scope { dropped, p_succ: None };
            if let decided @ (DecisionKind::A3, ..) = self.replan(time, stages, reason.clone(), &scope, engines)? {
                return Ok((decided, degraded(scope.dropped, false)));
            }
        }
        // A3 at the best reachable P (a hair below it, for rounding), unless the failed A3 reached it.
        let mut offers: Vec<Replanned> = replanned.into_iter().collect();
        let short =
            |r: &Replanned| r.artifacts.report.solutions.iter().all(|s| s.probability_of_success < best * 0.999_999);
        if best > 0.0 && offers.iter().all(short) {
            let scope = Scope { dropped: Vec::new(), p_succ: Some(best * (1.0 - 1e-9)) };
            match self.replan(time, stages, reason.clone(), &scope, engines)? {
                (DecisionKind::A3, _, Some(made)) => {
                    // Adopted for the lower p_succ; its P is the best reachable.
                    return Ok(((DecisionKind::A3, None, Some(made)), degraded(Vec::new(), true)));
                }
                (_, _, made) => offers.extend(made),
            }
        }
        let replan_best = offers.into_iter().next().and_then(|r| {
            let solutions = &r.artifacts.report.solutions;
            let k = (0..solutions.len())
                .max_by(|&i, &j| solutions[i].probability_of_success.total_cmp(&solutions[j].probability_of_success))?;
            Some((solutions[k].probability_of_success, r, k))
        });
        let own = self.largest_bounds(time)?;
        match (own, replan_best) {
            (Some(own), Some((p, r, k))) if p > own.probability_of_success => {
                Ok((self.adopt(time, r, k), degraded(Vec::new(), true)))
            }
            (Some(own), replan) => {
                let kind = self.deploy_member(own, stages);
                Ok(((kind, None, replan.map(|(_, r, _)| r)), degraded(Vec::new(), true)))
            }
            (None, Some((_, r, k))) => Ok((self.adopt(time, r, k), degraded(Vec::new(), true))),
            (None, None) => {
                let why = format!("{reason}; --degrade: no plan at hand to offer");
                Ok(((DecisionKind::NoPlan, Some(why), None), None))
            }
        }
    }

    /// Sets of optional tasks left to drop, fewest first, each letting the closed form's best
    /// allocation of the rest (the lost agents aside) reach p_succ: dropping the k least likely of
    /// them is the best drop of k. And that best P with every task kept.
    fn droppable(&self, time: f64) -> (Vec<Vec<String>>, f64) {
        let derived = self.snapshot(time).derived_mission();
        let reach = crate::mission::Reach::new(&derived);
        let factor = |t: &crate::mission::Task| {
            derived
                .agents
                .iter()
                .filter(|a| !self.lost.iter().any(|(l, _)| *l == a.id) && reach.may_do(&a.id, &t.id))
                .map(|a| crate::mission::psucc::best_factor(&derived, &a.id, &t.id))
                .fold(0.0, f64::max)
        };
        let required: f64 = derived.tasks.iter().filter(|t| !t.optional).map(factor).product();
        let mut optional: Vec<(f64, &str)> =
            derived.tasks.iter().filter(|t| t.optional).map(|t| (factor(t), t.id.as_str())).collect();
        optional.sort_by(|a, b| a.0.total_cmp(&b.0));
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let all: f64 = required * optional.iter().map(|(f, _)| f).product::<f64>();
        let sets = (1..=optional.len())
            .filter(|&k| required * optional[k..].iter().map(|(f, _)| f).product::<f64>() >= p_succ)
            .map(|k| optional[..k].iter().map(|(_, t)| t.to_string()).collect())
            .collect();
        (sets, all)
    }

    /// The deployed plan's rest at its largest bounds (its best P), where it may still run: no lost
    /// agent in it, every allocation still allowed, some chance left.
    fn largest_bounds(&self, time: f64) -> Result<Option<ReportedSolution>> {
        let now = self.snapshot(time);
        if self.stranded(time).is_some() || now.undone_tasks().any(|(_, a, t)| !self.mission.can_allocate(a, t)) {
            return Ok(None);
        }
        let rest = now.remaining()?;
        let vector: Vec<u32> = rest.model.genes.iter().map(|g| g.max_attempts).collect();
        if vector.contains(&0) {
            return Ok(None);
        }
        let Some(value) = rest.evaluate(std::slice::from_ref(&vector))?.pop() else { return Ok(None) };
        let totals = rest.totals(&crate::record::attempts_by_agent(&rest.model, &vector));
        let m = now.makespan(&totals);
        Ok(Some(ReportedSolution {
            probability_of_success: value.probability_of_success,
            expected_cost: value.expected_cost,
            feasible: false,
            merged: None,
            max_attempts: totals,
            makespan: Some(Makespan { nominal: self.start + m.nominal, worst_case: self.start + m.worst_case }),
        }))
    }

    /// Deploys bounds of the plan deployed: the set's member with them (A1), else them added to the
    /// set (A2: the rest's model checked at them).
    fn deploy_member(&mut self, solution: ReportedSolution, stages: &mut Vec<Stage>) -> DecisionKind {
        if let Some(k) = self.set.iter().position(|s| s.max_attempts == solution.max_attempts) {
            self.deployed = k;
            return DecisionKind::A1;
        }
        stages.extend([Stage::S3, Stage::S4]);
        self.set.push(solution);
        self.deployed = self.set.len() - 1;
        DecisionKind::A2
    }

    /// A lost agent with actions of the deployed plan still to do: (agent, when lost, how many).
    fn stranded(&self, time: f64) -> Option<(&str, f64, usize)> {
        let now = self.snapshot(time);
        self.lost.iter().find_map(|(agent, at)| {
            let left = (0..self.plan.actions.len())
                .filter(|&i| self.plan.actions[i].agent == *agent && now.phases[i] != Phase::Done)
                .count();
            (left > 0).then_some((agent.as_str(), *at, left))
        })
    }

    /// The derived mission without the lost agents: each gone, and the location it stands on closed
    /// with its paths (nobody may enter it). Why not, where a task is left there or another agent
    /// shares it.
    fn without_lost(&self, mission: Mission) -> std::result::Result<Mission, String> {
        if self.lost.is_empty() {
            return Ok(mission);
        }
        let mut closed: Vec<String> = Vec::new();
        for (agent, lost_at) in &self.lost {
            // Where it stopped: where its move under way then ends.
            let here = self.snapshot(*lost_at).positions(true)[agent.as_str()].to_string();
            let here = here.as_str();
            if let Some(t) = mission.tasks.iter().find(|t| t.location == here) {
                return Err(format!("{} is at {here}, where the lost {agent} stands", t.id));
            }
            if let Some(other) = mission.agents.iter().find(|a| a.location == here && &a.id != agent) {
                let other = &other.id;
                return Err(format!(
                    "the lost {agent} stands on {here} with {other}: re-planning around an agent lost on a \
                     location another shares is not supported"
                ));
            }
            closed.push(here.to_string());
        }
        let closed: Vec<&str> = closed.iter().map(String::as_str).collect();
        let keep: Vec<usize> =
            (0..mission.locations.len()).filter(|&i| !closed.contains(&mission.locations[i].as_str())).collect();
        Ok(Mission::new(
            mission.name.clone(),
            keep.iter().map(|&i| mission.locations[i].clone()).collect(),
            keep.iter().map(|&i| mission.capacities[i]).collect(),
            mission
                .paths
                .iter()
                .filter(|p| !closed.contains(&p.from.as_str()) && !closed.contains(&p.to.as_str()))
                .cloned()
                .collect(),
            mission.tasks.clone(),
            mission.agents.iter().filter(|a| !self.lost.iter().any(|(l, _)| l == &a.id)).cloned().collect(),
            mission.requirements,
            mission.overrides.clone(),
        ))
    }

    /// P and E of the deployed plan for the rest of the mission (none if it is not consistent).
    fn deployed_measure(&self, time: f64) -> Result<Option<Solution>> {
        let rest = self.snapshot(time).remaining()?;
        match rest.attempts(self.deployed()) {
            Some(v) => Ok(rest.evaluate(&[v])?.pop()),
            None => Ok(None),
        }
    }
}

/// Parses an events file into its change sets (see [`read_events`]).
pub fn parse_events(text: &str) -> Result<Vec<Vec<Event>>> {
    read_events(text)?.into_iter().collect()
}

/// The change sets of an events file: a JSON array of events, or JSON lines of events or arrays of
/// events. Consecutive events of one time form one set (a line's array is one set as given). Each set
/// is parsed on its own, so that a bad one refuses only itself and those after it, not the decisions
/// before it; an array that is not JSON is refused whole. Errors name `events[i]`, i counting events.
pub fn read_events(text: &str) -> Result<Vec<Result<Vec<Event>>>> {
    /// An entry of the file: one event, a line's array, or a line that is not JSON or repeats a key.
    enum Entry {
        One(serde_json::Value),
        Set(Vec<serde_json::Value>),
        Bad { message: String, time: Option<u64> },
    }
    let time_of = |v: &serde_json::Value| v.get("time").and_then(serde_json::Value::as_u64);
    let bad = |text: &str, message: String| Entry::Bad {
        message,
        time: serde_json::from_str::<serde_json::Value>(text).ok().as_ref().and_then(time_of),
    };
    let entry = |text: &str, alone: bool| match (serde_json::from_str(text), unique_keys(text)) {
        (Err(e), _) => bad(text, format!("malformed JSON: {e}")),
        (Ok(_), Err(message)) => bad(text, message),
        (Ok(serde_json::Value::Array(set)), Ok(())) if alone => Entry::Set(set),
        (Ok(value), Ok(())) => Entry::One(value),
    };
    let entries: Vec<Entry> = if is_one_array(text) {
        let raw: Vec<Box<serde_json::value::RawValue>> = serde_json::from_str(text).map_err(|e| {
            Error::invalid(format!("events: line {} column {}", e.line(), e.column()), format!("malformed JSON: {e}"))
        })?;
        raw.iter().map(|r| entry(r.get(), false)).collect()
    } else {
        text.lines().filter(|l| !l.trim().is_empty()).map(|l| entry(l, true)).collect()
    };
    // Each set with the index of its first event.
    let mut sets: Vec<(usize, Result<Vec<Event>>)> = Vec::new();
    let (mut index, mut pending): (usize, Vec<serde_json::Value>) = (0, Vec::new());
    let flush =
        |pending: &mut Vec<serde_json::Value>, index: &mut usize, sets: &mut Vec<(usize, Result<Vec<Event>>)>| {
            if !pending.is_empty() {
                let set = std::mem::take(pending);
                let count = set.len();
                sets.push((*index, set_from(set, *index)));
                *index += count;
            }
        };
    for entry in entries {
        match entry {
            Entry::One(value) => {
                let joins = pending.last().and_then(time_of).is_some_and(|t| time_of(&value) == Some(t));
                if !joins {
                    flush(&mut pending, &mut index, &mut sets);
                }
                pending.push(value);
            }
            Entry::Set(set) => {
                flush(&mut pending, &mut index, &mut sets);
                let count = set.len().max(1);
                sets.push((index, set_from(set, index)));
                index += count;
            }
            Entry::Bad { message, time } => {
                // A bad member of the set of its time refuses that set whole.
                let member = time.is_some() && pending.last().and_then(time_of) == time;
                if !member {
                    flush(&mut pending, &mut index, &mut sets);
                }
                let place = format!("events[{}]", index + pending.len());
                index += pending.len() + 1;
                pending.clear();
                sets.push((index, Err(Error::invalid(place, message))));
            }
        }
    }
    flush(&mut pending, &mut index, &mut sets);
    // One instant, one decision, as in the live mode: a set at the time of the set before (a line's
    // array, then an event of its time) is refused.
    let mut last = None;
    Ok(sets
        .into_iter()
        .map(|(start, set)| {
            let time = set.as_ref().ok().and_then(|s| s.first()).map(|e| e.time);
            match (set, last) {
                (Ok(_), Some(t)) if time == Some(t) => Err(decided_already(start, t)),
                (set, _) => {
                    last = time.or(last);
                    set
                }
            }
        })
        .collect())
}

/// Whether an events file is one JSON array (else JSON lines, whose first line may be an array too):
/// it opens with `[` and its first JSON value, if it parses, is all it holds. A first value that does
/// not parse makes it an array that is refused whole, with the place.
fn is_one_array(text: &str) -> bool {
    if !text.trim_start().starts_with('[') {
        return false;
    }
    let mut values = serde_json::Deserializer::from_str(text).into_iter::<serde::de::IgnoredAny>();
    match values.next() {
        Some(Ok(_)) => text[values.byte_offset()..].trim().is_empty(),
        _ => true,
    }
}

/// The refusal of a change set at a time already decided.
fn decided_already(index: usize, time: f64) -> Error {
    Error::invalid(
        format!("events[{index}].time"),
        format!("the changes of time {time} were decided already; send the changes of one time as one JSON array"),
    )
}

/// One line of the live mode: an event, or a JSON array of the events of one time. On an error, also
/// how many events the line held (to number the next line's).
fn parse_line(text: &str, index: usize) -> std::result::Result<Vec<Event>, (Error, usize)> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| (Error::invalid(format!("events[{index}]"), format!("malformed JSON: {e}")), 1))?;
    unique_keys(text).map_err(|message| (Error::invalid(format!("events[{index}]"), message), 1))?;
    let values = match value {
        serde_json::Value::Array(set) => set,
        value => vec![value],
    };
    let count = values.len().max(1);
    set_from(values, index).map_err(|e| (e, count))
}

/// Refuses JSON whose objects repeat a key (serde_json would keep the last one silently), as the spec's
/// parser refuses a repeated field: which of two values was meant is the user's to say.
fn unique_keys(text: &str) -> std::result::Result<(), String> {
    use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
    struct Unique;
    impl<'de> Deserialize<'de> for Unique {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Unique, D::Error> {
            deserializer.deserialize_any(Unique)
        }
    }
    impl<'de> Visitor<'de> for Unique {
        type Value = Unique;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("JSON")
        }
        fn visit_bool<E>(self, _: bool) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_i64<E>(self, _: i64) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_u64<E>(self, _: u64) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_f64<E>(self, _: f64) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_str<E>(self, _: &str) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_unit<E>(self) -> std::result::Result<Unique, E> {
            Ok(Unique)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Unique, A::Error> {
            while seq.next_element::<Unique>()?.is_some() {}
            Ok(Unique)
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Unique, A::Error> {
            let mut seen = std::collections::HashSet::new();
            while let Some(key) = map.next_key::<String>()? {
                if !seen.insert(key.clone()) {
                    return Err(serde::de::Error::custom(format!("duplicate key \"{key}\"")));
                }
                map.next_value::<Unique>()?;
            }
            Ok(Unique)
        }
    }
    serde_json::from_str::<Unique>(text).map(|_| ()).map_err(|e| crate::mission::strip_position(&e.to_string()))
}

/// A change set from its JSON values, the first numbered `index`.
fn set_from(values: Vec<serde_json::Value>, index: usize) -> Result<Vec<Event>> {
    if values.is_empty() {
        return Err(Error::invalid(format!("events[{index}]"), "an empty change set"));
    }
    values.into_iter().enumerate().map(|(k, v)| event_from(v, index + k)).collect()
}

/// Parses one event (a JSON object); errors name `events[index]`.
pub fn parse_event(text: &str, index: usize) -> Result<Event> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| Error::invalid(format!("events[{index}]"), format!("malformed JSON: {e}")))?;
    event_from(value, index)
}

fn event_from(value: serde_json::Value, index: usize) -> Result<Event> {
    let field = mistyped_field(&value).map(str::to_string);
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        // The change's fields are read through serde's buffer of a tagged enum, which loses their path.
        let path = match field {
            Some(field) if path == "." && e.inner().to_string().starts_with("invalid type") => field,
            _ => path,
        };
        let place = if path == "." { format!("events[{index}]") } else { format!("events[{index}].{path}") };
        Error::invalid(place, crate::mission::strip_position(&e.inner().to_string()))
    })
}

/// The first field of a change whose JSON type is not the one its name takes (ids are text, `value` a
/// number): where serde says "invalid type" without a path.
fn mistyped_field(value: &serde_json::Value) -> Option<&str> {
    let fields = value.as_object()?;
    let mistyped = |(name, v): &(&String, &serde_json::Value)| match name.as_str() {
        "agent" | "task" | "task_type" => !v.is_string(),
        "value" => !v.is_number(),
        _ => false,
    };
    fields.iter().find(mistyped).map(|(name, _)| name.as_str())
}
