//! RQ2: the paper's adaptation scenario on its Example 3 plan (results/RQ2.md and RQ2.svg).

use super::PartResult;
use super::claims::{Facts, Rq2Fact};
use super::common::*;
use super::paper;
use orchestrate::adapt::{AdaptConfig, Change, parse_events};
use orchestrate::error::Result;
use orchestrate::pipeline;
use orchestrate::plan::schedule::Schedule;
use orchestrate::plan::{Plan, Step};
use orchestrate::record::adaptation::DecisionKind;
use orchestrate::report::svg::gantt_svg;
use orchestrate::search::SearchConfig;
use orchestrate::session::Session;
use std::fmt::Write;

pub fn run(quick: bool, say: &Say) -> Result<PartResult> {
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
    let mut out = String::new();
    writeln!(out, "# RQ2: adaptation on the vineyard\n").unwrap();
    writeln!(out, "![Plan A](RQ2.svg)\n\n[RQ2.svg](RQ2.svg): the Example 3 plan as the scenario runs it (t1l4 fails twice), one box per attempt, with Plan A's remaining retry slots, as the paper's figure of the scenario.\n").unwrap();
    writeln!(out, "The paper's Example 3 plan, its Pareto set synthesised by S3-S4 (Storm, NSGA-II 30x150), deployed with Plan A (the cheapest feasible plan with two attempts of t1l4); events from specs/vineyard-rq2-events.json; A2 and A3 use the native checker; latency is the mean of {repeats} repetition(s). The paper's column is its RQ2 text (Results, RQ2).\n").unwrap();
    writeln!(out, "| time | change | paper | ours | stages re-run | P[success] | E[cost] | latency ms |").unwrap();
    writeln!(out, "|---:|---|---|---|---|---:|---:|---:|").unwrap();
    for ((d, l), p) in decisions.iter().zip(&latencies).zip(paper::RQ2_DECISIONS) {
        let v = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.6}"));
        writeln!(
            out,
            "| {} | {} | {p} | {} | {} | {} | {} | {:.3} |",
            d.time,
            d.change_names(),
            serde_json::to_value(d.decision).unwrap().as_str().unwrap_or(""),
            if d.stages.is_empty() {
                "-".into()
            } else {
                d.stages.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")
            },
            v(d.probability_of_success),
            v(d.expected_cost),
            mean_sd(l).0
        )
        .unwrap();
    }
    // The executed timeline: each failure of the scenario adds an attempt to its action.
    let plan: Plan = orchestrate::files::read_json(&input.join("plan.json"))?;
    let attempts: Vec<u32> = plan
        .actions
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
        .collect();
    let schedule = Schedule::new(&plan, &attempts);
    let t3l9 = plan
        .actions
        .iter()
        .zip(&schedule.actions)
        .find(|(a, _)| matches!(&a.step, Step::Do { task, .. } if task == "t3l9"))
        .map_or("-".into(), |(_, s)| s.start().to_string());
    let (c4, c3) = (decisions[3].time, decisions[4].time);
    writeln!(out, "\nThe paper places C4 and C3 at times {} and {}; on our schedule (one time unit per attempt, agents in parallel, occupancy respected, t1l4 failing twice) worker2 starts t3l9 at time {t3l9}, after which neither change could touch it, so the events come at {c4} and {c3}.",
        paper::RQ2_C4_C3_TIMES.0, paper::RQ2_C4_C3_TIMES.1).unwrap();
    writeln!(out, "\nThe paper contradicts itself on A3's time: its case A3 is at time {}, its summary says the hybrid planning \"was only required at time {}\". Ours re-plans once, at time {c3}.",
        paper::RQ2_C4_C3_TIMES.1, paper::RQ2_A3_SUMMARY_TIME).unwrap();
    let solution = &report.solutions[plan_a];
    let bounds: Vec<u32> = plan
        .actions
        .iter()
        .map(|a| match &a.step {
            Step::Move { .. } => 1,
            Step::Do { task, .. } => solution.max_attempts[&a.agent][task],
        })
        .collect();
    let changed =
        |i: usize| events.get(i).map_or_else(|| "-".into(), |e| serde_json::to_string(&e.change).unwrap_or_default());
    writeln!(out, "\nThe paper's C4 sets PSuccess(w2, t3l9) to {} and its C3 sets gamma' = {}; the events file gives C4 as {} and C3 as {}.",
        paper::RQ2_C4_PROBABILITY, paper::RQ2_C3_GAMMA, changed(3), changed(4)).unwrap();
    let svg = gantt_svg(&plan, &[], &schedule, Some(&bounds))?;
    let name = |d: &orchestrate::adapt::Decision| match d.decision {
        DecisionKind::None => "N/A".to_string(),
        k => k.to_string(),
    };
    let latency = |kinds: &[DecisionKind]| -> Vec<f64> {
        decisions
            .iter()
            .zip(&latencies)
            .filter(|(d, _)| kinds.contains(&d.decision))
            .map(|(_, l)| mean_sd(l).0)
            .collect()
    };
    let facts = Facts {
        rq2: Some(Rq2Fact {
            decisions: decisions.iter().zip(paper::RQ2_DECISIONS).map(|(d, p)| (name(d), p.to_string())).collect(),
            incremental_ms: latency(&[DecisionKind::A1, DecisionKind::A2]),
            replan_ms: latency(&[DecisionKind::A3]),
        }),
        ..Facts::default()
    };
    Ok(PartResult { text: out, svg, facts })
}
