//! Each change against each outcome it can have, on a hand-made mission, plan and Pareto set whose
//! values are known in closed form (`testing::tiny`). A3 plans with a scripted planner here, so that
//! each of its outcomes is pinned; tests/runtime/adapt.rs runs it with the real engines.

use super::*;
use crate::checker::native::NativeChecker;
use crate::engines::Local;
use crate::testing::tiny::{SPEC, adaptation, plan, set, solution};
use crate::testing::{ScriptedPlanner, go, plan_of, work};
use std::collections::BTreeMap;

/// Engines whose planner must not be asked: every decision here is made before S1.
fn no_planner() -> Local<ScriptedPlanner, NativeChecker> {
    crate::testing::engines(ScriptedPlanner::none())
}

/// P and E of one task with at most n attempts (the native checker's formula, written out).
fn task(p: f64, cost: f64, n: i32) -> (f64, f64) {
    let f = 1.0 - p;
    (1.0 - f.powi(n), cost * ((0..n).map(|k| f.powi(k)).sum::<f64>() + f.powi(n)))
}

fn event(time: u32, change: Change) -> Event {
    Event { time: f64::from(time), change }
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
    let mut session = no_planner();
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
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    // (2, 1) and (3, 3) allow the retry; (2, 1) is cheaper.
    assert_eq!(bounds(&a), (2, 1));
    assert_close(d.probability_of_success, task(0.9, 2.0, 1).0 * task(0.7, 1.0, 1).0);
}

#[test]
fn c1_beyond_every_bound_of_the_set_is_no_plan_when_replanning_is_off() {
    let mut session = no_planner();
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
    let mut session = no_planner();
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
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.6 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    assert_close(d.probability_of_success, 0.9 * 0.7);
}

#[test]
fn c2_raised_selects_the_cheapest_plan_that_meets_it() {
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    assert_eq!(bounds(&a), (1, 3));
    assert_close(d.probability_of_success, task(0.9, 2.0, 1).0 * task(0.7, 1.0, 3).0);
    assert_eq!(a.mission().requirements.mission_probability_of_success, 0.8);
}

#[test]
fn c2_beyond_the_set_is_no_plan_when_replanning_is_off() {
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.99 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
}

#[test]
fn c2_counts_the_progress_so_far() {
    let mut session = no_planner();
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
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.7 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
}

#[test]
fn c3_on_a_task_done_needs_no_adaptation() {
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    // At 2 y (c, 0.7) is done and x (a, 0.9) is being retried.
    let d = a.apply(&event(2, Change::AssignmentThreshold { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::None);
    assert_close(d.probability_of_success, task(0.9, 2.0, 2).0);
}

#[test]
fn c3_against_the_allocation_needs_a3() {
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.8 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.unwrap().starts_with("c may no longer be allocated y"));
}

#[test]
fn c3_that_no_agent_meets_is_no_plan_before_the_planner() {
    let mut session = no_planner();
    let mut a = adaptation(0, true);
    let d = a.apply(&event(0, Change::AssignmentThreshold { value: 0.95 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert_eq!(d.stages, ["S0"]);
    assert_eq!(d.reason.unwrap(), "no agent able to reach l1 can do x with probability_of_success >= 0.95");
}

#[test]
fn c4_off_the_plan_needs_no_adaptation() {
    let mut session = no_planner();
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
    let mut session = no_planner();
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
    let mut session = no_planner();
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
fn a_type_level_c4_changes_the_agents_capability_for_every_task_of_the_type() {
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    // c's sprayer (type t2) degrades to 0.6: y's values are stale, A2 re-synthesises them with 0.6.
    let change = Change::AgentTypeProbability { agent: "c".into(), task_type: "t2".into(), value: 0.6 };
    let d = a.apply(&event(0, change), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A2);
    let (x, y) = bounds(&a);
    let (px, py) = (task(0.9, 2.0, x as i32).0, task(0.6, 1.0, y as i32).0);
    assert!((d.probability_of_success.unwrap() - px * py).abs() < 1e-12, "{d:?}");
    assert_eq!(a.mission().capability("c", "y").unwrap().probability_of_success, 0.6);
    // Below gamma for the type: every task of it is c's no longer, which A3 must re-plan.
    let change = Change::AgentTypeProbability { agent: "c".into(), task_type: "t2".into(), value: 0.3 };
    let d = a.apply(&event(0, change), &mut session).unwrap();
    assert!(d.reason.unwrap().starts_with("c may no longer be allocated y"));
    // A type the agent has no capability for is refused, naming the place.
    let change = Change::AgentTypeProbability { agent: "c".into(), task_type: "t1".into(), value: 0.5 };
    let e = a.apply(&event(0, change), &mut session).unwrap_err().to_string();
    assert!(e.contains("task_type: c has no capability for the task type \"t1\""), "{e}");
}

#[test]
fn c4_below_gamma_needs_a3() {
    let mut session = no_planner();
    let mut a = adaptation(0, false);
    let d = a
        .apply(&event(0, Change::AgentProbability { agent: "c".into(), task: "y".into(), value: 0.3 }), &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.unwrap().starts_with("c may no longer be allocated y"));
}

#[test]
fn state_follows_the_schedule_and_the_failures() {
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    a.apply(&event(2, Change::MissionProbability { value: 0.6 }), &mut session).unwrap();
    let s = a.state();
    assert_eq!((s.time, s.done_tasks.clone()), (Some(2.0), vec!["y".to_string()]));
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
fn a_plan_past_the_worst_case_deadline_is_left_for_one_in_time() {
    // Done by 3 even when every attempt is used: (3, 3) takes until 4 (a move, then three attempts),
    // so the change re-chooses among (1, 1) and (2, 1), done by 2 and 3.
    let mut mission = crate::testing::tiny::mission();
    mission.requirements.worst_case_deadline = Some(3.0);
    let config = crate::adapt::AdaptConfig { replan: false, ..Default::default() };
    let mut a = Adaptation::new(mission, plan(), set(), 3, config).unwrap();
    let d = a.apply(&event(1, Change::MissionProbability { value: 0.6 }), &mut no_planner()).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    assert!(matches!(bounds(&a), (1, 1) | (2, 1)), "{:?}", bounds(&a));
    assert!(d.makespan.unwrap().worst_case <= 3.0, "{d:?}");
    // Why: the deployed plan would still reach 0.6 ((1 - 0.1^3)(1 - 0.3^3) = 0.972027) but not in
    // time; of the 4 plans all are consistent at 1 and reach 0.6 ((1, 1) at 0.63), 2 are done by 3.
    let why = d.why.unwrap();
    assert!(
        why.trigger.contains("P from now 0.972027 still reaches p_succ 0.6, but it may finish past the worst-case"),
        "{why:?}"
    );
    let left: Vec<usize> = why.survivors.iter().map(|s| s.left).collect();
    assert_eq!(left, [4, 4, 4, 2], "{why:?}");
    assert_eq!(why.rule.as_deref(), Some("--prefer cost"));
    assert_eq!(why.bounds.len(), 2, "{why:?}");
    // A failure of x at 2 (its second attempt under (2, 1)) or any later leaves no plan in time.
    let mut late = Adaptation::new(
        {
            let mut m = crate::testing::tiny::mission();
            m.requirements.worst_case_deadline = Some(3.0);
            m
        },
        plan(),
        vec![solution(2, 1)],
        0,
        crate::adapt::AdaptConfig { replan: false, ..Default::default() },
    )
    .unwrap();
    let d = late.apply(&fail(1, "a", "x"), &mut no_planner()).unwrap();
    assert_eq!(d.decision, DecisionKind::None, "x's second attempt ends at 3: {d:?}");
    let d = late.apply(&fail(2, "a", "x"), &mut no_planner()).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert!(d.reason.as_deref().is_some_and(|r| r.contains("worst-case deadline 3")), "{d:?}");
}

#[test]
fn the_makespan_from_now_counts_the_attempts_failed_and_those_a_plan_allows() {
    use crate::plan::schedule::Makespan;
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    // a failed x's first attempt (1-2); at 2 its second runs, y is done.
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    let now = a.snapshot(2.0);
    // x at 3 attempts in all: a's attempts at 1, 2 and 3, done at 4; y's bound no longer matters.
    assert_eq!(now.makespan(&solution(3, 3).max_attempts), Makespan { nominal: 3.0, worst_case: 4.0 });
    // A bound below the attempts already made counts as those made and the one under way.
    assert_eq!(now.makespan(&solution(1, 1).max_attempts), Makespan { nominal: 3.0, worst_case: 3.0 });
    // Spent by 2: both moves (1 each), x's failed attempt (2) and y done (1); x's second is under way.
    assert_eq!(now.spent(), 5.0);
}

#[test]
fn the_derived_mission_finishes_moves_and_drops_tasks_done() {
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    let derived = a.snapshot(2.0).derived_mission();
    assert_eq!(derived.tasks.iter().map(|t| t.id.as_str()).collect::<Vec<_>>(), ["x"]);
    let at: Vec<(&str, &str)> = derived.agents.iter().map(|x| (x.id.as_str(), x.location.as_str())).collect();
    assert_eq!(at, [("a", "l1"), ("b", "l0"), ("c", "l2")]);
    // At 0 both moves are running: they count as finished.
    let derived = adaptation(0, false).snapshot(0.0).derived_mission();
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
    let mut session = no_planner();
    let mut a = adaptation(1, false);
    assert!(a.apply_line("  ", &mut session).unwrap().is_none());
    assert!(a.apply_line("{oops", &mut session).unwrap_err().to_string().starts_with("events[0]: malformed JSON"));
    let d = a
        .apply_line(r#"{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}"#, &mut session)
        .unwrap()
        .unwrap()
        .decision;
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
    let mut session = no_planner();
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

/// C3 at 0.8 takes y from c (0.7); b (0.9) may do it, so A3 gets past S0 and asks the planner.
fn misallocate() -> Event {
    event(0, Change::AssignmentThreshold { value: 0.8 })
}

/// The derived mission at 0 (a's and c's moves count as done: a on l1, c on l2, b on l0): a does x
/// where it is, c steps aside to l4, and b walks round by l3 to do y on l2.
fn replanned() -> Plan {
    let steps = vec![
        ("a", work("x", "l1")),
        ("c", go("l2", "l4")),
        ("b", go("l0", "l3")),
        ("b", go("l3", "l2")),
        ("b", work("y", "l2")),
    ];
    plan_of("scripted", steps)
}

#[test]
fn a3_deploys_the_new_plan_with_what_a_run_folder_holds_and_judges_the_next_event_by_it() {
    let mut session = crate::testing::engines(ScriptedPlanner::answering([Ok(replanned())]));
    let mut a = adaptation(0, true);
    a.config.keep_replans = true;
    let applied = a.apply_set(&[misallocate()], &mut session).unwrap();
    let d = applied.decision;
    assert!(applied.failure.is_none(), "{:?}", applied.failure);
    assert_eq!((d.decision, d.stages.len(), session.solver.asked), (DecisionKind::A3, 5, 1));
    assert_eq!(d.stages, ["S0", "S1", "S2", "S3", "S4"]);
    // The cheapest bounds meeting 0.5 are one attempt each: P = .9 * .9, E = both tasks and three
    // moves of 1.
    assert_eq!(
        a.deployed().max_attempts,
        BTreeMap::from([
            ("a".to_string(), BTreeMap::from([("x".to_string(), 1)])),
            ("b".to_string(), BTreeMap::from([("y".to_string(), 1)])),
            ("c".to_string(), BTreeMap::new()),
        ])
    );
    let ((px, ex), (py, ey)) = (task(0.9, 2.0, 1), task(0.9, 1.0, 1));
    assert_close(d.probability_of_success, px * py);
    assert_close(d.expected_cost, ex + ey + 3.0);
    assert_eq!(d.deployed.plan.as_deref(), Some("a3-t0/plan.json"));
    assert_eq!(a.plan(), &replanned());
    // The A3 folder holds a run folder's files, the derived mission's spec among them.
    let replanned = applied.replanned.expect("kept");
    assert_eq!(replanned.folder, "a3-t0");
    let names: Vec<&str> = replanned.artifacts.files.iter().map(|(name, _)| name.as_str()).collect();
    for file in ["spec.json", "plan.json", "model.pm", "model.props", "pareto.json", "run.json", "schedule.json"] {
        assert!(names.contains(&file), "{file} in {names:?}");
    }
    let spec = &replanned.artifacts.files.iter().find(|(name, _)| name == "spec.json").unwrap().1;
    let derived = Mission::parse("tiny", spec).unwrap();
    assert_eq!(derived.agent("b").unwrap().location, "l0");
    assert_eq!(derived.agent("a").unwrap().location, "l1");
    assert_eq!(replanned.artifacts.run.config.origin, Origin::Replanned { replanned_at: 0.0 });
    // The new plan starts at 1: a's first attempt of x is then, and spends its one attempt, so A1
    // moves to the cheapest solution of the new set that allows a second.
    let d = a.apply(&fail(1, "a", "x"), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A1);
    assert_eq!(a.deployed().max_attempts["a"]["x"], 2);
    assert_eq!(session.solver.asked, 1, "A1 plans nothing");
}

#[test]
fn a3_without_keeping_names_no_plan_file() {
    let mut session = crate::testing::engines(ScriptedPlanner::answering([Ok(replanned())]));
    let mut a = adaptation(0, true);
    let applied = a.apply_set(&[misallocate()], &mut session).unwrap();
    assert_eq!((applied.decision.decision, applied.decision.deployed.plan), (DecisionKind::A3, None));
    assert!(applied.replanned.is_none());
}

#[test]
fn a3_proving_no_plan_is_an_answer_and_the_old_plan_stays() {
    let unsolvable = Error::Unsolvable { reason: "no allocation reaches l2".into() };
    let mut session = crate::testing::engines(ScriptedPlanner::answering([Err(unsolvable)]));
    let mut a = adaptation(0, true);
    let d = a.apply(&misallocate(), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan);
    assert_eq!(d.reason.as_deref(), Some("the planner found no plan: no allocation reaches l2"));
    assert_eq!((d.stages, d.error), (vec![Stage::S0, Stage::S1, Stage::S2], None));
    assert_eq!((a.plan(), bounds(&a)), (&plan(), (1, 1)));
}

#[test]
fn a3_past_every_allocation_stops_before_the_planner_naming_the_best() {
    // Three attempts each at .9 reach .999^2: p_succ .9999 is out of any allocation's reach.
    let mut session = no_planner();
    let mut a = adaptation(0, true);
    let applied = a.apply_set(&[event(0, Change::MissionProbability { value: 0.9999 }), misallocate()], &mut session);
    let d = applied.unwrap().decision;
    assert_eq!((d.decision, d.stages), (DecisionKind::NoPlan, vec![Stage::S0]));
    let why = "no allocation can reach P >= 0.9999: the best is P = 0.998001000 (limited by \"x\" 0.999, \"y\" 0.999)";
    assert_eq!(d.reason.as_deref(), Some(why));
    assert_eq!(a.plan(), &plan(), "the old plan stays deployed");
}

#[test]
fn a3_whose_plan_meets_no_p_succ_is_no_plan_with_why() {
    // In the paper's mode p_succ is S4's alone: a plan is kept, and no bounds of it reach .9999.
    let mut session = crate::testing::engines(ScriptedPlanner::answering([Ok(replanned())]));
    let mut a = adaptation(0, true);
    a.config.planner.mode = crate::planner::PlannerMode::Paper;
    let applied = a.apply_set(&[event(0, Change::MissionProbability { value: 0.9999 }), misallocate()], &mut session);
    let d = applied.unwrap().decision;
    assert_eq!((d.decision, d.stages.len()), (DecisionKind::NoPlan, 5));
    assert_eq!(d.reason.as_deref(), Some("no solution of the new plan reaches P >= 0.9999"));
    assert_eq!(a.plan(), &plan(), "the old plan stays deployed");
}

#[test]
fn a_stage_failing_after_the_change_is_no_plan_with_its_error_and_the_change_stays() {
    let crashed = || Err(Error::Planner("the engine crashed".into()));
    let mut session = crate::testing::engines(ScriptedPlanner::answering([crashed(), crashed()]));
    let mut a = adaptation(0, true);
    let applied = a.apply_set(&[misallocate()], &mut session).unwrap();
    let (d, failure) = (applied.decision, applied.failure.unwrap());
    assert_eq!(failure.to_string(), "planner: the engine crashed");
    assert_eq!((d.decision, d.reason.as_deref()), (DecisionKind::NoPlan, None));
    assert_eq!(d.stages, ["S0", "S1", "S2"]);
    assert_eq!((d.probability_of_success, d.expected_cost), (None, None));
    assert_eq!(d.error, Some(StageError { exit_code: 6, message: failure.to_string() }));
    assert_eq!(a.mission().requirements.min_assignment_probability, 0.8);
    assert_eq!((bounds(&a), a.log().decisions.len()), ((1, 1), 1), "the old plan stays deployed");
    // The next event decides on the knowledge in force: the misallocation is still there, A3 fails
    // again, and `apply` returns the stage's error, which its decision records too.
    let e = a.apply(&event(1, Change::MissionProbability { value: 0.5 }), &mut session).unwrap_err();
    assert_eq!(e.exit_code(), 6);
    let last = a.log().decisions.last().unwrap();
    assert_eq!((last.decision, last.error.as_ref().map(|e| e.exit_code)), (DecisionKind::NoPlan, Some(6)));
}

#[test]
fn decision_names_are_those_of_adaptation_json() {
    use DecisionKind::*;
    for kind in [None, A1, A2, A3, NoPlan] {
        assert_eq!(serde_json::to_value(kind).unwrap(), kind.to_string());
    }
}

#[test]
fn a_change_set_is_one_decision_made_on_the_state_after_all_of_it() {
    let mut session = no_planner();
    let c4 = event(1, Change::AgentProbability { agent: "a".into(), task: "x".into(), value: 0.5 });
    // One at a time: the failure needs nothing, the C4 then re-synthesises.
    let mut apart = adaptation(3, false);
    assert_eq!(apart.apply(&fail(1, "a", "x"), &mut session).unwrap().decision, DecisionKind::None);
    let second = apart.apply(&c4, &mut session).unwrap();
    assert_eq!(second.decision, DecisionKind::A2);
    // As one set: one decision, the strongest tactic (A2), on the state after both.
    let mut together = adaptation(3, false);
    let applied = together.apply_set(&[fail(1, "a", "x"), c4.clone()], &mut session).unwrap();
    let d = applied.decision;
    assert!(applied.failure.is_none());
    assert_eq!((d.decision, &d.stages, d.time), (DecisionKind::A2, &second.stages, 1.0));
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
    let mut session = no_planner();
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
    assert_eq!(sets[3].as_ref().unwrap()[0].time, 4.0);
    // A bad member refuses its set, named by its number among the events.
    let sets = read_events(
        r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}, {"time": 1, "change": "weather"}]"#,
    )
    .unwrap();
    assert!(sets[0].as_ref().unwrap_err().to_string().starts_with("events[1]: unknown variant `weather`"));
    // A field of the wrong type is named, though serde reads a change's fields without their path.
    for (event, place) in [
        (r#"{"time": 1, "change": "mission_probability", "value": "x"}"#, "events[0].value: invalid type: string"),
        (r#"{"time": 1, "change": "task_failure", "agent": 7, "task": "x"}"#, "events[0].agent: invalid type: integer"),
    ] {
        let e = read_events(event).unwrap().remove(0).unwrap_err().to_string();
        assert!(e.starts_with(place), "{e}");
    }
    // A JSON-lines file whose first line is an array is JSON lines all the same.
    let sets = read_events(
        "[{\"time\": 1, \"change\": \"mission_probability\", \"value\": 0.6}]\n{\"time\": 2, \"change\": \"mission_probability\", \"value\": 0.7}",
    )
    .unwrap();
    assert_eq!(sets.len(), 2);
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
    let mut session = no_planner();
    let mut a = adaptation(3, false);
    let line = r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
                   {"time": 1, "change": "agent_probability", "agent": "a", "task": "x", "value": 0.5}]"#
        .replace('\n', " ");
    let d = a.apply_line(&line, &mut session).unwrap().unwrap().decision;
    assert_eq!((d.decision, d.changes.len()), (DecisionKind::A2, 2));
    let e = a.apply_line(r#"{"time": 1, "change": "mission_probability", "value": 0.6}"#, &mut session).unwrap_err();
    assert!(e.to_string().starts_with("events[2].time: the changes of time 1 were decided already"), "{e}");
    let line = r#"{"time": 2, "change": "mission_probability", "value": 0.6}"#;
    let d = a.apply_line(line, &mut session).unwrap().unwrap().decision;
    assert_eq!(d.time, 2.0);
    assert_eq!(a.log().decisions.len(), 2);
}

// --degrade: a plan by consent where none keeps p_succ.

fn degrading(deployed: usize, replan: bool) -> Adaptation {
    let mut a = adaptation(deployed, replan);
    a.config.degrade = true;
    a
}

#[test]
fn degrade_deploys_the_plans_largest_bounds_below_p_succ_flagged_and_nothing_without_consent() {
    let mut session = no_planner();
    let p99 = event(0, Change::MissionProbability { value: 0.99 });
    let mut refused = adaptation(0, false);
    assert_eq!(refused.apply(&p99, &mut session).unwrap().decision, DecisionKind::NoPlan);
    assert_eq!(bounds(&refused), (1, 1), "without consent the plan stays");
    // No plan of the set reaches .99; the best the deployed plan can do is (3, 3), a member.
    let mut a = degrading(0, false);
    let d = a.apply(&p99, &mut session).unwrap();
    assert_eq!((d.decision, bounds(&a)), (DecisionKind::A1, (3, 3)));
    assert_close(d.probability_of_success, task(0.9, 2.0, 3).0 * task(0.7, 1.0, 3).0);
    assert_eq!(d.degraded, Some(Degraded { dropped: Vec::new(), below_p_succ: true, p_succ: 0.99 }));
    assert!(a.log().table().contains("at 0: DEGRADED: P from now below p_succ 0.99"), "{}", a.log().table());
    // Not in the set, the largest bounds are checked and added to it (A2).
    let mut a = degrading(0, false);
    a.set.pop();
    let d = a.apply(&p99, &mut session).unwrap();
    assert_eq!((d.decision, d.stages.clone(), bounds(&a)), (DecisionKind::A2, vec![Stage::S3, Stage::S4], (3, 3)));
    assert_close(d.probability_of_success, task(0.9, 2.0, 3).0 * task(0.7, 1.0, 3).0);
    // Both tasks and the two moves of 1 still to make.
    assert_close(d.expected_cost, task(0.9, 2.0, 3).1 + task(0.7, 1.0, 3).1 + 2.0);
}

#[test]
fn degrade_drops_the_fewest_optional_tasks_that_let_a_replan_keep_p_succ() {
    // y is optional; .9985 is past any allocation of both (.999^2), not of x alone (.999).
    let spec = SPEC.replace(r#"{"id": "y", "location": "l2"}"#, r#"{"id": "y", "location": "l2", "optional": true}"#);
    let mission = Mission::parse("tiny", &spec).unwrap();
    assert!(mission.task("y").unwrap().optional);
    let only_x = plan_of("scripted", vec![("a", work("x", "l1"))]);
    let mut session = crate::testing::engines(ScriptedPlanner::answering([Ok(only_x.clone())]));
    let config = AdaptConfig { degrade: true, ..adaptation(0, true).config };
    let mut a = Adaptation::new(mission, plan(), set(), 0, config).unwrap();
    let d = a.apply(&event(0, Change::MissionProbability { value: 0.9985 }), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    assert_eq!(d.degraded, Some(Degraded { dropped: vec!["y".into()], below_p_succ: false, p_succ: 0.9985 }));
    assert_eq!((a.plan(), a.mission().task("y")), (&only_x, None));
    assert_close(d.probability_of_success, task(0.9, 2.0, 3).0);
    assert!(a.log().table().contains("DEGRADED: y dropped (optional) to keep p_succ 0.9985"));
}
