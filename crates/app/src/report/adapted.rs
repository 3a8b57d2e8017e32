//! The report after `adapt`: the plan deployed last beside the one deployed first, where it lies on
//! the front it was chosen from, and the timeline of what ran until each re-plan followed by that plan.

use super::svg;
use crate::error::Result;
use crate::mission::Mission;
use crate::plan::{Plan, Step};
use crate::record::{AdaptationLog, Change, Decision, ParetoReport, ReportedSolution};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};

/// A run's adaptation log, and the re-plan whose plan it deployed last, if an A3's.
pub struct Adapted {
    pub log: AdaptationLog,
    pub replan: Option<Replan>,
}

/// An A3's folder (`a3-t<time>`) as the report needs it.
pub struct Replan {
    pub folder: String,
    pub mission: Mission,
    pub plan: Plan,
    pub report: ParetoReport,
}

/// What the page says of the plan deployed last.
#[derive(Serialize)]
pub struct Last {
    pub time: String,
    pub decision: String,
    /// Its file in the run folder (plan.json, or an A3's).
    pub plan: String,
    pub p: String,
    pub e: String,
    pub makespan: String,
    /// Where it lies on a front, or why it lies on none.
    pub front: String,
    /// The UNSAFE and DEGRADED marks of the last decision.
    pub marks: Vec<String>,
}

/// The figures and words the page shows after adaptation.
pub struct View {
    pub last: Last,
    /// The run's solution deployed last (its index in pareto.json), where that plan is the run's.
    pub on_run_front: Option<usize>,
    /// The front of the re-plan deployed last, the plan marked where it is one of its solutions.
    pub replan_front: Option<String>,
    pub timeline: String,
}

/// The folder's adaptation log with the re-plan whose plan it deployed last, where that is an A3's
/// (the reader checked the log and read that plan's folder).
pub fn of(folder: &crate::run_folder::RunFolder, log: AdaptationLog) -> Adapted {
    let last = log.decisions.last().and_then(|d| d.deployed.plan.as_deref());
    let replan = last.and_then(|file| folder.replans.get(file)).map(|r| Replan {
        folder: r.file.trim_end_matches("/plan.json").to_string(),
        mission: r.mission.clone(),
        plan: r.plan.clone(),
        report: r.report.clone(),
    });
    Adapted { log, replan }
}

/// The view of the plan deployed last; none before the first decision.
pub fn view(run: (&Mission, &Plan, &ParetoReport), adapted: &Adapted) -> Result<Option<View>> {
    let decisions = &adapted.log.decisions;
    let Some(last) = decisions.last() else { return Ok(None) };
    // A re-plan adopted is where the deployed plan's file changes.
    let mut file = "plan.json";
    let mut replans = Vec::new();
    for (k, d) in decisions.iter().enumerate() {
        if let Some(f) = d.deployed.plan.as_deref().filter(|f| *f != file) {
            file = f;
            replans.push(k);
        }
    }
    let (mission, plan, front) = match &adapted.replan {
        Some(r) => (&r.mission, &r.plan, &r.report),
        None if file == "plan.json" => run,
        // A3's files were not kept: the plan deployed last cannot be drawn.
        None => return Ok(None),
    };
    let start = replans.last().map_or(0.0, |&k| decisions[k].time + 1.0);
    let since = replans.last().map_or(0, |&k| k + 1);
    let failures = failures(plan, &decisions[since..]);
    let bounds: Vec<u32> = plan
        .actions
        .iter()
        .map(|a| match &a.step {
            Step::Move { .. } => 1,
            Step::Do { task, .. } => {
                last.deployed.max_attempts.get(&a.agent).and_then(|m| m.get(task)).copied().unwrap_or(1)
            }
        })
        .collect();
    let executed: Vec<_> = decisions.iter().flat_map(|d| d.executed.iter().cloned()).collect();
    let acting: std::collections::BTreeSet<&str> =
        executed.iter().map(|e| e.agent.as_str()).chain(plan.actions.iter().map(|a| a.agent.as_str())).collect();
    let idle: Vec<&str> = run.0.agents.iter().map(|a| a.id.as_str()).filter(|a| !acting.contains(a)).collect();
    let times: Vec<f64> = replans.iter().map(|&k| decisions[k].time).collect();
    let timeline = svg::adapted_gantt_svg(mission, &executed, &times, (plan, start), &failures, &bounds, &idle)?;

    let index = position(front, &last.deployed.max_attempts);
    let on_run_front = index.filter(|_| adapted.replan.is_none());
    // The re-plan's own choice is not ringed: only the plan deployed last is marked on its front.
    let replan_front = adapted
        .replan
        .as_ref()
        .map(|r| {
            let (shown, numbers) = super::html::displayed(&r.report, index);
            let last = index.and_then(|i| numbers.iter().position(|&n| n == i));
            svg::pareto_svg(&ParetoReport { deployed: None, ..shown }, &numbers, last)
        })
        .transpose()?;
    let origin = match &adapted.replan {
        Some(r) => format!("the front of the re-plan in {}", r.folder),
        None => "the run's front".to_string(),
    };
    let front = match index {
        Some(i) => format!("solution #{i} of {origin}, marked there"),
        None => format!(
            "re-synthesised for the rest of the mission (A2): its bounds are no solution of {origin}, and its P and E from {} are no point of it",
            crate::template::number(last.time)
        ),
    };
    let number = crate::template::number;
    Ok(Some(View {
        last: Last {
            time: number(last.time),
            decision: last.decision.to_string(),
            plan: file.to_string(),
            p: last.probability_of_success.map(|p| format!("{p:.9}")).unwrap_or_else(|| "–".into()),
            e: last.expected_cost.map(|e| format!("{e:.6}")).unwrap_or_else(|| "–".into()),
            makespan: last
                .makespan
                .map(|m| format!("{} nominal, {} worst case", number(m.nominal), number(m.worst_case)))
                .unwrap_or_default(),
            front,
            marks: last.marks(),
        },
        on_run_front,
        replan_front,
        timeline,
    }))
}

/// Failed attempts reported on each action of `plan` by the decisions since it was deployed.
fn failures(plan: &Plan, decisions: &[Decision]) -> Vec<u32> {
    // Each (agent, task)'s first action, looked up: a log can report any number of failures.
    let mut action: HashMap<(&str, &str), usize> = HashMap::new();
    for (i, a) in plan.actions.iter().enumerate() {
        if let Step::Do { task, .. } = &a.step {
            action.entry((a.agent.as_str(), task.as_str())).or_insert(i);
        }
    }
    let mut failures = vec![0u32; plan.actions.len()];
    for change in decisions.iter().flat_map(|d| &d.changes) {
        if let Change::TaskFailure { agent, task } = change
            && let Some(&i) = action.get(&(agent.as_str(), task.as_str()))
        {
            failures[i] = failures[i].saturating_add(1);
        }
    }
    failures
}

/// The solution whose bounds are these.
fn position(front: &ParetoReport, bounds: &BTreeMap<String, BTreeMap<String, u32>>) -> Option<usize> {
    front.solutions.iter().position(|s: &ReportedSolution| s.max_attempts == *bounds)
}
