//! `orchestrate export --format behaviortree`, executed by the real BehaviorTree.CPP v4 engine
//! (behaviortreepy, through tests/bt/execute.py): 20,000 executions of the vineyard's deployed plan
//! must give the verified P and E within their 99.9% intervals, with no task tried past its bound, no
//! agent acting after it gave up and no move into an occupied location; a tree that retries once too
//! often, or does not stop an agent that gave up, fails the same check.

use crate::common::*;
use orchestrate::error::exit;
use orchestrate::mission::Mission;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Bounds = BTreeMap<String, BTreeMap<String, u32>>;

/// What tests/bt/execute.py saw over its runs.
struct Executions {
    runs: f64,
    successes: f64,
    cost_sum: f64,
    cost_squares: f64,
    violations: Value,
    nodes: Vec<Value>,
}

fn execute(xml: &Path, mission: &Mission, bounds: &Bounds, runs: usize, seed: u64) -> Executions {
    let capability: BTreeMap<&str, BTreeMap<&str, [f64; 2]>> = bounds
        .iter()
        .map(|(agent, tasks)| {
            let caps = tasks
                .keys()
                .map(|t| {
                    let c = mission.capability(agent, t).unwrap();
                    (t.as_str(), [c.probability_of_success, c.cost])
                })
                .collect();
            (agent.as_str(), caps)
        })
        .collect();
    let request = json!({
        "xml": xml, "runs": runs, "seed": seed,
        "start": mission.agents.iter().map(|a| (a.id.clone(), a.location.clone())).collect::<BTreeMap<_, _>>(),
        "distance": mission.paths.iter().map(|p| json!([p.from, p.to, p.distance])).collect::<Vec<_>>(),
        "capability": capability,
        "bounds": bounds,
        "capacity": mission.locations.iter().zip(&mission.capacities).collect::<BTreeMap<_, _>>(),
    });
    let mut child = std::process::Command::new(python())
        .arg(root().join("tests/bt/execute.py"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    serde_json::to_writer(child.stdin.take().unwrap(), &request).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let reply: Value = serde_json::from_slice(&out.stdout).unwrap();
    Executions {
        runs: reply["runs"].as_f64().unwrap(),
        successes: reply["successes"].as_f64().unwrap(),
        cost_sum: reply["cost_sum"].as_f64().unwrap(),
        cost_squares: reply["cost_squares"].as_f64().unwrap(),
        violations: reply["violations"].clone(),
        nodes: reply["nodes"].as_array().unwrap().clone(),
    }
}

/// The tree's executions against the verified P and E: every rule kept, and both values inside the
/// 99.9% intervals (Wilson's for the rate, the normal one for the mean cost), as `simulate` checks.
fn verify(runs: &Executions, p: f64, e: f64) -> Result<(), String> {
    for rule in ["over_attempts", "after_give_up", "entered_occupied"] {
        if runs.violations[rule] != 0 {
            return Err(format!("{rule}: {} times", runs.violations[rule]));
        }
    }
    use orchestrate::simulate::{mean_interval, normal_quantile, rate_interval};
    let (z, n) = (normal_quantile(0.9995), runs.runs);
    let [low, high] = rate_interval(runs.successes, n, z);
    if !(low..=high).contains(&p) {
        return Err(format!("P = {p} outside [{low}, {high}] (rate {})", runs.successes / n));
    }
    let mean = runs.cost_sum / n;
    let [low, high] = mean_interval(mean, (runs.cost_squares - n * mean * mean) / (n - 1.0), n, z);
    if !(low..=high).contains(&e) {
        return Err(format!("E = {e} outside [{low}, {high}]"));
    }
    Ok(())
}

fn export(run: &Path, extra: &[&str]) -> (PathBuf, String) {
    let out = run.join(format!("tree{}.xml", extra.join("")));
    let mut args = vec!["export", "--run", run.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    let o = orchestrate(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let xml = std::fs::read_to_string(&out).unwrap();
    (out, xml)
}

#[test]
#[ignore = "heavy: a full run and six trees executed by BehaviorTree.CPP (~4 s)"]
fn the_vineyards_tree_executes_with_the_verified_p_and_e_and_broken_trees_are_caught() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let mission = mission("vineyard");
    let report = orchestrate::files::read_report(&run.join("pareto.json")).unwrap();
    let deployed = &report.solutions[report.deployed.unwrap()];
    let (path, xml) = export(&run, &[]);
    assert!(xml.contains("<root BTCPP_format=\"4\" main_tree_to_execute=\"mission\">"));
    assert!(xml.contains("<ParallelAll max_failures=\"1\">") && xml.contains("<TreeNodesModel>"));
    // Each move and attempt with its planned time: one unit each in the paper's vineyard.
    let plan: orchestrate::plan::Plan =
        serde_json::from_str(&std::fs::read_to_string(run.join("plan.json")).unwrap()).unwrap();
    assert_eq!(xml.matches(" duration=\"1\"/>").count(), plan.actions.len());
    // One RetryUntilSuccessful per task, with the deployed bound.
    for (agent, tasks) in &deployed.max_attempts {
        for (task, n) in tasks {
            let node = format!(
                "<RetryUntilSuccessful num_attempts=\"{n}\">\n          <DoTask agent=\"{agent}\" task=\"{task}\""
            );
            assert!(xml.contains(&node), "{node}");
        }
    }
    let runs = execute(&path, &mission, &deployed.max_attempts, 20_000, 1);
    verify(&runs, deployed.probability_of_success, deployed.expected_cost).unwrap();

    // Once too often: the task most likely to use up its attempts gets one more.
    let (agent, task, n) = deployed
        .max_attempts
        .iter()
        .flat_map(|(a, tasks)| tasks.iter().map(move |(t, n)| (a, t, *n)))
        .max_by(|x, y| {
            let fails = |(a, t, n): &(&String, &String, u32)| {
                (1.0 - mission.capability(a, t).unwrap().probability_of_success).powi(*n as i32)
            };
            fails(x).total_cmp(&fails(y))
        })
        .unwrap();
    let node =
        format!("<RetryUntilSuccessful num_attempts=\"{n}\">\n          <DoTask agent=\"{agent}\" task=\"{task}\"");
    let again = node.replace(&format!("\"{n}\""), &format!("\"{}\"", n + 1));
    let broken = dir.path().join("once-too-often.xml");
    std::fs::write(&broken, xml.replace(&node, &again)).unwrap();
    let runs = execute(&broken, &mission, &deployed.max_attempts, 20_000, 1);
    let e = verify(&runs, deployed.probability_of_success, deployed.expected_cost).unwrap_err();
    assert!(e.starts_with("over_attempts"), "{e}");

    // An agent that gives up and goes on.
    let broken = dir.path().join("never-stops.xml");
    let xml = regex::Regex::new(r"(<GiveUp [^>]*/>)").unwrap().replace_all(&xml, "<ForceSuccess>$1</ForceSuccess>");
    std::fs::write(&broken, xml.as_ref()).unwrap();
    let runs = execute(&broken, &mission, &deployed.max_attempts, 20_000, 1);
    let e = verify(&runs, deployed.probability_of_success, deployed.expected_cost).unwrap_err();
    assert!(e.starts_with("after_give_up"), "{e}");
}

#[test]
fn export_writes_the_deployed_plan_a_chosen_solution_and_after_an_adaptation_the_plan_deployed_last() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let report = orchestrate::files::read_report(&run.join("pareto.json")).unwrap();
    let (_, deployed) = export(&run, &[]);
    assert!(deployed.contains(&format!("solution {} of pareto.json", report.deployed.unwrap())));
    let (_, first) = export(&run, &["--solution", "0"]);
    assert!(first.contains("solution 0 of pareto.json"));
    for (agent, tasks) in &report.solutions[0].max_attempts {
        for (task, n) in tasks {
            assert!(
                first.contains(&format!("num_attempts=\"{n}\">\n          <DoTask agent=\"{agent}\" task=\"{task}\""))
            );
        }
    }
    let o = orchestrate(&["export", "--run", run.to_str().unwrap(), "--solution", "999", "--out", "-"]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(String::from_utf8_lossy(&o.stderr).contains("solution: 999 is not the index of one of the"));

    // The RQ2 events end in an A3 at time 10: its plan and bounds are the ones exported.
    let events = root().join("specs/vineyard-rq2-events.json");
    let o = orchestrate(&["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log: Value = serde_json::from_str(&std::fs::read_to_string(run.join("adaptation.json")).unwrap()).unwrap();
    let last = log["decisions"].as_array().unwrap().last().unwrap();
    assert_eq!((last["time"].as_u64(), last["decision"].as_str()), (Some(10), Some("A3")));
    assert_eq!(last["deployed"]["plan"], "a3-t10/plan.json");
    let (_, adapted) = export(&run, &[]);
    assert!(adapted.contains("the decision at time 10 of adaptation.json (a3-t10/plan.json)"), "{adapted}");
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&run.join("a3-t10/plan.json")).unwrap();
    // The A3 plan replays against its derived mission (agents where they stood at time 10): a plan that
    // does not (an agent moved off its path) is refused, naming the file, and nothing is written.
    let text = std::fs::read_to_string(run.join("a3-t10/plan.json")).unwrap();
    let mut tampered: Value = serde_json::from_str(&text).unwrap();
    let first_move = tampered["actions"].as_array().unwrap().iter().position(|a| a["kind"] == "move").unwrap();
    tampered["actions"][first_move]["to"] = json!("nowhere");
    std::fs::write(run.join("a3-t10/plan.json"), tampered.to_string()).unwrap();
    let o = orchestrate(&["export", "--run", run.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(exit::INVALID));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("a3-t10/plan.json: does not replay against") && stderr.contains("a3-t10/spec.json"),
        "{stderr}"
    );
    std::fs::write(run.join("a3-t10/plan.json"), &text).unwrap();
    let tasks = plan.tasks().count();
    assert_eq!(adapted.matches("<DoTask ").count(), tasks);
    let bounds: Bounds = serde_json::from_value(last["deployed"]["max_attempts"].clone()).unwrap();
    for (agent, tasks) in &bounds {
        for (task, n) in tasks {
            assert!(
                adapted
                    .contains(&format!("num_attempts=\"{n}\">\n          <DoTask agent=\"{agent}\" task=\"{task}\""))
            );
        }
    }
}

#[test]
fn any_id_is_escaped_and_read_back_by_the_engine_and_occupancy_is_waited_for() {
    let dir = tempfile::tempdir().unwrap();
    // The worker and the robot both work at p7: whoever comes second waits for the first to leave.
    let spec = std::fs::read_to_string(root().join("tests/fixtures/worker-robot-p7.json")).unwrap();
    let mut spec: Value = serde_json::from_str(&spec).unwrap();
    let odd = "Robot <1> & \"ß\"";
    let renamed = spec["agents"][1]["id"].as_str().unwrap().to_string();
    spec["agents"][1]["id"] = json!(odd);
    let text = serde_json::to_string(&spec).unwrap();
    let path = dir.path().join("odd.json");
    std::fs::write(&path, &text).unwrap();
    let run = dir.path().join("odd");
    let o =
        orchestrate(&["run", "--spec", path.to_str().unwrap(), "--out", run.to_str().unwrap(), "--checker", "native"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (xml_path, xml) = export(&run, &[]);
    assert!(xml.contains("agent=\"Robot &lt;1&gt; &amp; &quot;ß&quot;\""), "{xml}");
    assert!(!xml.contains(&renamed));
    let mission = Mission::parse("odd", &text).unwrap();
    let report = orchestrate::files::read_report(&run.join("pareto.json")).unwrap();
    let deployed = &report.solutions[report.deployed.unwrap()];
    let runs = execute(&xml_path, &mission, &deployed.max_attempts, 2_000, 3);
    assert!(runs.nodes.iter().any(|n| n["agent"] == odd), "the engine read the id back");
    assert_eq!(runs.violations, json!({"over_attempts": 0, "after_give_up": 0, "entered_occupied": 0}));
    // The plan makes one agent wait for the other to leave p7; without the waits, one of the two
    // orders of the agents' branches enters an occupied location.
    assert!(xml.contains("<WaitUntilLeft "), "{xml}");
    let waitless = regex::Regex::new(r"\s*<WaitUntilLeft [^>]*/>").unwrap().replace_all(&xml, "").to_string();
    let subtrees: Vec<&str> = waitless.lines().filter(|l| l.contains("<SubTree ")).collect();
    let reversed =
        waitless.replacen(subtrees[0], "@", 1).replacen(subtrees[1], subtrees[0], 1).replacen('@', subtrees[1], 1);
    let mut entered = 0;
    for (i, xml) in [waitless, reversed].iter().enumerate() {
        let path = dir.path().join(format!("waitless{i}.xml"));
        std::fs::write(&path, xml).unwrap();
        entered +=
            execute(&path, &mission, &deployed.max_attempts, 200, 3).violations["entered_occupied"].as_u64().unwrap();
    }
    assert!(entered > 0);
}

#[test]
fn a_location_that_holds_two_is_entered_once_one_of_its_agents_has_left() {
    // a and b start on l1, which holds two; c (on l4) enters l1 after a and b move out of it in the
    // plan's order, and needs only one of them gone: a WaitUntilRoom, executed by the engine with no
    // move into a full location, at the verified P and E.
    let dir = tempfile::tempdir().unwrap();
    let robot = |id: &str, at: &str, task: &str| {
        json!({"id": id, "type": "robot", "initial_location": at,
               "tasks": [{"type": task, "probability_of_success": 0.8, "cost": 2, "number_of_retries": 2}]})
    };
    let spec = json!({
        "locations": [{"id": "l1", "capacity": 2}, {"id": "l2", "capacity": 2}, {"id": "l4"}],
        "paths": [{"start_location": "l1", "end_location": "l2", "distance": 1},
                  {"start_location": "l4", "end_location": "l1", "distance": 1}],
        "tasks": [{"id": "weld", "instances": [{"id": "t1", "location": "l1"}]},
                  {"id": "paint", "instances": [{"id": "t2", "location": "l2"}]}],
        "agents": [robot("a", "l1", "weld"), robot("b", "l1", "paint"), robot("c", "l4", "weld")],
        "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}
    });
    let plan = json!({"planner": "test", "actions": [
        {"index": 0, "agent": "a", "kind": "do", "task": "t1", "location": "l1"},
        {"index": 1, "agent": "a", "kind": "move", "from": "l1", "to": "l2"},
        {"index": 2, "agent": "b", "kind": "move", "from": "l1", "to": "l2"},
        {"index": 3, "agent": "c", "kind": "move", "from": "l4", "to": "l1"},
        {"index": 4, "agent": "b", "kind": "do", "task": "t2", "location": "l2"}]});
    let input = input_folder(&dir.path().join("input"), &spec.to_string(), &plan.to_string());
    let run = dir.path().join("run");
    let o = synthesize_native(&input, &run);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (path, xml) = export(&run, &[]);
    assert!(
        xml.contains("<WaitUntilRoom agent=\"c\" location=\"l1\" actions=\"1;2\" needed=\"1\"/>")
            && xml.contains("<Action ID=\"WaitUntilRoom\">"),
        "{xml}"
    );
    let mission = Mission::parse("room", &spec.to_string()).unwrap();
    let report = orchestrate::files::read_report(&run.join("pareto.json")).unwrap();
    let deployed = &report.solutions[report.deployed.unwrap()];
    let runs = execute(&path, &mission, &deployed.max_attempts, 20_000, 5);
    verify(&runs, deployed.probability_of_success, deployed.expected_cost).unwrap();
}
