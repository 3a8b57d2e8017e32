//! Where the execution of the deployed plan stands at a time: its schedule advanced by the failures
//! reported so far, the part of the plan still to run, and the retry model of that part.

use crate::checker::Composition;
use crate::checker::native::NativeChecker;
use crate::error::Result;
use crate::mission::{Agent, Mission, Reach};
use crate::model::RetryModel;
use crate::plan::schedule::{Makespan, Schedule};
use crate::plan::{Action, Plan, Step};
use crate::record::{ReportedSolution, attempts_of};
use crate::search::{Evaluator, Solution};
use std::collections::BTreeMap;

/// The timeline when each task action has taken its failed attempts so far plus one more (assumed to
/// succeed).
pub fn timeline(mission: &Mission, plan: &Plan, failures: &[u32]) -> Schedule {
    let attempts: Vec<u32> = failures.iter().map(|f| f + 1).collect();
    Schedule::new(mission, plan, &attempts)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Phase {
    /// Ended before the time.
    Done,
    /// Running at the time.
    Current,
    /// Not started.
    Pending,
}

/// The plan's progress at one time.
pub(crate) struct Snapshot<'a> {
    pub mission: &'a Mission,
    pub plan: &'a Plan,
    pub failures: &'a [u32],
    pub schedule: Schedule,
    pub phases: Vec<Phase>,
}

impl<'a> Snapshot<'a> {
    /// `t` counts from the plan's start; a negative `t` is before the plan starts.
    pub fn new(mission: &'a Mission, plan: &'a Plan, failures: &'a [u32], t: f64) -> Snapshot<'a> {
        let schedule = timeline(mission, plan, failures);
        let phases = schedule
            .actions
            .iter()
            .map(|a| {
                if a.end() <= t {
                    Phase::Done
                } else if a.start() <= t {
                    Phase::Current
                } else {
                    Phase::Pending
                }
            })
            .collect();
        Snapshot { mission, plan, failures, schedule, phases }
    }

    /// The actions started by the time, for a plan that started at `start` on the mission's clock:
    /// a move under way ends, a task attempt under way is abandoned.
    pub fn executed(&self, start: f64) -> Vec<crate::record::Executed> {
        let actions = self.plan.actions.iter().zip(&self.schedule.actions).zip(&self.phases);
        actions
            .filter(|(_, phase)| **phase != Phase::Pending)
            .map(|((a, s), phase)| crate::record::Executed {
                agent: a.agent.clone(),
                step: a.step.clone(),
                attempts: s.attempts.iter().map(|t| start + t).collect(),
                duration: s.duration,
                abandoned: *phase == Phase::Current && matches!(a.step, Step::Do { .. }),
            })
            .collect()
    }

    /// The plan action in which `agent` does `task`.
    pub fn task_action(&self, agent: &str, task: &str) -> Option<usize> {
        self.plan
            .actions
            .iter()
            .position(|a| a.agent == agent && matches!(&a.step, Step::Do { task: t, .. } if t == task))
    }

    /// (action, agent, task) of every task action not done yet.
    pub fn undone_tasks(&self) -> impl Iterator<Item = (usize, &'a str, &'a str)> + '_ {
        self.plan.actions.iter().enumerate().filter(|(i, _)| self.phases[*i] != Phase::Done).filter_map(|(i, a)| {
            match &a.step {
                Step::Do { task, .. } => Some((i, a.agent.as_str(), task.as_str())),
                Step::Move { .. } => None,
            }
        })
    }

    pub fn is_done(&self, task: &str) -> bool {
        self.plan
            .actions
            .iter()
            .zip(&self.phases)
            .any(|(a, p)| *p == Phase::Done && matches!(&a.step, Step::Do { task: t, .. } if t == task))
    }

    /// Where each agent of the mission stands once the moves started so far have ended.
    pub fn positions(&self, include_current: bool) -> BTreeMap<&'a str, &'a str> {
        let mut at: BTreeMap<&str, &str> =
            self.mission.agents.iter().map(|a| (a.id.as_str(), a.location.as_str())).collect();
        for (a, p) in self.plan.actions.iter().zip(&self.phases) {
            if let Step::Move { to, .. } = &a.step
                && (*p == Phase::Done || (include_current && *p == Phase::Current))
            {
                at.insert(&a.agent, to);
            }
        }
        at
    }

    /// The mission left to plan for A3: every agent where its current move ends, the tasks not done
    /// (a task attempt in progress is abandoned), the requirements and probabilities in force, and
    /// each work limit less the work of the tasks the agent has done.
    pub fn derived_mission(&self) -> Mission {
        let at = self.positions(true);
        let m = self.mission;
        let left = |a: &Agent| {
            a.max_work.map(|limit| {
                let done = self.plan.tasks().filter(|(by, t)| *by == a.id && self.is_done(t));
                (limit - done.filter_map(|(by, t)| m.work(by, t)).sum::<f64>()).max(0.0)
            })
        };
        Mission::new(
            m.name.clone(),
            m.locations.clone(),
            m.capacities.clone(),
            m.paths.clone(),
            m.tasks.iter().filter(|t| !self.is_done(&t.id)).cloned().collect(),
            m.agents
                .iter()
                .map(|a| Agent { location: at[a.id.as_str()].to_string(), max_work: left(a), ..a.clone() })
                .collect(),
            m.requirements,
            m.overrides.iter().filter(|o| !self.is_done(&o.task)).cloned().collect(),
        )
    }

    /// Whether a solution's bounds agree with what has happened: every task done so far needed its
    /// failed attempts plus the successful one. Bounds of done tasks may be absent (a set re-synthesised
    /// by A2 covers only the tasks left); the tasks left are checked by [`Remaining::attempts`].
    pub fn consistent(&self, solution: &ReportedSolution) -> bool {
        self.plan.actions.iter().zip(&self.phases).zip(self.failures).all(|((a, p), f)| match (&a.step, p) {
            (Step::Do { task, .. }, Phase::Done) => {
                solution.max_attempts.get(&a.agent).and_then(|m| m.get(task)).is_none_or(|&n| n > *f)
            }
            _ => true,
        })
    }

    /// What the plan has cost so far: the moves started (each ends, even for A3, which plans from where
    /// they end) and the attempts made at tasks (failed ones, and the successful one of a task done).
    pub fn spent(&self) -> f64 {
        self.plan
            .actions
            .iter()
            .zip(&self.phases)
            .zip(self.failures)
            .map(|((a, phase), &failed)| match &a.step {
                Step::Move { from, to } if *phase != Phase::Pending => self.mission.distance(from, to).unwrap_or(0.0),
                Step::Move { .. } => 0.0,
                Step::Do { task, .. } => {
                    let cost = self.mission.capability(&a.agent, task).map_or(0.0, |c| c.cost);
                    let made = failed + u32::from(*phase == Phase::Done);
                    cost * f64::from(made)
                }
            })
            .sum()
    }

    /// The plan's makespans given what has happened, on its clock: each task done with the attempts it
    /// took, each task not done at once (nominal) or with every attempt `totals` allows it in all
    /// (worst case; never fewer than it has already used).
    pub fn makespan(&self, totals: &BTreeMap<String, BTreeMap<String, u32>>) -> Makespan {
        let attempts: Vec<u32> = self
            .plan
            .actions
            .iter()
            .zip(&self.phases)
            .zip(self.failures)
            .map(|((a, phase), &failed)| match &a.step {
                Step::Do { task, .. } if *phase != Phase::Done => {
                    totals.get(&a.agent).and_then(|m| m.get(task)).copied().unwrap_or(1).max(failed + 1)
                }
                _ => failed + 1,
            })
            .collect();
        Makespan {
            nominal: self.schedule.makespan,
            worst_case: Schedule::new(self.mission, self.plan, &attempts).makespan,
        }
    }

    /// The retry model of the actions not done (the one in progress included), each task's bound
    /// reduced by the attempts it has failed.
    pub fn remaining(&self) -> Result<Remaining> {
        let kept: Vec<usize> = (0..self.plan.actions.len()).filter(|&i| self.phases[i] != Phase::Done).collect();
        let rest = Plan {
            planner: self.plan.planner.clone(),
            actions: kept
                .iter()
                .enumerate()
                .map(|(j, &i)| Action { index: j, ..self.plan.actions[i].clone() })
                .collect(),
        };
        let mut model = RetryModel::new(self.mission, &rest)?;
        let mut used = vec![0; model.genes.len()];
        for agent in &model.agents {
            for step in &agent.steps {
                if let crate::model::StepKind::Task { gene, .. } = step.kind {
                    used[gene] = self.failures[kept[step.action]];
                }
            }
        }
        for (g, &u) in model.genes.iter_mut().zip(&used) {
            g.max_attempts = g.max_attempts.saturating_sub(u);
        }
        Ok(Remaining { model, used })
    }
}

/// The first task (if any) that no agent allowed by gamma can reach.
pub(crate) fn unallocatable(mission: &Mission) -> Option<String> {
    let gamma = mission.requirements.min_assignment_probability;
    let reach = Reach::new(mission);
    mission.tasks.iter().find(|t| !mission.agents.iter().any(|a| reach.may_do(&a.id, &t.id))).map(|t| {
        format!("no agent able to reach {} can do {} with probability_of_success >= {gamma}", t.location, t.id)
    })
}

/// The retry model of the rest of the plan, and the attempts already failed per gene.
pub(crate) struct Remaining {
    pub model: RetryModel,
    pub used: Vec<u32>,
}

impl Remaining {
    /// A solution's bounds for the tasks left: its total bounds less the attempts failed, none if it
    /// misses a task or leaves a task in progress no attempt.
    pub fn attempts(&self, solution: &ReportedSolution) -> Option<Vec<u32>> {
        let total = attempts_of(&self.model, solution).ok()?;
        total.iter().zip(&self.used).map(|(n, u)| n.checked_sub(*u).filter(|&r| r >= 1)).collect()
    }

    /// Turns a solution over the remaining genes into total bounds (attempts failed added back).
    pub fn to_totals(&self, solution: &mut ReportedSolution) {
        solution.max_attempts = self.totals(&solution.max_attempts);
    }

    /// Bounds over the remaining genes as total bounds.
    pub fn totals(&self, bounds: &BTreeMap<String, BTreeMap<String, u32>>) -> BTreeMap<String, BTreeMap<String, u32>> {
        let mut totals = bounds.clone();
        for (g, u) in self.model.genes.iter().zip(&self.used) {
            if let Some(n) = totals.get_mut(&g.agent).and_then(|m| m.get_mut(&g.task)) {
                *n += u;
            }
        }
        totals
    }

    /// P and E of the rest of the mission for each vector, verified by the native checker.
    pub fn evaluate(&self, vectors: &[Vec<u32>]) -> Result<Vec<Solution>> {
        let mut checker = NativeChecker;
        Evaluator::new(&self.model, &mut checker, Composition::PerAgent).evaluate(vectors)
    }
}
