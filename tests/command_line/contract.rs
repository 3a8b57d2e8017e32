//! The binary's contract: exit codes, messages that name the place, and no half-written output.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::error::exit;
use std::path::Path;

/// `orchestrate run --spec SPEC --out OUT EXTRA...` with extra environment variables.
fn run(spec: &str, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut args = vec!["run", "--spec", spec, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    orchestrate_env(&args, env)
}

fn write_spec(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(spec("m2")).unwrap()).unwrap();
    edit(&mut v);
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, v.to_string()).unwrap();
    path.display().to_string()
}

#[test]
fn an_invalid_spec_exits_2_names_the_place_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "bad", |v| v["agents"][1]["tasks"][0]["probability_of_success"] = 1.3.into());
    let out = dir.path().join("out");
    let o = run(&spec, &out, &[], &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert_eq!(
        stderr(&o).lines().last().unwrap(),
        format!("error: {spec}: agents[1].tasks[0].probability_of_success: 1.3 is not in [0, 1]")
    );
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary folder left behind");

    let o = orchestrate(&["run", "--spec", dir.path().join("missing.json").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr(&o).contains("missing.json: no such file"), "{}", stderr(&o));

    std::fs::write(dir.path().join("broken.json"), "{\n \"locations\": [\n").unwrap();
    let o = orchestrate(&["run", "--spec", dir.path().join("broken.json").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr(&o).contains("line 3 column 0: malformed JSON"), "{}", stderr(&o));
}

#[test]
fn an_unsolvable_mission_exits_3_with_the_planners_reason() {
    // Two locations: the robot at l2 blocks the only way in, and has nowhere to go.
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "blocked", |v| {
        v["locations"] = serde_json::json!([{"id": "l1"}, {"id": "l2"}]);
        v["paths"] = serde_json::json!([{"start_location": "l1", "end_location": "l2", "distance": 1}]);
        v["tasks"][2]["instances"] = serde_json::json!([{"id": "t3l2", "location": "l2"}]);
        v["agents"][1]["initial_location"] = "l2".into();
        v["agents"][1]["tasks"][1]["probability_of_success"] = 0.1.into();
    });
    let out = dir.path().join("out");
    let o = run(&spec, &out, &["--checker", "native"], &[]);
    assert_eq!(o.status.code(), Some(exit::UNSOLVABLE), "{}", stderr(&o));
    // Every routing of the relaxation (2) was tried and the search proved that no plan does it.
    assert!(
        stderr(&o).contains("the planner found no plan: without the one-agent-per-location rule"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("with it there is no plan, as no plan does"), "{}", stderr(&o));
    // A proof is an answer: the folder holds the spec and the engines' log, and no plan.
    assert!(out.join("spec.json").exists() && out.join("planner.log").exists() && !out.join("plan.json").exists());
}

#[test]
fn a_planner_timeout_exits_4() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run(spec("vineyard").to_str().unwrap(), &out, &["--planner", "symk-opt", "--planner-timeout", "0.5"], &[]);
    assert_eq!(o.status.code(), Some(exit::TIMEOUT), "{}", stderr(&o));
    assert!(stderr(&o).contains("the planner symk-opt timed out after 0.5 s"), "{}", stderr(&o));
    // The folder keeps the spec and what the engines said, which the message names.
    assert!(out.join("spec.json").exists() && !out.join("plan.json").exists());
    if out.join("planner.log").exists() {
        assert!(stderr(&o).contains(&format!("(the engines' log: {})", out.join("planner.log").display())));
    }
}

#[test]
fn a_missing_python_exits_2_with_the_setup_command() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run(spec("m2").to_str().unwrap(), &out, &[], &[("ORCHESTRATE_PYTHON", "/nonexistent/python")]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr(&o).contains("fix: bash scripts/setup.sh"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn no_feasible_solution_exits_5_and_keeps_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "strict", |v| v["constraints"]["mission_probability_of_success"] = 1.0.into());
    let out = dir.path().join("out");
    // The paper's cost-only planning, so that S4 is what finds no solution (the default mode knows
    // before S1 that no allocation reaches P = 1: tests/planning/psucc.rs).
    let o = run(&spec, &out, &["--checker", "native", "--json", "--planner-mode", "paper"], &[]);
    assert_eq!(o.status.code(), Some(exit::NO_FEASIBLE), "{}", stderr(&o));
    assert!(stderr(&o).contains("no solution reaches P >= 1"), "{}", stderr(&o));
    let report = orchestrate::files::read_report(&out.join("pareto.json")).unwrap();
    assert!(report.deployed.is_none());
    assert!(report.solutions.iter().all(|s| !s.feasible && s.probability_of_success < 1.0));
}

#[test]
fn json_output_is_pareto_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m2");
    let o = run(spec("m2").to_str().unwrap(), &out, &["--checker", "native", "--search", "exact", "--json"], &[]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
    assert_eq!(printed, file);
    assert_eq!(printed["search"], "exact");
    // Progress goes to stderr, never stdout.
    assert!(stderr(&o).contains("[S2] solving with the planner"));
}

#[test]
fn a_missing_java_exits_2_naming_the_package() {
    // The project's Python, but a PATH without java, which ENHSP needs.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let python = python();
    let o = run(
        spec("m2").to_str().unwrap(),
        &out,
        &["--planner", "enhsp-opt"],
        &[("PATH", "/nonexistent"), ("ORCHESTRATE_PYTHON", python.to_str().unwrap())],
    );
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("openjdk-17-jre-headless"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn adapt_reads_events_live_and_answers_each_as_it_arrives() {
    use std::io::{BufRead, BufReader, Write};
    let dir = tempfile::tempdir().unwrap();
    let input = run_folder(dir.path(), "vineyard", &example3());
    let run = dir.path().join("run");
    let o = synthesize_native(&input, &run);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
        .args(["adapt", "--run", run.to_str().unwrap(), "--events", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    // The first decision comes back before the next event is sent.
    writeln!(stdin, r#"{{"time": 1, "change": "task_failure", "agent": "worker2", "task": "t1l4"}}"#).unwrap();
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let first: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!(first["time"], 1);
    assert_eq!(first["changes"][0]["change"], "task_failure");
    // A bad event is refused and changes nothing; the next good one is answered.
    writeln!(stdin, r#"{{"time": 3, "change": "mission_probability", "value": 1.7}}"#).unwrap();
    writeln!(stdin, r#"{{"time": 4, "change": "mission_probability", "value": 0.8}}"#).unwrap();
    drop(stdin);
    line.clear();
    stdout.read_line(&mut line).unwrap();
    let second: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!((second["time"].as_u64(), second["decision"].as_str()), (Some(4), Some("none")));
    let o = child.wait_with_output().unwrap();
    // The refused line makes the session end with the input-error code once the stream is done.
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr(&o).contains("events[1].value: 1.7 is not in (0, 1]"), "{}", stderr(&o));
    let log: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("adaptation.json")).unwrap()).unwrap();
    assert_eq!(log["decisions"].as_array().unwrap().len(), 2);
    assert!(run.join("report.html").exists());
}

/// The README's mission is specs/example.json, and it plans to what the closed form says: ana
/// prunes (0.95), r1 sprays (0.8; it may not prune, 0.6 < gamma 0.7); the cheapest bounds meeting 0.9
/// are one attempt of pruning and two of spraying: P = .95 (1 - .2^2) = .912, E = 3 (1 + .05) +
/// (1 + .2 + .04) + the walks (2 and 3.5).
#[test]
fn the_readme_mission_is_the_example_spec_and_plans_to_its_closed_form() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let block = readme.split("```json\n").nth(1).and_then(|rest| rest.split("```").next()).unwrap();
    assert_eq!(block, std::fs::read_to_string(spec("example")).unwrap(), "README's mission vs specs/example.json");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("example");
    let o = run(spec("example").to_str().unwrap(), &out, &["--checker", "native", "--json"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let deployed = &report["solutions"][report["deployed"].as_u64().unwrap() as usize];
    assert_eq!(deployed["max_attempts"], serde_json::json!({"ana": {"prune-row1": 1}, "r1": {"spray-row2": 2}}));
    assert_near!(deployed["probability_of_success"].as_f64().unwrap(), 0.95 * 0.96, 1e-12);
    assert_near!(deployed["expected_cost"].as_f64().unwrap(), 3.0 * 1.05 + 1.24 + 5.5, 1e-9);
    let plan: orchestrate::plan::Plan = orchestrate::files::read_json(&out.join("plan.json")).unwrap();
    plan.replay(&mission("example")).unwrap();
}

/// A key the format does not know is a warning naming its place and the key meant, and the run goes
/// on; with --strict it is exit 2 before anything is written. Comments (`_` keys) are neither.
#[test]
fn unknown_keys_are_warnings_naming_the_nearest_known_key_or_with_strict_errors() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "typo", |v| {
        let task = v["agents"][0]["tasks"][0].as_object_mut().unwrap();
        let n = task.remove("number_of_retries").unwrap();
        task.insert("number_of_retries".into(), n);
        task.insert("retries".into(), 3.into());
        v["agents"][1]["battery_wh"] = 300.into();
        v["_comment"] = "a comment is no unknown key".into();
    });
    let out = dir.path().join("out");
    let o = run(&spec, &out, &["--checker", "native"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = stderr(&o);
    let warnings: Vec<&str> = said.lines().filter(|l| l.contains("unknown field")).map(str::trim).collect();
    assert_eq!(
        warnings,
        [
            "warning: agents[0].tasks[0].retries: unknown field, ignored (did you mean number_of_retries?)",
            "warning: agents[1].battery_wh: unknown field, ignored",
        ]
    );
    let strict = dir.path().join("strict");
    let o = run(&spec, &strict, &["--strict"], &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert_eq!(
        stderr(&o).lines().last().unwrap(),
        "error: agents[0].tasks[0].retries: unknown field (did you mean number_of_retries?); --strict refuses unknown \
         fields"
    );
    assert!(!strict.exists());
}

/// docs/spec.schema.json is what `orchestrate schema` prints, and the shipped specs hold no key it
/// does not know (their `_comment`s aside).
#[test]
fn the_schema_in_docs_is_current_and_the_shipped_specs_follow_it() {
    let o = orchestrate(&["schema"]);
    assert!(o.status.success());
    let printed = String::from_utf8(o.stdout).unwrap();
    let committed = std::fs::read_to_string(root().join("docs/spec.schema.json")).unwrap();
    assert_eq!(printed, committed, "docs/spec.schema.json is stale: orchestrate schema > docs/spec.schema.json");
    let schema: serde_json::Value = serde_json::from_str(&printed).unwrap();
    assert_eq!(schema["required"], serde_json::json!(["locations", "paths", "tasks", "agents", "constraints"]));
    for entry in std::fs::read_dir(root().join("specs")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        if path.extension().is_some_and(|e| e == "json") && text.contains("\"locations\"") {
            let (_, unknown) = orchestrate::mission::Spec::read(&text).unwrap();
            assert!(unknown.is_empty(), "{}: {unknown:?}", path.display());
        }
    }
}

#[test]
fn the_specs_objective_is_planned_and_an_engine_that_cannot_plan_it_is_refused_naming_cpsat() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), "ward", |v| {
        *v = serde_json::from_str(&std::fs::read_to_string(spec("ward")).unwrap()).unwrap();
        v["objective"] = "cost".into();
    });
    let out = dir.path().join("out");
    let o = run(&spec, &out, &["--checker", "native"], &[]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let s2 = &record["stages"]["S2"]["planner"];
    assert_eq!(s2["objective"], "cost", "{s2}");
    // Travel 25.5 (the courier does every delivery) and the six assignments' expected costs.
    let assigned = 4.0 * (1.0 + 0.05 + 0.05f64.powi(2) + 0.05f64.powi(3)) + 2.0 * 2.0 * (1.0 + 0.1 + 0.01 + 0.001);
    assert_near!(s2["value"].as_f64().unwrap(), 25.5 + assigned, 1e-9);
    assert_eq!(s2["proven_optimal"], true);
    // The flag overrides the spec: travel gives the nurse the deliveries again.
    let o = run(&spec, &out, &["--checker", "native", "--objective", "travel", "--force"], &[]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    assert!(std::fs::read_to_string(out.join("plan.txt")).unwrap().contains("do_task(nurse"));

    for (flags, says) in [
        (&["--planner", "symk-opt"][..], "--planner symk-opt: the PDDL engines minimise travel only"),
        (
            &["--planner-mode", "paper"][..],
            "--objective cost: the paper's planning (--planner-mode paper) minimises travel",
        ),
    ] {
        let o = run(&spec, &dir.path().join("refused"), flags, &[]);
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
        assert!(!dir.path().join("refused").exists(), "a refused setting leaves no folder");
    }
}

#[test]
fn a_work_limit_no_allocation_meets_exits_3_naming_every_limit_and_a_bad_one_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let ward = |nurse: f64, courier: f64| {
        move |v: &mut serde_json::Value| {
            *v = serde_json::from_str(&std::fs::read_to_string(spec("ward")).unwrap()).unwrap();
            v["agents"][0]["max_work"] = nurse.into();
            v["agents"][1]["max_work"] = courier.into();
        }
    };
    // A delivery is 4.0404 of the nurse's work and 1.0526 of the courier's: four do not fit.
    let spec = write_spec(dir.path(), "tight", ward(4.0, 2.0));
    let out = dir.path().join("tight-out");
    let o = run(&spec, &out, &["--checker", "native"], &[]);
    assert_eq!(o.status.code(), Some(exit::UNSOLVABLE), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "no allocation of the tasks keeps every agent within its max_work (\"nurse\" 4, \"courier\" 2) and reaches p_succ"
        ),
        "{}",
        stderr(&o)
    );
    assert!(out.join("spec.json").exists() && out.join("planner.log").exists() && !out.join("plan.json").exists());
    let spec = write_spec(dir.path(), "negative", ward(-1.0, 2.0));
    let o = run(&spec, &dir.path().join("negative-out"), &[], &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("agents[0].max_work: -1 is negative or not finite"), "{}", stderr(&o));
    assert!(!dir.path().join("negative-out").exists());
}

#[test]
fn a_deadline_no_plan_can_meet_exits_3_naming_it_and_the_pddl_engines_refuse_one() {
    let dir = tempfile::tempdir().unwrap();
    let by = |deadline: f64| {
        move |v: &mut serde_json::Value| {
            *v = serde_json::from_str(&std::fs::read_to_string(spec("vineyard")).unwrap()).unwrap();
            v["constraints"]["deadline"] = deadline.into();
        }
    };
    let spec = write_spec(dir.path(), "soon", by(2.0));
    let out = dir.path().join("soon-out");
    let o = run(&spec, &out, &["--checker", "native"], &[]);
    assert_eq!(o.status.code(), Some(exit::UNSOLVABLE), "{}", stderr(&o));
    assert!(stderr(&o).contains("no plan finishes by the deadline 2: none can before"), "{}", stderr(&o));
    assert!(out.join("spec.json").exists() && !out.join("plan.json").exists());
    let o = run(&spec, &dir.path().join("symk"), &["--planner", "symk-opt"], &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("a deadline is planned by cpsat"), "{}", stderr(&o));
    let spec = write_spec(dir.path(), "negative", by(-1.0));
    let o = run(&spec, &dir.path().join("negative-out"), &[], &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("constraints.deadline: -1 is negative or not finite"), "{}", stderr(&o));
}
