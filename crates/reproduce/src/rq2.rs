//! RQ2: the paper's adaptation scenario on its Example 3 plan (results/RQ2.md and RQ2.svg).
//! `measure` runs the scenario and returns its typed rows (`DecisionRow`) and facts; `render` turns
//! them into RQ2.md, and `run` draws RQ2.svg from the measured timeline.

use super::PartResult;
use super::claims::{Facts, Rq2Fact};
use super::common::*;
use super::paper;
use super::table::{Align, Row, Table};
use orchestrate::adapt::{AdaptConfig, Change, Decision, Event, parse_events};
use orchestrate::error::Result;
use orchestrate::pipeline;
use orchestrate::plan::schedule::Schedule;
use orchestrate::plan::{Plan, Step};
use orchestrate::record::adaptation::DecisionKind;
use orchestrate::report::svg::gantt_svg;
use orchestrate::search::SearchConfig;
use orchestrate::session::Session;
use orchestrate::stages::Stage;
use std::fmt::Write;

/// One decision of the scenario beside the paper's: a row of RQ2.md's table.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionRow {
    pub time: f64,
    /// The names of the changes of the event.
    pub change: String,
    /// The paper's decision, as its RQ2 text gives it.
    pub paper: &'static str,
    pub decision: DecisionKind,
    pub stages: Vec<Stage>,
    pub probability_of_success: Option<f64>,
    pub expected_cost: Option<f64>,
    /// The mean latency over the repetitions, ms.
    pub latency_ms: f64,
}

impl Row for DecisionRow {
    fn cells(&self) -> Vec<String> {
        let value = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.6}"));
        vec![
            self.time.to_string(),
            self.change.clone(),
            self.paper.to_string(),
            serde_json::to_value(self.decision).unwrap().as_str().unwrap_or("").to_string(),
            if self.stages.is_empty() {
                "-".into()
            } else {
                self.stages.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
            },
            value(self.probability_of_success),
            value(self.expected_cost),
            format!("{:.3}", self.latency_ms),
        ]
    }
}

fn decisions_table(rows: &[DecisionRow]) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("time", Right),
        ("change", Left),
        ("paper", Left),
        ("ours", Left),
        ("stages re-run", Left),
        ("P[success]", Right),
        ("E[cost]", Right),
        ("latency ms", Right),
    ])
    .rows(rows)
}

/// The executed timeline for the figure: the plan, its schedule and Plan A's bounds.
struct Timeline {
    mission: orchestrate::mission::Mission,
    plan: Plan,
    schedule: Schedule,
    bounds: Vec<u32>,
}

/// What the scenario measured.
struct Scenario {
    repeats: usize,
    rows: Vec<DecisionRow>,
    /// When worker2 starts t3l9 on our schedule, if it does.
    t3l9: Option<f64>,
    /// The times of our C4 and C3 events.
    c4_c3: (f64, f64),
    /// The events file's C4 and C3 changes, as JSON.
    changes: (Option<String>, Option<String>),
    timeline: Timeline,
    facts: Facts,
}

pub fn run(quick: bool, say: &Say) -> Result<PartResult> {
    let scenario = measure(quick, say)?;
    let svg = gantt_svg(
        &scenario.timeline.mission,
        &scenario.timeline.plan,
        &[],
        &scenario.timeline.schedule,
        Some(&scenario.timeline.bounds),
    )?;
    Ok(PartResult { text: render(&scenario), svg, facts: scenario.facts })
}

/// S3-S4 on the Example 3 plan, Plan A deployed, then the scenario's events, `repeats` times.
fn measure(quick: bool, say: &Say) -> Result<Scenario> {
    let dir = tempfile::tempdir().map_err(|e| orchestrate::Error::io(std::env::temp_dir(), e))?;
    let input = dir.path().join("example3");
    std::fs::create_dir(&input).map_err(|e| orchestrate::Error::io(&input, e))?;
    orchestrate::files::write(&input.join("spec.json"), VINEYARD.1)?;
    orchestrate::files::write(&input.join("plan.json"), EXAMPLE3_PLAN)?;
    let run = dir.path().join("run");
    say.line("RQ2: S3-S4 on the Example 3 plan, then the scenario's events");
    let synthesis = pipeline::synthesize(&input, &run, &SearchConfig::default(), &mut Session::default())?;
    let report = synthesis.report;
    let plan_a = (0..report.solutions.len())
        .filter(|&i| report.solutions[i].feasible && report.solutions[i].max_attempts["worker2"]["t1l4"] == 2)
        .min_by(|&i, &j| report.solutions[i].expected_cost.total_cmp(&report.solutions[j].expected_cost))
        .ok_or_else(|| orchestrate::Error::Internal("no Plan A (two attempts of t1l4) in the Pareto set".into()))?;
    let events = parse_events(RQ2_EVENTS)?.concat();
    let repeats = if quick { 1 } else { 5 };
    let mut latencies = vec![Vec::new(); events.len()];
    let mut decisions = Vec::new();
    for _ in 0..repeats {
        // A session each time, as each `orchestrate adapt` has: its first A3 starts the planner worker.
        let mut session = Session::default();
        let mut adaptation =
            orchestrate::monitor::knowledge(&run, AdaptConfig { deploy: Some(plan_a), ..AdaptConfig::default() })?;
        decisions = events.iter().map(|e| adaptation.apply(e, &mut session)).collect::<Result<Vec<_>>>()?;
        for (l, d) in latencies.iter_mut().zip(&decisions) {
            l.push(d.latency_ms);
        }
    }
    let latencies: Vec<f64> = latencies.iter().map(|l| mean_sd(l).0).collect();
    let rows = decisions
        .iter()
        .zip(&latencies)
        .zip(paper::RQ2_DECISIONS)
        .map(|((d, &latency_ms), paper)| DecisionRow {
            time: d.time,
            change: d.change_names(),
            paper,
            decision: d.decision,
            stages: d.stages.clone(),
            probability_of_success: d.probability_of_success,
            expected_cost: d.expected_cost,
            latency_ms,
        })
        .collect();
    // The executed timeline: each failure of the scenario adds an attempt to its action.
    let plan: Plan = orchestrate::files::read_json(&input.join("plan.json"))?;
    let mission = orchestrate::mission::Mission::parse("vineyard", VINEYARD.1)?;
    let schedule = Schedule::new(&mission, &plan, &attempts(&plan, &events));
    let t3l9 = plan
        .actions
        .iter()
        .zip(&schedule.actions)
        .find(|(a, _)| matches!(&a.step, Step::Do { task, .. } if task == "t3l9"))
        .map(|(_, s)| s.start());
    let solution = &report.solutions[plan_a];
    let bounds: Vec<u32> = plan
        .actions
        .iter()
        .map(|a| match &a.step {
            Step::Move { .. } => 1,
            Step::Do { task, .. } => solution.max_attempts[&a.agent][task],
        })
        .collect();
    let changed = |i: usize| events.get(i).map(|e| serde_json::to_string(&e.change).unwrap_or_default());
    Ok(Scenario {
        repeats,
        rows,
        t3l9,
        c4_c3: (decisions[3].time, decisions[4].time),
        changes: (changed(3), changed(4)),
        timeline: Timeline { mission, plan, schedule, bounds },
        facts: facts(&decisions, &latencies),
    })
}

/// Each action's attempts in the scenario: one, and one more for each failure of its task.
fn attempts(plan: &Plan, events: &[Event]) -> Vec<u32> {
    plan.actions
        .iter()
        .map(|a| {
            let failures = events
                .iter()
                .filter(|e| {
                    matches!(&e.change, Change::TaskFailure { agent, task }
                    if *agent == a.agent && matches!(&a.step, Step::Do { task: t, .. } if t == task))
                })
                .count();
            1 + failures as u32
        })
        .collect()
}

/// What CLAIMS.md judges: each decision beside the paper's, and the mean latencies by kind.
fn facts(decisions: &[Decision], latencies: &[f64]) -> Facts {
    let name = |d: &Decision| match d.decision {
        DecisionKind::None => "N/A".to_string(),
        k => k.to_string(),
    };
    let latency = |kinds: &[DecisionKind]| -> Vec<f64> {
        decisions.iter().zip(latencies).filter(|(d, _)| kinds.contains(&d.decision)).map(|(_, l)| *l).collect()
    };
    Facts {
        rq2: Some(Rq2Fact {
            decisions: decisions.iter().zip(paper::RQ2_DECISIONS).map(|(d, p)| (name(d), p.to_string())).collect(),
            incremental_ms: latency(&[DecisionKind::A1, DecisionKind::A2]),
            replan_ms: latency(&[DecisionKind::A3]),
        }),
        ..Facts::default()
    }
}

/// RQ2.md's text (after the stamp): the table and the paragraphs on the paper's times and changes.
fn render(s: &Scenario) -> String {
    let mut out = String::new();
    writeln!(out, "# RQ2: adaptation on the vineyard\n").unwrap();
    writeln!(out, "![Plan A](RQ2.svg)\n\n[RQ2.svg](RQ2.svg): the Example 3 plan as the scenario runs it (t1l4 fails twice), one box per attempt, with Plan A's remaining retry slots, as the paper's figure of the scenario.\n").unwrap();
    writeln!(out, "The paper's Example 3 plan, its Pareto set synthesised by S3-S4 (Storm, NSGA-II 30x150), deployed with Plan A (the cheapest feasible plan with two attempts of t1l4); events from specs/vineyard-rq2-events.json; A2 and A3 use the native checker; latency is the mean of {} repetition(s). The paper's column is its RQ2 text (Results, RQ2).\n", s.repeats).unwrap();
    out.push_str(&decisions_table(&s.rows).render());
    let t3l9 = s.t3l9.map_or("-".into(), |t| t.to_string());
    let (c4, c3) = s.c4_c3;
    writeln!(out, "\nThe paper places C4 and C3 at times {} and {}; on our schedule (one time unit per attempt, agents in parallel, occupancy respected, t1l4 failing twice) worker2 starts t3l9 at time {t3l9}, after which neither change could touch it, so the events come at {c4} and {c3}.",
        paper::RQ2_C4_C3_TIMES.0, paper::RQ2_C4_C3_TIMES.1).unwrap();
    writeln!(out, "\nThe paper contradicts itself on A3's time: its case A3 is at time {}, its summary says the hybrid planning \"was only required at time {}\". Ours re-plans once, at time {c3}.",
        paper::RQ2_C4_C3_TIMES.1, paper::RQ2_A3_SUMMARY_TIME).unwrap();
    let changed = |c: &Option<String>| c.clone().unwrap_or_else(|| "-".into());
    writeln!(out, "\nThe paper's C4 sets PSuccess(w2, t3l9) to {} and its C3 sets gamma' = {}; the events file gives C4 as {} and C3 as {}.",
        paper::RQ2_C4_PROBABILITY, paper::RQ2_C3_GAMMA, changed(&s.changes.0), changed(&s.changes.1)).unwrap();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decision_row_is_the_line_of_the_current_table() {
        let rows = [
            DecisionRow {
                time: 2.0,
                change: "task_failure".into(),
                paper: "A1 (Plan B: more retries of t1l4)",
                decision: DecisionKind::A1,
                stages: vec![],
                probability_of_success: Some(0.9702981),
                expected_cost: Some(36.7415984),
                latency_ms: 0.1404,
            },
            DecisionRow {
                time: 10.0,
                change: "assignment_threshold".into(),
                paper: "A3 (re-plan from S0)",
                decision: DecisionKind::A3,
                stages: vec![Stage::S0, Stage::S1, Stage::S2, Stage::S3, Stage::S4],
                probability_of_success: None,
                expected_cost: Some(10.999503),
                latency_ms: 394.1976,
            },
            DecisionRow {
                time: 4.0,
                change: "mission_probability".into(),
                paper: "N/A (all plans meet 0.8)",
                decision: DecisionKind::None,
                stages: vec![],
                probability_of_success: Some(0.970298),
                expected_cost: Some(33.741598),
                latency_ms: 0.125,
            },
        ];
        assert_eq!(
            decisions_table(&rows).render(),
            "| time | change | paper | ours | stages re-run | P[success] | E[cost] | latency ms |\n\
             |---:|---|---|---|---|---:|---:|---:|\n\
             | 2 | task_failure | A1 (Plan B: more retries of t1l4) | A1 | - | 0.970298 | 36.741598 | 0.140 |\n\
             | 10 | assignment_threshold | A3 (re-plan from S0) | A3 | S0, S1, S2, S3, S4 | - | 10.999503 | 394.198 |\n\
             | 4 | mission_probability | N/A (all plans meet 0.8) | none | - | 0.970298 | 33.741598 | 0.125 |\n"
        );
    }
}
