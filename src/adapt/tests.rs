//! Each change against each outcome it can have, on a hand-made mission, plan and Pareto set whose
//! values are known in closed form. A3 here either is disabled or stops before the planner; the
//! re-plans themselves run with ENHSP in tests/adapt.rs.

use super::*;
use crate::plan::{Action, Step};
use crate::session::Session;
use std::collections::BTreeMap;

/// a does x (t1) at l1; y (t2) at l2 is c's (PSuccess 0.7) though b (0.9) could do it too.
const SPEC: &str = r#"{
  "locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}, {"id": "l3"}, {"id": "l4"}],
  "paths": [
    {"start_location": "l0", "end_location": "l1", "distance": 1},
    {"start_location": "l1", "end_location": "l2", "distance": 1},
    {"start_location": "l2", "end_location": "l3", "distance": 1},
    {"start_location": "l3", "end_location": "l0", "distance": 1},
    {"start_location": "l2", "end_location": "l4", "distance": 1}
  ],
  "tasks": [
    {"id": "t1", "instances": [{"id": "x", "location": "l1"}]},
    {"id": "t2", "instances": [{"id": "y", "location": "l2"}]}
  ],
  "agents": [
    {"id": "a", "initial_location": "l0", "tasks": [{"type": "t1", "probability_of_success": 0.9, "cost": 2, "number_of_retries": 3}]},
    {"id": "b", "initial_location": "l0", "tasks": [{"type": "t2", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 3}]},
    {"id": "c", "initial_location": "l3", "tasks": [{"type": "t2", "probability_of_success": 0.7, "cost": 1, "number_of_retries": 3}]}
  ],
  "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}
}"#;

fn plan() -> Plan {
    let steps = [
        ("a", Step::Move { from: "l0".into(), to: "l1".into() }),
        ("a", Step::Do { task: "x".into(), location: "l1".into() }),
        ("c", Step::Move { from: "l3".into(), to: "l2".into() }),
        ("c", Step::Do { task: "y".into(), location: "l2".into() }),
    ];
    let actions = steps
        .into_iter()
        .enumerate()
        .map(|(index, (agent, step))| Action { index, agent: agent.into(), step })
        .collect();
    Plan { planner: "hand".into(), actions }
}

fn solution(x: u32, y: u32) -> ReportedSolution {
    let max_attempts = BTreeMap::from([
        ("a".to_string(), BTreeMap::from([("x".to_string(), x)])),
        ("c".to_string(), BTreeMap::from([("y".to_string(), y)])),
    ]);
    ReportedSolution { probability_of_success: 0.0, expected_cost: 0.0, feasible: true, merged: None, max_attempts }
}

/// PS: (x, y) = (1, 1) P .63, (2, 1) P .693, (1, 3) P .8757, (3, 3) P .972.
fn set() -> Vec<ReportedSolution> {
    vec![solution(1, 1), solution(2, 1), solution(1, 3), solution(3, 3)]
}

fn adaptation(deployed: usize, replan: bool) -> Adaptation {
    let mission = Mission::parse("tiny", SPEC).unwrap();
    Adaptation::new(mission, plan(), set(), deployed, AdaptConfig { replan, ..AdaptConfig::default() }).unwrap()
}

/// P and E of one task with at most n attempts (the native checker's formula, written out).
fn task(p: f64, cost: f64, n: i32) -> (f64, f64) {
    let f = 1.0 - p;
    (1.0 - f.powi(n), cost * ((0..n).map(|k| f.powi(k)).sum::<f64>() + f.powi(n)))
}

fn event(time: u32, change: Change) -> Event {
    Event { time, change }
}

fn fail(time: u32, agent: &str, task: &str) -> Event {
    event(time, Change::TaskFailure { agent: agent.into(), task: task.into() })
}

fn bounds(a: &Adaptation) -> (u32, u32) {
    let m = &a.deployed().max_attempts;
    (m["a"]["x"], m["c"]["y"])
}

fn bound_of_x(a: &Adaptation) -> u32 {
    a.deployed().max_attempts["a"]["x"]
}

fn assert_close(actual: Option<f64>, expected: f64) {
    let actual = actual.unwrap();
    assert_near!(actual, expected, 1e-12, "{actual} vs {expected}");
}

#[test]
fn c1_within_the_bound_needs_no_adaptation_and_reports_the_rest_of_the_mission() {
    let mut session = Session::default();
    let mut a = adaptation(1, false);
    let d = a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    assert_eq!((d.decision, d.stages.len()), (DecisionKind::None, 0));
    // At 1, a has one attempt of x left; c has arrived at l2 and starts y (one attempt).
    let ((px, ex), (py, ey)) = (task(0.9, 2.0, 1), task(0.7, 1.0, 1));
    assert_close(d.probability_of_success, px * py);
    assert_close(d.expected_cost, ex + ey);
    assert_eq!(d.change_names(), "task_failure");
}

#[test]
fn c1_spending_the_bound_selects_the_cheapest_plan_that_allows_a_retry() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    // (2, 1) and (3, 3) allow the retry; (2, 1) is cheaper.
    assert_eq!(bounds(&a), (2, 1));
    assert_close(d.probability_of_success, task(0.9, 2.0, 1).0 * task(0.7, 1.0, 1).0);
}

#[test]
fn c1_beyond_every_bound_of_the_set_is_no_plan_when_replanning_is_off() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    for time in 1..3 {
        assert_eq!(a.apply(&fail(time, "a", "x"), &mut session).unwrap().decision, DecisionKind::None);
    }
    let d = a.apply(&fail(3, "a", "x"), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.as_deref().unwrap().contains("re-planning (A3) is disabled"), "{d:?}");
    assert_eq!((d.probability_of_success, d.expected_cost, d.stages.len()), (None, None, 0));
    assert_eq!(bounds(&a), (3, 3), "the old plan stays deployed");
}

#[test]
fn bad_events_name_the_event_and_change_nothing() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    let (state, log) = (a.state(), a.log().clone());
    let cases = [
        (fail(1, "a", "x"), "events[1]: x is not being attempted by a at time 1 (its next attempt starts at 2)"),
        (fail(2, "w9", "x"), "events[2].agent: unknown agent \"w9\""),
        (fail(2, "a", "z"), "events[3].task: unknown task \"z\""),
        (fail(2, "c", "x"), "events[4].task: c does not do x in the deployed plan"),
        (fail(0, "a", "x"), "events[5].time: 0 is earlier than the previous event's time 1"),
        (event(2, Change::MissionProbability { value: 1.5 }), "events[6].value: 1.5 is not in (0, 1]"),
        (event(2, Change::AssignmentThreshold { value: 0.0 }), "events[7].value: 0 is not in (0, 1]"),
        (
            event(2, Change::AgentProbability { agent: "a".into(), task: "y".into(), value: 0.5 }),
            "events[8].task: a has no capability for y (task type t2)",
        ),
        (
            event(2, Change::AgentProbability { agent: "c".into(), task: "y".into(), value: -0.1 }),
            "events[9].value: -0.1 is not in [0, 1]",
        ),
    ];
    for (e, message) in cases {
        let err = a.apply(&e, &mut session).unwrap_err();
        assert!(matches!(err, Error::Invalid { .. }));
        assert_eq!(err.to_string(), message);
    }
    assert_eq!((a.state(), a.log()), (state, &log));
    // y is done by 3: a failure reported then is refused.
    let e = a.apply(&fail(3, "c", "y"), &mut session).unwrap_err().to_string();
    assert_eq!(e, "events[10]: y is not being attempted by c at time 3 (it is done)");
}

#[test]
fn c2_lowered_needs_no_adaptation() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.6 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    assert_close(d.probability_of_success, 0.9 * 0.7);
}

#[test]
fn c2_raised_selects_the_cheapest_plan_that_meets_it() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    assert_eq!(bounds(&a), (1, 3));
    assert_close(d.probability_of_success, task(0.9, 2.0, 1).0 * task(0.7, 1.0, 3).0);
    assert_eq!(a.mission().requirements.mission_probability_of_success, 0.8);
}

#[test]
fn c2_beyond_the_set_is_no_plan_when_replanning_is_off() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.99 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
}

#[test]
fn c2_counts_the_progress_so_far() {
    let mut session = Session::default();
    // From (3, 3), after two failures of x, x has one attempt left: P = .9 * .973 < .95, and no plan
    // of the set allows more.
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    a.apply(&fail(2, "a", "x"), &mut session).unwrap();
    let d = a.apply(&event(3, Change::MissionProbability { value: 0.95 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    // y is done by then, so it weighs nothing: .9 meets .85.
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    a.apply(&fail(2, "a", "x"), &mut session).unwrap();
    let d = a.apply(&event(3, Change::MissionProbability { value: 0.85 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    assert_close(d.probability_of_success, 0.9);
    assert_close(d.expected_cost, task(0.9, 2.0, 1).1);
}

#[test]
fn c3_within_the_allocation_needs_no_adaptation() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.7 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
}

#[test]
fn c3_on_a_task_done_needs_no_adaptation() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    // At 2 y (c, 0.7) is done and x (a, 0.9) is being retried.
    let d = a.apply(&event(2, Change::AssignmentThreshold { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    assert_close(d.probability_of_success, task(0.9, 2.0, 2).0);
}

#[test]
fn c3_against_the_allocation_needs_a3() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.unwrap().starts_with("c may no longer be allocated y"));
}

#[test]
fn c3_that_no_agent_meets_is_no_plan_before_the_planner() {
    let mut session = Session::default();
    let mut a = adaptation(0, true);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.95 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert_eq!(d.stages, ["S0"]);
    assert_eq!(d.reason.unwrap(), "no agent able to reach l1 can do x with probability_of_success >= 0.95");
}

#[test]
fn c4_off_the_plan_needs_no_adaptation() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    // b is not in the plan; x is done by 2, while y is retried.
    let d = a
        .apply(&event(0, Change::AgentProbability { agent: "b".into(), task: "y".into(), value: 0.1 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    a.apply(&fail(1, "c", "y"), &mut session).unwrap();
    let d = a
        .apply(&event(2, Change::AgentProbability { agent: "a".into(), task: "x".into(), value: 0.6 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    let (p, e) = task(0.7, 1.0, 2);
    assert_close(d.probability_of_success, p);
    assert_close(d.expected_cost, e);
    assert_eq!(a.mission().capability("a", "x").unwrap().probability_of_success, 0.6);
}

#[test]
fn c4_on_a_task_left_resynthesises_the_rest_from_s3() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    let d = a
        .apply(&event(2, Change::AgentProbability { agent: "a".into(), task: "x".into(), value: 0.5 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::A2);
    assert_eq!(d.stages, ["S3", "S4"]);
    // The new set covers what is left (x; y is done) and bounds x by its total attempts: one failed,
    // one or two more.
    assert!(!a.deployed().max_attempts.contains_key("c"));
    let x = bound_of_x(&a);
    assert!((2..=3).contains(&x));
    let p = task(0.5, 2.0, x as i32 - 1).0;
    assert_close(d.probability_of_success, p);
    assert!(p >= 0.5);
    // The next failure is judged against the new set.
    let d = a.apply(&fail(2, "a", "x"), &mut session).unwrap();
    assert!(matches!(d.decision, DecisionKind::None | DecisionKind::A1), "{d:?}");
    assert_eq!(bound_of_x(&a), 3);
}

#[test]
fn c4_without_a_feasible_resynthesis_falls_to_a3() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&event(0, Change::MissionProbability { value: 0.9 }), &mut session).unwrap();
    // Three attempts at .5 reach .875: nothing meets .9.
    let d = a
        .apply(&event(0, Change::AgentProbability { agent: "c".into(), task: "y".into(), value: 0.5 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert_eq!(d.stages, ["S3", "S4"]);
    assert!(d.reason.unwrap().starts_with("A2 found no feasible solution"));
}

#[test]
fn c4_below_gamma_needs_a3() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    let d = a
        .apply(&event(0, Change::AgentProbability { agent: "c".into(), task: "y".into(), value: 0.3 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.unwrap().starts_with("c may no longer be allocated y"));
}

#[test]
fn state_follows_the_schedule_and_the_failures() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    a.apply(&event(2, Change::MissionProbability { value: 0.6 }), &mut session).unwrap();
    let s = a.state();
    assert_eq!((s.time, s.done_tasks.clone()), (Some(2), vec!["y".to_string()]));
    let by_agent: BTreeMap<&str, &AgentState> = s.agents.iter().map(|x| (x.agent.as_str(), x)).collect();
    let agent_a = by_agent["a"];
    assert_eq!(
        (agent_a.location.as_str(), agent_a.actions_done, agent_a.tasks_left.clone()),
        ("l1", 1, vec!["x".to_string()])
    );
    assert_eq!(agent_a.failures, BTreeMap::from([("x".to_string(), 1)]));
    assert_eq!((by_agent["c"].location.as_str(), by_agent["c"].actions_done), ("l2", 2));
    assert_eq!((by_agent["b"].location.as_str(), by_agent["b"].actions_done), ("l0", 0));
}

#[test]
fn the_derived_mission_finishes_moves_and_drops_tasks_done() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    let derived = a.snapshot(2).derived_mission();
    assert_eq!(derived.tasks.iter().map(|t| t.id.as_str()).collect::<Vec<_>>(), ["x"]);
    let at: Vec<(&str, &str)> = derived.agents.iter().map(|x| (x.id.as_str(), x.location.as_str())).collect();
    assert_eq!(at, [("a", "l1"), ("b", "l0"), ("c", "l2")]);
    // At 0 both moves are running: they count as finished.
    let derived = adaptation(0, false).snapshot(0).derived_mission();
    assert_eq!(derived.agent("c").unwrap().location, "l2");
    assert_eq!(derived.tasks.len(), 2);
}

#[test]
fn events_parse_from_an_array_or_json_lines_and_name_the_bad_one() {
    let lines = r#"{"time": 1, "change": "task_failure", "agent": "worker2", "task": "t1l4"}

{"time": 4, "change": "mission_probability", "value": 0.8}
{"time": 11, "change": "agent_probability", "agent": "worker2", "task": "t3l9", "value": 0.89}
{"time": 13, "change": "assignment_threshold", "value": 0.9}"#;
    let events = parse_events(lines).unwrap();
    assert_eq!(events.len(), 4);
    assert_eq!(events[0], [fail(1, "worker2", "t1l4")]);
    assert_eq!(events[3], [event(13, Change::AssignmentThreshold { value: 0.9 })]);
    let array = format!("[{}]", lines.lines().filter(|l| !l.is_empty()).collect::<Vec<_>>().join(",\n"));
    assert_eq!(parse_events(&array).unwrap(), events);
    let e = parse_events(
        r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}, {"time": 2, "change": "weather"}]"#,
    );
    assert!(e.unwrap_err().to_string().starts_with("events[1]: unknown variant `weather`"));
    let e = parse_events(r#"{"time": -1, "change": "mission_probability", "value": 0.8}"#).unwrap_err().to_string();
    assert!(e.starts_with("events[0].time: invalid value"), "{e}");
    let e = parse_events("{\"time\": 1, \"change\": \"task_failure\", \"agent\": \"a\"}").unwrap_err().to_string();
    assert!(e.starts_with("events[0]: missing field `task`"), "{e}");
    assert!(parse_events("[{]").unwrap_err().to_string().starts_with("events: line 1 column 3: malformed JSON"));
}

#[test]
fn the_live_mode_numbers_every_line_it_is_given() {
    let mut session = Session::default();
    let mut a = adaptation(1, false);
    assert!(a.apply_line("  ", &mut session).unwrap().is_none());
    assert!(a.apply_line("{oops", &mut session).unwrap_err().to_string().starts_with("events[0]: malformed JSON"));
    let (d, _) = a
        .apply_line(r#"{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}"#, &mut session)
        .unwrap()
        .unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    let e =
        a.apply_line(r#"{"time": 2, "change": "task_failure", "agent": "w9", "task": "x"}"#, &mut session).unwrap_err();
    assert_eq!(e.to_string(), "events[2].agent: unknown agent \"w9\"");
    let json = serde_json::to_value(a.log()).unwrap();
    assert_eq!(json["decisions"][0]["decision"], "none");
    assert_eq!(json["decisions"][0]["stages"], serde_json::json!([]));
    assert!(json["decisions"][0].get("reason").is_none());
}

#[test]
fn no_plan_serialises_with_null_values() {
    let mut session = Session::default();
    let mut a = adaptation(0, false);
    a.apply(&event(0, Change::MissionProbability { value: 0.99 }), &mut session).unwrap();
    let json = serde_json::to_value(a.log()).unwrap();
    let d = &json["decisions"][0];
    assert_eq!(d["decision"], "no plan");
    assert!(d["probability_of_success"].is_null() && d["expected_cost"].is_null());
    let back: AdaptationLog = serde_json::from_value(json).unwrap();
    assert_eq!(&back, a.log());
}

#[test]
fn a_set_that_misses_a_bound_or_a_bad_deployment_is_refused() {
    let mission = Mission::parse("tiny", SPEC).unwrap();
    let mut partial = solution(1, 1);
    partial.max_attempts.remove("c");
    let e = Adaptation::new(mission.clone(), plan(), vec![partial], 0, AdaptConfig::default()).unwrap_err();
    assert_eq!(e.to_string(), "pareto.json max_attempts.c.y: missing bound");
    let e = Adaptation::new(mission, plan(), set(), 4, AdaptConfig::default()).unwrap_err();
    assert_eq!(e.to_string(), "deploy: 4 is not the index of one of the 4 solutions");
}

/// C3 at 0.8 takes y from c; b may do it, so A3 gets past S0 and fails making its folder under a file.
/// A3 fails at its folder: the work folder is a link to nowhere, so nothing can be made in it (an I/O
/// error, exit 1).
fn failing_replan(dir: &Path) -> Adaptation {
    let blocker = dir.join("gone");
    if std::fs::symlink_metadata(&blocker).is_err() {
        std::os::unix::fs::symlink(dir.join("nowhere"), &blocker).unwrap();
    }
    let mission = Mission::parse("tiny", SPEC).unwrap();
    let config = AdaptConfig { work_dir: Some(blocker), ..AdaptConfig::default() };
    Adaptation::new(mission, plan(), set(), 0, config).unwrap()
}

#[test]
fn a_stage_failing_after_the_change_is_no_plan_with_its_error_and_the_change_stays() {
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let mut a = failing_replan(dir.path());
    let (d, failure) = a.apply_set(&[event(0, Change::AssignmentThreshold { value: 0.8 })], &mut session).unwrap();
    let failure = failure.unwrap();
    assert!(matches!(failure, Error::Io { .. }), "{failure:?}");
    assert_eq!((d.decision, d.reason.as_deref()), (DecisionKind::NoPlan, None));
    assert_eq!(d.stages, ["S0"]);
    assert_eq!((d.probability_of_success, d.expected_cost), (None, None));
    assert_eq!(d.error, Some(StageError { exit_code: 1, message: failure.to_string() }));
    assert_eq!(a.mission().requirements.min_assignment_probability, 0.8);
    assert_eq!((bounds(&a), a.log().decisions.len()), ((1, 1), 1), "the old plan stays deployed");
    // The next event decides on the knowledge in force: the misallocation is still there.
    let d = a.apply(&event(1, Change::MissionProbability { value: 0.5 }), &mut session).unwrap();
    assert_eq!((d.decision, d.error.map(|e| e.exit_code)), (DecisionKind::NoPlan, Some(1)));
}

#[test]
fn decision_names_are_those_of_adaptation_json() {
    use DecisionKind::*;
    for kind in [None, A1, A2, A3, NoPlan] {
        assert_eq!(serde_json::to_value(kind).unwrap(), kind.to_string());
    }
}

fn saved(path: &Path) -> AdaptationLog {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_live_session_saves_each_decision_reads_past_refused_lines_and_ends_with_2() {
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("adaptation.json");
    std::fs::write(&path, "an earlier session's log").unwrap();
    let mut m = Monitor::new(adaptation(1, false), path.clone()).unwrap();
    assert_eq!(saved(&path), AdaptationLog::default());
    let input = [
        r#"{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}"#,
        r#"{"time": 2, "change": "mission_probability", "value": 1.7}"#,
        "",
        r#"{"time": 2, "change": "mission_probability", "value": 0.6}"#,
    ]
    .join("\n");
    let (mut output, mut errors) = (Vec::new(), Vec::new());
    let e = m.follow(input.as_bytes(), &mut output, &mut errors, &mut session).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert_eq!(
        e.to_string(),
        "events -: 1 of 3 events refused (first: events[1].value: 1.7 is not in (0, 1]); the others were applied"
    );
    assert_eq!(String::from_utf8(errors).unwrap(), "error: events[1].value: 1.7 is not in (0, 1]\n");
    let printed: Vec<Decision> =
        String::from_utf8(output).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(printed.iter().map(|d| d.time).collect::<Vec<_>>(), [1, 2]);
    assert_eq!((&printed, &saved(&path)), (&m.log().decisions, m.log()));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
}

#[test]
fn the_file_session_stops_at_a_refused_event_and_keeps_the_decisions_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("adaptation.json");
    let mut m = Monitor::new(adaptation(1, false), path.clone()).unwrap();
    let events = read_events(
        r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
            {"time": 2, "change": "weather"},
            {"time": 2, "change": "mission_probability", "value": 0.6}]"#,
    )
    .unwrap();
    let e = m.replay(events, &mut Session::default()).unwrap_err();
    assert!(e.to_string().starts_with("events[1]: unknown variant `weather`"), "{e}");
    assert_eq!((m.log().decisions.len(), &saved(&path)), (1, m.log()));
    assert_eq!(m.log().decisions[0].decision, DecisionKind::None);
}

#[test]
fn a_session_goes_on_past_a_failed_stage_and_ends_with_its_code() {
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("adaptation.json");
    let mut m = Monitor::new(failing_replan(dir.path()), path.clone()).unwrap();
    let events = vec![
        Ok(vec![event(0, Change::AssignmentThreshold { value: 0.8 })]),
        Ok(vec![event(1, Change::MissionProbability { value: 0.5 })]),
    ];
    let e = m.replay(events, &mut session).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    let log = saved(&path);
    assert_eq!(log.decisions.len(), 2);
    assert!(log.decisions.iter().all(|d| d.error.as_ref().unwrap().message == e.to_string()));
    // The live mode: the same, and a refused line takes precedence.
    let mut m = Monitor::new(failing_replan(dir.path()), path.clone()).unwrap();
    let line = r#"{"time": 0, "change": "assignment_threshold", "value": 0.8}"#;
    let e = m.follow(line.as_bytes(), Vec::new(), Vec::new(), &mut session).unwrap_err();
    assert_eq!(e.exit_code(), 1);
    let mut m = Monitor::new(failing_replan(dir.path()), path).unwrap();
    let e = m.follow(format!("{line}\n{{oops").as_bytes(), Vec::new(), Vec::new(), &mut session).unwrap_err();
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn a_change_set_is_one_decision_made_on_the_state_after_all_of_it() {
    let mut session = Session::default();
    let c4 = event(1, Change::AgentProbability { agent: "a".into(), task: "x".into(), value: 0.5 });
    // One at a time: the failure needs nothing, the C4 then re-synthesises.
    let mut apart = adaptation(3, false);
    assert_eq!(apart.apply(&fail(1, "a", "x"), &mut session).unwrap().decision, DecisionKind::None);
    let second = apart.apply(&c4, &mut session).unwrap();
    assert_eq!(second.decision, DecisionKind::A2);
    // As one set: one decision, the strongest tactic (A2), on the state after both.
    let mut together = adaptation(3, false);
    let (d, failure) = together.apply_set(&[fail(1, "a", "x"), c4.clone()], &mut session).unwrap();
    assert!(failure.is_none());
    assert_eq!((d.decision, &d.stages, d.time), (DecisionKind::A2, &second.stages, 1));
    assert_eq!(d.changes, [fail(1, "a", "x").change, c4.change.clone()]);
    assert_eq!(d.change_names(), "task_failure+agent_probability");
    assert_close(d.probability_of_success, second.probability_of_success.unwrap());
    assert_close(d.expected_cost, second.expected_cost.unwrap());
    assert_eq!(together.log().decisions.len(), 1);
    assert_eq!(format!("{:?}", together.state()), format!("{:?}", apart.state()));
    assert_eq!(together.deployed().max_attempts, apart.deployed().max_attempts);
    assert_eq!(d.deployed.max_attempts, together.deployed().max_attempts);
    // The set's members are numbered as events: the next one is events[2].
    let e = together.apply(&fail(1, "w9", "x"), &mut session).unwrap_err();
    assert!(e.to_string().starts_with("events[2].agent"), "{e}");
}

#[test]
fn a_bad_member_refuses_the_whole_set_and_changes_nothing() {
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    let before = (format!("{:?}", a.state()), a.mission().clone(), a.log().clone(), a.deployed().clone());
    let c4 = event(1, Change::AgentProbability { agent: "a".into(), task: "x".into(), value: 0.5 });
    let unknown = fail(1, "w9", "x");
    let e = a.apply_set(&[c4.clone(), unknown], &mut session).unwrap_err();
    assert_eq!(e.to_string(), "events[1].agent: unknown agent \"w9\"");
    // Checked on the state its earlier members make: a second failure of the attempt at 1 is refused.
    let e = a.apply_set(&[fail(1, "a", "x"), fail(1, "a", "x")], &mut session).unwrap_err();
    assert!(e.to_string().starts_with("events[3]: x is not being attempted by a at time 1"), "{e}");
    let e = a.apply_set(&[c4.clone(), event(2, Change::MissionProbability { value: 0.6 })], &mut session).unwrap_err();
    assert_eq!(
        e.to_string(),
        "events[5].time: 2 differs from the set's time 1: a change set is the events of one time"
    );
    let after = (format!("{:?}", a.state()), a.mission().clone(), a.log().clone(), a.deployed().clone());
    assert_eq!(before, after);
    assert!(a.time().is_none());
}

#[test]
fn events_of_one_time_form_one_set_in_files_and_a_live_line_holds_one_set() {
    let array = r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
                    {"time": 1, "change": "agent_probability", "agent": "a", "task": "x", "value": 0.5},
                    {"time": 2, "change": "mission_probability", "value": 0.6}]"#;
    let sets = parse_events(array).unwrap();
    assert_eq!(sets.iter().map(Vec::len).collect::<Vec<_>>(), [2, 1]);
    // JSON lines: consecutive events of one time join; a line's array is one set as given, and an
    // event of its time after it is refused as the live mode refuses it: one instant, one decision.
    let lines = r#"{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}
{"time": 1, "change": "agent_probability", "agent": "a", "task": "x", "value": 0.5}
[{"time": 3, "change": "mission_probability", "value": 0.6}, {"time": 3, "change": "assignment_threshold", "value": 0.6}]
{"time": 3, "change": "mission_probability", "value": 0.7}
{"time": 4, "change": "mission_probability", "value": 0.7}"#;
    let sets = read_events(lines).unwrap();
    assert_eq!(sets.iter().take(2).map(|s| s.as_ref().unwrap().len()).collect::<Vec<_>>(), [2, 2]);
    let e = sets[2].as_ref().unwrap_err().to_string();
    assert!(e.starts_with("events[4].time: the changes of time 3 were decided already"), "{e}");
    assert_eq!(sets[3].as_ref().unwrap()[0].time, 4);
    // A bad member refuses its set, named by its number among the events.
    let sets = read_events(
        r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}, {"time": 1, "change": "weather"}]"#,
    )
    .unwrap();
    assert!(sets[0].as_ref().unwrap_err().to_string().starts_with("events[1]: unknown variant `weather`"));
    // A repeated key is refused, as in a spec, with the set of its time: which value was meant is unknown.
    let sets = read_events(
        r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
            {"time": 1, "change": "mission_probability", "value": 0.9, "value": 0.2},
            {"time": 2, "change": "mission_probability", "value": 0.6}]"#,
    )
    .unwrap();
    assert_eq!(sets.len(), 2);
    assert_eq!(sets[0].as_ref().unwrap_err().to_string(), "events[1]: duplicate key \"value\"");
    assert_eq!(sets[1].as_ref().unwrap().len(), 1);

    // Live: an array is one set and one decision; the same time again is refused, and read past.
    let mut session = Session::default();
    let mut a = adaptation(3, false);
    let line = r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
                   {"time": 1, "change": "agent_probability", "agent": "a", "task": "x", "value": 0.5}]"#
        .replace('\n', " ");
    let (d, _) = a.apply_line(&line, &mut session).unwrap().unwrap();
    assert_eq!((d.decision, d.changes.len()), (DecisionKind::A2, 2));
    let e = a.apply_line(r#"{"time": 1, "change": "mission_probability", "value": 0.6}"#, &mut session).unwrap_err();
    assert!(e.to_string().starts_with("events[2].time: the changes of time 1 were decided already"), "{e}");
    let (d, _) =
        a.apply_line(r#"{"time": 2, "change": "mission_probability", "value": 0.6}"#, &mut session).unwrap().unwrap();
    assert_eq!(d.time, 2);
    assert_eq!(a.log().decisions.len(), 2);
}
