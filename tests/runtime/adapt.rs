//! Runtime adaptation with the real ENHSP (A3) on the paper's Example 3 plan, its Pareto set synthesised
//! once by Storm: the RQ2 scenario, and A3 (or no plan) for each kind of change.

use crate::common::*;
use orchestrate::adapt::{AdaptConfig, Adaptation, AdaptationLog, Change, Decision, DecisionKind, Event, parse_events};
use orchestrate::assert_near;
use orchestrate::error::exit;
use orchestrate::pipeline;
use orchestrate::plan::Step;
use orchestrate::planner::{PlannerConfig, PlannerMode};
use orchestrate::search::SearchConfig;
use orchestrate::search::SearchKind;
use orchestrate::session::Session;
use orchestrate::stages::Stage;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// spec.json and the Example 3 plan.json, synthesised by S3-S4 with Storm (the default search).
fn run() -> &'static Path {
    let mut session = Session::default();
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let input = run_folder(dir.path(), "vineyard", &example3());
        let out = dir.path().join("run");
        pipeline::synthesize(&input, &out, &SearchConfig::default(), &mut session).unwrap();
        (dir, out)
    })
    .1
}

fn open(config: AdaptConfig) -> Adaptation {
    orchestrate::monitor::knowledge(run(), config).unwrap()
}

fn failure(time: u32, agent: &str, task: &str) -> Event {
    Event { time: f64::from(time), change: Change::TaskFailure { agent: agent.into(), task: task.into() } }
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
    assert_near!(d.probability_of_success.unwrap(), p, 1e-12);
    assert_near!(d.expected_cost.unwrap(), e, 1e-9);
}

#[test]
fn rq2_scenario_gives_none_a1_none_a2_a3_and_keeps_every_plan_feasible() {
    let mut session = Session::default();
    // The paper deploys Plan A, which allows t1l4 exactly two attempts; here, the cheapest such plan.
    let report = orchestrate::files::read_report(&run().join("pareto.json")).unwrap();
    let plan_a = (0..report.solutions.len())
        .filter(|&i| report.solutions[i].feasible && report.solutions[i].max_attempts["worker2"]["t1l4"] == 2)
        .min_by(|&i, &j| report.solutions[i].expected_cost.total_cmp(&report.solutions[j].expected_cost))
        .expect("a feasible solution with two attempts of t1l4");
    let mut adaptation = open(AdaptConfig { deploy: Some(plan_a), ..AdaptConfig::default() });
    let text = std::fs::read_to_string(root().join("specs/vineyard-rq2-events.json")).unwrap();
    let mut kinds = Vec::new();
    for event in parse_events(&text).unwrap().concat() {
        let d = adaptation.apply(&event, &mut session).unwrap();
        assert_feasible(&adaptation, &d);
        kinds.push(d.decision);
    }
    use DecisionKind::*;
    assert_eq!(kinds, [None, A1, None, A2, A3]);
    let log = adaptation.log().clone();
    let stages: Vec<&[Stage]> = log.decisions.iter().map(|d| d.stages.as_slice()).collect();
    assert_eq!(stages[..4], [&[][..], &[], &[], &[Stage::S3, Stage::S4]]);
    assert_eq!(stages[4], ["S0", "S1", "S2", "S3", "S4"]);
    // A3 took t3l9 from worker2, below the new gamma.
    assert_closed_form(&adaptation, &log.decisions[4]);
    let t3l9 =
        adaptation.plan().actions.iter().find(|a| matches!(&a.step, Step::Do { task, .. } if task == "t3l9")).unwrap();
    assert_ne!(t3l9.agent, "worker2");
    // Each decision states when the plan it deploys finishes, on the mission's clock: A3's new plan
    // starts at 11 (one unit after the change), so its own schedule's makespans plus 11.
    use orchestrate::plan::schedule::Schedule;
    let (mission, plan) = (adaptation.mission(), adaptation.plan());
    let bounds = &adaptation.deployed().max_attempts;
    let a3 = log.decisions[4].makespan.unwrap();
    assert_eq!(a3.nominal, 11.0 + Schedule::nominal(mission, plan).makespan);
    assert_eq!(a3.worst_case, 11.0 + Schedule::worst_case(mission, plan, bounds).makespan);
    // Every decision has them, the worst case never before the nominal.
    let first = log.decisions[0].makespan.unwrap();
    assert!(first.nominal <= first.worst_case && log.decisions.iter().all(|d| d.makespan.is_some()));
    // And says why: what triggered it, for A1 how many plans each step left (never more than the one
    // before), the rule, the bounds it changed, and the cost spent so far (growing).
    let why: Vec<&orchestrate::record::Explanation> = log.decisions.iter().map(|d| d.why.as_ref().unwrap()).collect();
    assert!(why[0].trigger.starts_with("the deployed plan's P from now") && why[0].bounds.is_empty());
    assert!(
        why[1].survivors.windows(2).all(|w| w[1].left <= w[0].left) && why[1].rule.as_deref() == Some("--prefer cost")
    );
    assert!(!why[1].bounds.is_empty() && why[1].bounds.iter().all(|b| b.from != b.to));
    assert!(
        why[3].trigger.contains("are stale")
            && why[4].trigger.starts_with("gamma 0.9: worker2 may no longer be allocated t3l9")
    );
    assert!(why[4].bounds.iter().any(|b| b.agent == "worker2" && b.task == "t3l9" && b.to.is_none()));
    assert!(why.windows(2).all(|w| w[1].spent >= w[0].spent) && why[4].spent > 0.0);
    eprintln!("{}", serde_json::to_string_pretty(&log).unwrap());
}

#[test]
fn c1_spending_the_largest_bound_replans_from_where_the_agents_stand() {
    let mut session = Session::default();
    let mut adaptation = open(AdaptConfig::default());
    // Retry(worker2, t1) is 5: the first four failures are borne by the set, the fifth by none of it.
    for time in 1..5 {
        let d = adaptation.apply(&failure(time, "worker2", "t1l4"), &mut session).unwrap();
        assert!(matches!(d.decision, DecisionKind::None | DecisionKind::A1), "{d:?}");
    }
    let d = adaptation.apply(&failure(5, "worker2", "t1l4"), &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3);
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
    // worker2 stands at l4 and nothing is done yet.
    assert_eq!(adaptation.mission().agent("worker2").unwrap().location, "l4");
    assert_eq!(adaptation.mission().tasks.len(), 10);
}

#[test]
fn c2_beyond_every_plan_of_the_set_replans_and_the_exact_search_meets_it() {
    let mut session = Session::default();
    let exact = SearchConfig { search: SearchKind::Exact, ..AdaptConfig::default().search };
    let mut adaptation = open(AdaptConfig { search: exact, ..AdaptConfig::default() });
    let best = report_best_probability();
    let target = (best + 1.0) / 2.0;
    let d = adaptation
        .apply(&Event { time: 0.0, change: Change::MissionProbability { value: target } }, &mut session)
        .unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
}

#[test]
#[ignore = "heavy: an A3 through ENHSP that finds no plan (~5 s)"]
fn c2_that_no_plan_can_meet_is_recorded_as_no_plan() {
    let mut session = Session::default();
    let exact = SearchConfig { search: SearchKind::Exact, ..AdaptConfig::default().search };
    // p_succ-aware A3 (the default) knows before S1 that no allocation reaches P = 1; the paper's
    // cost-only A3 plans, synthesises, and finds no feasible solution.
    for (mode, stages, reason) in [
        (PlannerMode::Psucc, &["S0"][..], "no allocation can reach P >= 1: the best is P = "),
        (PlannerMode::Paper, &["S0", "S1", "S2", "S3", "S4"][..], "no solution of the new plan reaches P >= 1"),
    ] {
        let planner = PlannerConfig { mode, ..PlannerConfig::default() };
        let mut adaptation = open(AdaptConfig { search: exact.clone(), planner, ..AdaptConfig::default() });
        let before = adaptation.plan().clone();
        let d = adaptation
            .apply(&Event { time: 0.0, change: Change::MissionProbability { value: 1.0 } }, &mut session)
            .unwrap();
        assert_eq!(d.decision, DecisionKind::NoPlan);
        assert_eq!(d.stages, stages);
        assert_eq!((d.probability_of_success, d.expected_cost), (None, None));
        assert!(d.reason.as_ref().unwrap().contains(reason), "{d:?}");
        assert_eq!(adaptation.plan(), &before);
        assert_eq!(adaptation.log().decisions.len(), 1);
    }
}

#[test]
fn c4_below_gamma_replans_without_that_allocation() {
    let mut session = Session::default();
    let mut adaptation = open(AdaptConfig::default());
    let change = Change::AgentProbability { agent: "worker2".into(), task: "t3l9".into(), value: 0.3 };
    let d = adaptation.apply(&Event { time: 0.0, change }, &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3);
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
    assert!(!adaptation.mission().can_allocate("worker2", "t3l9"));
}

fn report_best_probability() -> f64 {
    let report = orchestrate::files::read_report(&run().join("pareto.json")).unwrap();
    report.solutions.iter().map(|s| s.probability_of_success).fold(0.0, f64::max)
}

// The binary's adaptation sessions: the log kept through a kill, failures logged, exit statuses.

/// A copy of the shared run folder, which the binary may write into.
fn run_copy() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("run");
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(run()).unwrap().map(Result::unwrap) {
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), copy.join(entry.file_name())).unwrap();
        }
    }
    (dir, copy)
}

fn adapt(run: &Path, extra: &[&str]) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"));
    c.args(["adapt", "--run", run.to_str().unwrap()]).args(extra);
    c
}

/// A live session (`--events -`), its three streams piped.
fn live(run: &Path, extra: &[&str]) -> std::process::Child {
    adapt(run, &[&["--events", "-"], extra].concat())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs a live session on `lines` (stdin closed after them): its output and printed decisions.
fn follow(run: &Path, extra: &[&str], lines: &[String]) -> (std::process::Output, Vec<Decision>) {
    use std::io::Write;
    let mut child = live(run, extra);
    child.stdin.take().unwrap().write_all((lines.join("\n") + "\n").as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    let printed = String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (o, printed)
}

fn saved_log(run: &Path) -> AdaptationLog {
    serde_json::from_str(&std::fs::read_to_string(run.join("adaptation.json")).unwrap()).unwrap()
}

fn stderr_tail(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or_default().to_string()
}

/// C2 at the spec's own p_succ: changes nothing, so the deployed plan stays ("none").
fn same_p_succ(time: u32) -> String {
    let p = mission("vineyard").requirements.mission_probability_of_success;
    format!(r#"{{"time": {time}, "change": "mission_probability", "value": {p}}}"#)
}

/// C4 below gamma on a task of worker2's: forces A3.
fn forcing_a3(time: u32) -> String {
    format!(r#"{{"time": {time}, "change": "agent_probability", "agent": "worker2", "task": "t3l9", "value": 0.3}}"#)
}

/// A planner timeout far below the driver's start-up time: A3 cannot succeed.
/// ENHSP-opt, which needs more than 50 ms on the derived vineyard (cpsat does not: it solves it in a few).
const NO_TIME_TO_PLAN: [&str; 4] = ["--planner", "enhsp-opt", "--planner-timeout", "0.05"];

/// The decision of an event at time 0 that keeps the deployed plan: P and E of the whole plan.
fn assert_whole_plan_values(d: &Decision) {
    let report = orchestrate::files::read_report(&run().join("pareto.json")).unwrap();
    let deployed = &report.solutions[report.deployed.unwrap()];
    let (p, e) = closed_form(&mission("vineyard"), &example3(), &deployed.max_attempts);
    assert_near!(d.probability_of_success.unwrap(), p, 1e-9, "{d:?} vs P = {p}");
    assert_near!(d.expected_cost.unwrap(), e, 1e-9, "{d:?} vs E = {e}");
}

/// A timed-out A3: "no plan" after S0-S2, the error with exit code 4, no values, no reason.
fn assert_timed_out(d: &Decision) {
    assert_eq!((d.decision, d.stages.as_slice()), (DecisionKind::NoPlan, &[Stage::S0, Stage::S1, Stage::S2][..]));
    let error = d.error.as_ref().unwrap();
    assert_eq!(error.exit_code, exit::TIMEOUT);
    assert!(error.message.contains("timed out after 0.05 s"), "{error:?}");
    assert_eq!((d.probability_of_success, d.expected_cost, &d.reason), (None, None, &None));
}

#[test]
fn a_live_session_killed_after_a_decision_leaves_that_decision_in_adaptation_json() {
    use std::io::{BufRead, BufReader, Write};
    use std::os::unix::process::ExitStatusExt;
    let (_dir, run) = run_copy();
    // Its temporary folders in one of the test's own, to see that none outlives it.
    let temp = tempfile::tempdir().unwrap();
    let mut child = adapt(&run, &["--events", "-"])
        .env("TMPDIR", temp.path())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    writeln!(stdin, "{}", same_p_succ(0)).unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let printed: Decision = serde_json::from_str(&line).unwrap();
    // Killed while it waits for the next event, stdin still open.
    child.kill().unwrap();
    assert_eq!(child.wait().unwrap().signal(), Some(libc::SIGKILL));
    drop(stdin);
    let log = saved_log(&run);
    assert_eq!(log.decisions, std::slice::from_ref(&printed));
    assert_eq!(printed.decision, DecisionKind::None);
    assert_whole_plan_values(&printed);
    let names: Vec<_> = std::fs::read_dir(&run).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(!names.iter().any(|n| n.to_string_lossy().contains("partial")), "{names:?}");
    // The planner worker, orphaned, ends its tree and removes its folders (the tree's, its own).
    let start = std::time::Instant::now();
    while std::fs::read_dir(temp.path()).unwrap().next().is_some() && start.elapsed().as_secs() < 10 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let left: Vec<_> = std::fs::read_dir(temp.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
#[ignore = "heavy: waits out a planner timeout (~5 s)"]
fn a3_whose_planner_times_out_is_logged_as_no_plan_with_its_error_and_the_change_stays() {
    let (dir, run) = run_copy();
    let events = dir.path().join("events.jsonl");
    std::fs::write(&events, [forcing_a3(0), same_p_succ(1)].join("\n")).unwrap();
    let o = adapt(&run, &[&["--events", events.to_str().unwrap()], &NO_TIME_TO_PLAN[..]].concat()).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::TIMEOUT), "{}", String::from_utf8_lossy(&o.stderr));
    let log = saved_log(&run);
    assert_eq!(log.decisions.len(), 2);
    // The C4 stays in force: the harmless C2 after it needs A3 again, which times out again.
    for d in &log.decisions {
        assert_timed_out(d);
    }
    assert_eq!(
        [log.decisions[0].change_names(), log.decisions[1].change_names()],
        ["agent_probability", "mission_probability"]
    );
    assert_eq!(stderr_tail(&o), format!("error: {}", log.decisions[0].error.as_ref().unwrap().message));
    // The table names the failure; the failed A3 left no folder behind.
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    let failed = format!("at 0: agent_probability failed (exit code {}): ", exit::TIMEOUT);
    assert!(table.contains(&failed), "{table}");
    let names: Vec<_> = std::fs::read_dir(&run).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(!names.iter().any(|n| n.to_string_lossy().contains("a3-t")), "{names:?}");
}

#[test]
#[ignore = "heavy: three live sessions, two starting ENHSP for an A3 that times out (~6 s)"]
fn a_live_session_exits_0_2_or_the_failures_code_once_the_stream_ends() {
    let (_dir, run) = run_copy();
    // Nothing refused, nothing failed.
    let (o, printed) = follow(&run, &[], &[same_p_succ(0)]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
    assert_whole_plan_values(&printed[0]);
    // A3's planner times out: logged, the loop goes on, the session ends with the timeout's code.
    let (o, printed) = follow(&run, &NO_TIME_TO_PLAN, &[forcing_a3(0), same_p_succ(1)]);
    assert_eq!(o.status.code(), Some(exit::TIMEOUT), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!((printed.len(), &saved_log(&run).decisions), (2, &printed));
    printed.iter().for_each(assert_timed_out);
    // A refused line changes nothing, the next lines are answered, and it wins over the failure.
    let lines = [same_p_succ(0), "{oops".into(), forcing_a3(1)];
    let (o, printed) = follow(&run, &NO_TIME_TO_PLAN, &lines);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!((printed.len(), &saved_log(&run).decisions), (2, &printed));
    assert_whole_plan_values(&printed[0]);
    assert_timed_out(&printed[1]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.lines().any(|l| l.starts_with("error: events[1]: malformed JSON")), "{stderr}");
    assert!(
        stderr_tail(&o).starts_with("error: --events -: 1 of 3 events refused (first: events[1]: malformed JSON"),
        "{stderr}"
    );
}

#[test]
fn a_bad_event_in_a_file_keeps_the_decisions_before_it_names_it_and_exits_2() {
    let mut session = Session::default();
    let (dir, run) = run_copy();
    let good = [same_p_succ(0), r#"{"time": 1, "change": "task_failure", "agent": "worker2", "task": "t1l4"}"#.into()];
    // The library's decisions on the same events.
    let mut expected = open(AdaptConfig::default());
    let expected: Vec<Decision> =
        good.iter().map(|l| expected.apply(&parse_events(l).unwrap()[0][0], &mut session).unwrap()).collect();
    let bad = r#"{"time": 2, "change": "mission_probability", "value": 1.7}"#;
    let events = dir.path().join("events.jsonl");
    std::fs::write(&events, [&good[..], &[bad.into(), same_p_succ(3)]].concat().join("\n")).unwrap();
    let o = adapt(&run, &["--events", events.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert_eq!(stderr_tail(&o), "error: events[2].value: 1.7 is not in (0, 1]");
    let log = saved_log(&run);
    assert_eq!(log.decisions.len(), 2);
    for (d, e) in log.decisions.iter().zip(&expected) {
        assert_eq!((d.time, &d.changes, d.decision, &d.stages), (e.time, &e.changes, e.decision, &e.stages));
        assert_near!(d.probability_of_success.unwrap(), e.probability_of_success.unwrap(), 1e-9);
        assert_near!(d.expected_cost.unwrap(), e.expected_cost.unwrap(), 1e-9);
    }
    assert_whole_plan_values(&log.decisions[0]);
    // The table shows the decisions kept: a header and two rows, then why each was made.
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 5, "{out}");
    assert_eq!(out.lines().filter(|l| l.starts_with("why at ")).count(), 2, "{out}");
    // In an array, an event that is not one is refused the same way.
    let array = dir.path().join("events.json");
    std::fs::write(&array, format!(r#"[{}, {{"time": 1, "change": "weather"}}]"#, same_p_succ(0))).unwrap();
    let o = adapt(&run, &["--events", array.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr_tail(&o).starts_with("error: events[1]: unknown variant `weather`"), "{}", stderr_tail(&o));
    assert_eq!(saved_log(&run).decisions.len(), 1);
}

#[test]
fn an_a3_after_a_run_with_the_cost_objective_plans_for_cost() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ward");
    let ward = spec("ward");
    let o = orchestrate(&[
        "run",
        "--spec",
        ward.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--objective",
        "cost",
        "--checker",
        "native",
    ]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    // The courier's first delivery now fails seven times in ten: no plan of the set reaches p_succ,
    // and A3 re-plans.
    let events = dir.path().join("events.json");
    let change =
        r#"[{"time": 1, "change": "agent_probability", "agent": "courier", "task": "deliver1", "value": 0.3}]"#;
    std::fs::write(&events, change).unwrap();
    let o = orchestrate(&[
        "adapt",
        "--run",
        out.to_str().unwrap(),
        "--events",
        events.to_str().unwrap(),
        "--checker",
        "native",
    ]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let a3 = out.join("a3-t1");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a3.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["stages"]["S2"]["planner"]["objective"], "cost", "{record}");
    let plan: orchestrate::plan::Plan = orchestrate::files::read_json(&a3.join("plan.json")).unwrap();
    // deliver1 goes to the nurse (p_succ needs it); the other deliveries stay with the cheaper courier.
    let by = |task: &str| plan.tasks().find(|(_, t)| *t == task).map(|(a, _)| a.to_string()).unwrap();
    assert_eq!(by("deliver1"), "nurse", "{}", plan.to_text());
    assert!(["deliver2", "deliver3", "deliver4"].iter().all(|t| by(t) == "courier"), "{}", plan.to_text());
}

#[test]
fn a_lost_agent_is_replanned_around_and_one_nobody_can_stand_in_for_leaves_the_plan_unsafe() {
    let mut session = Session::default();
    // r1 stops at 4 (its first move under way) with its sprays to do: r2 (alike) can do them, from
    // l1; the new plan gives r1 nothing, keeps worker2's progress, replays without r1 and never
    // enters where r1 stopped.
    let mut adaptation = open(AdaptConfig::default());
    let lost = Event { time: 4.0, change: Change::AgentLost { agent: "r1".into() } };
    let d = adaptation.apply(&lost, &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    assert!(!d.unsafe_plan && d.why.as_ref().unwrap().trigger.starts_with("r1 was lost at 4 with"), "{d:?}");
    assert_feasible(&adaptation, &d);
    let (derived, plan) = (adaptation.mission(), adaptation.plan());
    assert!(derived.agent("r1").is_none() && plan.actions.iter().all(|a| a.agent != "r1"));
    assert!(plan.tasks().any(|(agent, _)| agent == "r2"), "r2 takes over r1's sprays");
    // The location r1 stopped on is closed: the plan replays on a roadmap without it.
    assert_eq!(derived.locations.len(), mission("vineyard").locations.len() - 1);
    // Events about r1 are refused from now on.
    let e = adaptation.apply(&failure(5, "r1", "t2l5"), &mut session).unwrap_err().to_string();
    assert!(e.contains("r1 was lost at 4"), "{e}");

    // Without r2 nobody else may spray: no plan, saying so, and the old plan, which still gives r1
    // its sprays, is marked unsafe.
    let dir = tempfile::tempdir().unwrap();
    let mut spec = mission("vineyard").to_spec();
    spec.agents.retain(|a| a.id != "r2");
    let out = example3_run(&spec, dir.path(), &mut session);
    let mut alone = orchestrate::monitor::knowledge(&out, AdaptConfig::default()).unwrap();
    let d = alone.apply(&lost, &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::NoPlan, "{d:?}");
    assert!(d.unsafe_plan, "{d:?}");
    let reason = d.reason.unwrap();
    assert!(reason.starts_with("no agent able to reach") && reason.contains("can do t2"), "{reason}");
    assert!(d.why.unwrap().trigger.starts_with("r1 was lost at 4"));
    // Lost on the location of its task under way, nobody can reach the task there.
    let mut at_task = open(AdaptConfig::default());
    let d =
        at_task.apply(&Event { time: 5.0, change: Change::AgentLost { agent: "r1".into() } }, &mut session).unwrap();
    assert!(d.unsafe_plan && d.reason.unwrap().ends_with("t2l5 is at l5, where the lost r1 stands"));
}

/// A run folder of `spec` with the Example 3 plan, synthesised with the native checker.
fn example3_run(spec: &orchestrate::mission::Spec, dir: &Path, session: &mut Session) -> PathBuf {
    let spec = serde_json::to_string(spec).unwrap();
    let input = input_folder(&dir.join("input"), &spec, &serde_json::to_string(&example3()).unwrap());
    let out = dir.join("run");
    let config = SearchConfig { checker: orchestrate::checker::CheckerKind::Native, ..SearchConfig::default() };
    pipeline::synthesize(&input, &out, &config, session).unwrap();
    out
}

/// The best P any allocation reaches, by brute force over the spec's capabilities: each task by the
/// agent (PSuccess >= gamma) whose largest bound gives it the most, 1 - (1 - p)^R.
fn best_any_allocation(m: &orchestrate::mission::Mission) -> f64 {
    let gamma = m.requirements.min_assignment_probability;
    m.tasks
        .iter()
        .map(|t| {
            m.agents
                .iter()
                .flat_map(|a| &a.capabilities)
                .filter(|c| c.task_type == t.task_type && c.probability_of_success >= gamma)
                .map(|c| 1.0 - (1.0 - c.probability_of_success).powi(c.max_attempts as i32))
                .fold(0.0, f64::max)
        })
        .product()
}

#[test]
fn degrade_deploys_the_best_p_any_allocation_reaches_flagged_where_p_succ_is_out_of_reach() {
    let mut session = Session::default();
    let p1 = Event { time: 0.0, change: Change::MissionProbability { value: 1.0 } };
    let mut adaptation = open(AdaptConfig { degrade: true, ..AdaptConfig::default() });
    let d = adaptation.apply(&p1, &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    let degraded = d.degraded.clone().unwrap();
    assert!(degraded.below_p_succ && degraded.dropped.is_empty(), "{d:?}");
    // The plan replays; its P is the closed form's at its bounds, and the best of any allocation.
    adaptation.plan().replay(adaptation.mission()).unwrap();
    assert_closed_form(&adaptation, &d);
    assert_near!(d.probability_of_success.unwrap(), best_any_allocation(&mission("vineyard")), 1e-9);
    assert_eq!(adaptation.mission().requirements.mission_probability_of_success, 1.0, "p_succ stays in force");
}

#[test]
fn degrade_drops_the_tasks_only_a_lost_agent_could_do_where_they_are_optional() {
    let mut session = Session::default();
    // Without r2 nobody but r1 sprays; the sprays may wait. Lost at 4, r1's sprays are dropped and
    // the rest re-planned, keeping p_succ.
    let dir = tempfile::tempdir().unwrap();
    let mut spec = mission("vineyard").to_spec();
    spec.agents.retain(|a| a.id != "r2");
    let mut sprays = Vec::new();
    for x in spec.tasks.iter_mut().filter(|t| t.id == "t2").flat_map(|t| &mut t.instances) {
        x.optional = true;
        sprays.push(x.id.clone());
    }
    let out = example3_run(&spec, dir.path(), &mut session);
    let lost = Event { time: 4.0, change: Change::AgentLost { agent: "r1".into() } };
    let mut refused = orchestrate::monitor::knowledge(&out, AdaptConfig::default()).unwrap();
    assert_eq!(refused.apply(&lost, &mut session).unwrap().decision, DecisionKind::NoPlan);
    let mut adaptation =
        orchestrate::monitor::knowledge(&out, AdaptConfig { degrade: true, ..AdaptConfig::default() }).unwrap();
    let d = adaptation.apply(&lost, &mut session).unwrap();
    assert_eq!(d.decision, DecisionKind::A3, "{d:?}");
    let mut dropped = d.degraded.clone().unwrap().dropped;
    dropped.sort();
    sprays.sort();
    assert_eq!(dropped, sprays);
    assert!(!d.unsafe_plan);
    assert_feasible(&adaptation, &d);
    assert_closed_form(&adaptation, &d);
    assert!(adaptation.plan().actions.iter().all(|a| a.agent != "r1"));
}
