//! Runtime adaptation with the real ENHSP (A3) on the paper's Example 3 plan, its Pareto set synthesised
//! once by Storm: the RQ2 scenario, and A3 (or no plan) for each kind of change.

mod common;

use common::*;
use orchestrate::adapt::{AdaptConfig, Adaptation, Change, Decision, DecisionKind, Event, parse_events};
use orchestrate::pipeline::{self, SearchConfig};
use orchestrate::plan::Step;
use orchestrate::report::ParetoReport;
use orchestrate::search::SearchKind;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// spec.json and the Example 3 plan.json, synthesised by S3-S4 with Storm (the default search).
fn run() -> &'static Path {
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let input = run_folder(dir.path(), "vineyard", &example3());
        let out = dir.path().join("run");
        pipeline::synthesize(&input, &out, &SearchConfig::default()).unwrap();
        (dir, out)
    })
    .1
}

fn open(config: AdaptConfig) -> Adaptation {
    Adaptation::open(run(), config).unwrap()
}

fn failure(time: u32, agent: &str, task: &str) -> Event {
    Event { time, change: Change::TaskFailure { agent: agent.into(), task: task.into() } }
}

/// The deployed plan meets the requirements in force: P >= p_succ for the rest of the mission, every
/// task left allocated within gamma, and the plan replays against the (possibly derived) mission.
fn assert_feasible(adaptation: &Adaptation, d: &Decision) {
    let m = adaptation.mission();
    let p = d.probability_of_success.unwrap();
    assert!(p >= m.requirements.mission_probability_of_success, "{d:?}");
    for a in adaptation.state().agents {
        for t in &a.tasks_left {
            assert!(
                m.can_allocate(&a.agent, t),
                "{} may not do {t} at gamma {}",
                a.agent,
                m.requirements.min_assignment_probability
            );
        }
    }
    adaptation.plan().replay(m).unwrap();
}

/// After an A3 the new plan starts afresh, so its P and E are the closed form's for its whole plan.
fn assert_closed_form(adaptation: &Adaptation, d: &Decision) {
    let (p, e) = closed_form(adaptation.mission(), adaptation.plan(), &adaptation.deployed().max_attempts);
    assert!((d.probability_of_success.unwrap() - p).abs() < 1e-12);
    assert!((d.expected_cost.unwrap() - e).abs() < 1e-9);
}

#[test]
fn rq2_scenario_gives_none_a1_none_a2_a3_and_keeps_every_plan_feasible() {
    // The paper deploys Plan A, which allows t1l4 exactly two attempts; here, the cheapest such plan.
    let report = ParetoReport::load(&run().join("pareto.json")).unwrap();
    let plan_a = (0..report.solutions.len())
        .filter(|&i| report.solutions[i].feasible && report.solutions[i].max_attempts["worker2"]["t1l4"] == 2)
        .min_by(|&i, &j| report.solutions[i].expected_cost.total_cmp(&report.solutions[j].expected_cost))
        .expect("a feasible solution with two attempts of t1l4");
    let mut adaptation = open(AdaptConfig { deploy: Some(plan_a), ..AdaptConfig::default() });
    let text = std::fs::read_to_string(root().join("specs/vineyard-rq2-events.json")).unwrap();
    let mut kinds = Vec::new();
    for event in parse_events(&text).unwrap() {
        let d = adaptation.apply(&event).unwrap();
        assert_feasible(&adaptation, &d);
        kinds.push(d.decision);
    }
    use DecisionKind::*;
    assert_eq!(kinds, [None, A1, None, A2, A3]);
    let log = adaptation.log().clone();
    let stages: Vec<&[String]> = log.decisions.iter().map(|d| d.stages.as_slice()).collect();
    assert_eq!(stages[..4], [&[][..], &[], &[], &["S3".to_string(), "S4".to_string()]]);
    assert_eq!(stages[4], ["S0", "S1", "S2", "S3", "S4"]);
    // A3 took t3l9 from worker2, below the new gamma.
    assert_closed_form(&adaptation, &log.decisions[4]);
    let t3l9 =
        adaptation.plan().actions.iter().find(|a| matches!(&a.step, Step::Do { task, .. } if task == "t3l9")).unwrap();
    assert_ne!(t3l9.agent, "worker2");
    eprintln!("{}", serde_json::to_string_pretty(&log).unwrap());
}

#[test]
fn c1_spending_the_largest_bound_replans_from_where_the_agents_stand() {
    let mut adaptation = open(AdaptConfig::default());
    // Retry(worker2, t1) is 5: the first four failures are borne by the set, the fifth by none of it.
    for time in 1..5 {
        let d = adaptation.apply(&failure(time, "worker2", "t1l4")).unwrap();
        assert!(matches!(d.decision, DecisionKind::None | DecisionKind::A1), "{d:?}");
    }
    let d = adaptation.apply(&failure(5, "worker2", "t1l4")).unwrap();
    assert_eq!(d.decision, DecisionKind::A3);
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
    // worker2 stands at l4 and nothing is done yet.
    assert_eq!(adaptation.mission().agent("worker2").unwrap().location, "l4");
    assert_eq!(adaptation.mission().tasks.len(), 10);
}

#[test]
fn c2_beyond_every_plan_of_the_set_replans_and_the_exact_search_meets_it() {
    let exact = SearchConfig { search: SearchKind::Exact, ..AdaptConfig::default().search };
    let mut adaptation = open(AdaptConfig { search: exact, ..AdaptConfig::default() });
    let best = report_best_probability();
    let target = (best + 1.0) / 2.0;
    let d = adaptation.apply(&Event { time: 0, change: Change::MissionProbability { value: target } }).unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
}

#[test]
fn c2_that_no_plan_can_meet_is_recorded_as_no_plan() {
    let exact = SearchConfig { search: SearchKind::Exact, ..AdaptConfig::default().search };
    let mut adaptation = open(AdaptConfig { search: exact, ..AdaptConfig::default() });
    let before = adaptation.plan().clone();
    let d = adaptation.apply(&Event { time: 0, change: Change::MissionProbability { value: 1.0 } }).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert_eq!(d.stages, ["S0", "S1", "S2", "S3", "S4"]);
    assert_eq!((d.probability_of_success, d.expected_cost), (None, None));
    assert!(d.reason.unwrap().contains("P >= 1"));
    assert_eq!(adaptation.plan(), &before);
    assert_eq!(adaptation.log().decisions.len(), 1);
}

#[test]
fn c4_below_gamma_replans_without_that_allocation() {
    let mut adaptation = open(AdaptConfig::default());
    let change = Change::AgentProbability { agent: "worker2".into(), task: "t3l9".into(), value: 0.3 };
    let d = adaptation.apply(&Event { time: 0, change }).unwrap();
    assert_eq!(d.decision, DecisionKind::A3);
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
    assert!(!adaptation.mission().can_allocate("worker2", "t3l9"));
}

fn report_best_probability() -> f64 {
    let report = ParetoReport::load(&run().join("pareto.json")).unwrap();
    report.solutions.iter().map(|s| s.probability_of_success).fold(0.0, f64::max)
}
