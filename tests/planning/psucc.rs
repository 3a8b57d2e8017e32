//! p_succ-aware planning (`--planner-mode psucc`, the default), through the real binary and ENHSP: a
//! mission whose least-travel plan cannot reach p_succ gets another allocation that can, and a mission
//! no allocation can make reach p_succ stops before planning with the best reachable P.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::error::exit;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Robot r1 (PSuccess 0.8, one attempt) starts one step from l3, worker w1 (0.99, two attempts) five:
/// least travel gives r1 both tasks at l3, best P 0.8^2 = 0.64; w1 reaches 0.9999^2.
fn spec_file(dir: &Path, p_succ: f64) -> PathBuf {
    spec_with_robot(dir, 0.8, p_succ)
}

/// As [`spec_file`], with the robot's PSuccess `robot`.
fn spec_with_robot(dir: &Path, robot: f64, p_succ: f64) -> PathBuf {
    let spec = json!({
        "locations": [
            {"id": "l1", "coordinates": {"x": 0, "y": 0}},
            {"id": "l2", "coordinates": {"x": 1, "y": 0}},
            {"id": "l3", "coordinates": {"x": 2, "y": 0}}
        ],
        "paths": [
            {"start_location": "l1", "end_location": "l3", "distance": 5},
            {"start_location": "l2", "end_location": "l3", "distance": 1}
        ],
        "tasks": [{"id": "k", "instances": [{"id": "ta", "location": "l3"}, {"id": "tb", "location": "l3"}]}],
        "agents": [
            {"id": "r1", "type": "robot", "initial_location": "l2",
             "tasks": [{"type": "k", "probability_of_success": robot, "cost": 1, "number_of_retries": 1}]},
            {"id": "w1", "type": "worker", "initial_location": "l1",
             "tasks": [{"type": "k", "probability_of_success": 0.99, "cost": 2, "number_of_retries": 2}]}
        ],
        "constraints": {"mission_probability_of_success": p_succ, "min_assignment_probability": 0.5}
    });
    let path = dir.join(format!("mission-{robot}-{p_succ}.json"));
    std::fs::write(&path, spec.to_string()).unwrap();
    path
}

fn run(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--checker", "native"];
    args.extend(extra);
    orchestrate(&args)
}

#[test]
#[ignore = "heavy: four runs through the binary, the paper's mode and three engines (~5 s)"]
fn the_default_plans_an_allocation_that_reaches_p_succ_where_least_travel_cannot() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_file(dir.path(), 0.9);
    let mission = orchestrate::files::read_mission(&spec).unwrap();

    let paper = run(&spec, &dir.path().join("paper"), &["--planner-mode", "paper"]);
    assert_eq!(paper.status.code(), Some(exit::NO_FEASIBLE), "{}", String::from_utf8_lossy(&paper.stderr));
    let paper_plan =
        orchestrate::files::read_json::<orchestrate::plan::Plan>(&dir.path().join("paper/plan.json")).unwrap();
    assert!(paper_plan.actions.iter().all(|a| a.agent == "r1"), "{paper_plan:?}");

    // SymK (classical: p_succ in units of risk), ENHSP-opt (numeric: the risk fluent) and the default,
    // CP-SAT (the routing relaxation with p_succ's fine budget).
    for engine in ["symk-opt", "enhsp-opt", "cpsat"] {
        let out = dir.path().join(format!("psucc-{engine}"));
        let o = run(&spec, &out, &["--planner", engine]);
        assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
        let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
        plan.replay(&mission).unwrap();
        // r1's factor 0.8 alone is below p_succ, so w1 does both tasks.
        assert!(plan.actions.iter().all(|a| a.agent == "w1"), "{plan:?}");

        let checked = closed_form_of(&out, &mission);
        assert_close(&checked);
        let pareto: Value = serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
        let feasible: Vec<&Checked> = checked
            .iter()
            .zip(pareto["solutions"].as_array().unwrap())
            .filter(|(_, s)| s["feasible"] == true)
            .map(|(c, _)| c)
            .collect();
        assert!(!feasible.is_empty());
        assert!(feasible.iter().all(|(_, (p, _))| *p >= 0.9), "{feasible:?}");
        // The best vector is w1's two attempts at each task.
        let best = feasible.iter().map(|(_, (p, _))| *p).fold(0.0, f64::max);
        assert_near!(best, (1.0 - 0.01f64 * 0.01).powi(2), 1e-12);

        let run_json: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(run_json["config"]["planner_mode"], "psucc");
        let planner = &run_json["stages"]["S2"]["planner"];
        // w1 travels 5 to l3: the least travel of any plan that reaches p_succ, proven.
        assert_eq!((planner["travel"].as_f64(), planner["proven_optimal"].as_bool()), (Some(5.0), Some(true)));
        assert_eq!(planner["gap"].as_f64(), Some(0.0));
        let solves = planner["solves"].as_array().unwrap();
        if engine == "cpsat" {
            // One solve, rounded down: r1's risk alone exceeds the budget, so it may do neither task.
            assert_eq!(solves.len(), 1, "{solves:?}");
            assert_eq!(
                solves[0]["constraint"],
                json!({"kind": "risk_units", "units": 1_000_000_000, "rounding": "down"})
            );
            let routing: Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("routing.json")).unwrap()).unwrap();
            assert_eq!(routing["risk_budget"], 1_000_000_000);
            continue;
        }
        // The cost-only solve first (r1 does both, best P 0.64), then p_succ in the PDDL.
        assert_eq!(solves.len(), 2, "{solves:?}");
        assert_eq!(solves[0]["constraint"], json!({"kind": "cost_only"}));
        assert_near!(solves[0]["best_probability_of_success"].as_f64().unwrap(), 0.64, 1e-12);
        let problem = std::fs::read_to_string(out.join("problem.pddl")).unwrap();
        if engine == "symk-opt" {
            assert_eq!(solves[1]["engine"], "symk-opt");
            // Rounded down, a relaxation whose least-travel plan reaches p_succ: proven optimal. r1's risk
            // -ln 0.8 alone exceeds the budget -ln 0.9, and w1's rounds down to no unit.
            assert_eq!(solves[1]["constraint"], json!({"kind": "risk_units", "units": 64, "rounding": "down"}));
            assert!(problem.contains("(may_do w1 ta)") && !problem.contains("(may_do r1 ta)"), "{problem}");
        } else {
            assert_eq!(solves[1]["constraint"]["kind"], "risk_budget");
            assert_eq!(solves[1]["constraint"]["bound"].as_f64().unwrap(), -(0.9f64.ln()));
            assert!(problem.contains("(<= (risk) 0.10536051565782628)"));
        }
    }
}

/// r1's PSuccess 0.9486 is just below sqrt(0.9): its risk -ln 0.9486 is 32.06 of the 64 units of
/// -ln 0.9, so rounded down r1 may do both tasks (64 units) though 0.9486^2 = 0.8998 < 0.9, and rounded
/// up it may not (66). SymK's conservative plan (w1 does both, travel 5) has a gap to the relaxed
/// optimum (1), which ENHSP-opt's exact budget closes: proven.
#[test]
#[ignore = "heavy: two runs, one of four solves with SymK and ENHSP-opt (~4 s)"]
fn a_gap_left_by_rounding_is_closed_by_the_exact_budget() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_with_robot(dir.path(), 0.9486, 0.9);
    let mission = orchestrate::files::read_mission(&spec).unwrap();
    // The default's fine units (10^9 of the budget) tell 0.8998 from 0.9: one solve, proven.
    let fine = dir.path().join("fine");
    let o = run(&spec, &fine, &[]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
    let run_json: Value = serde_json::from_str(&std::fs::read_to_string(fine.join("run.json")).unwrap()).unwrap();
    let planner = &run_json["stages"]["S2"]["planner"];
    assert_eq!((planner["engine"].as_str(), planner["proven_optimal"].as_bool()), (Some("cpsat"), Some(true)));
    assert_eq!(planner["solves"].as_array().unwrap().len(), 1);
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&fine.join("plan.json")).unwrap();
    assert!(plan.actions.iter().all(|a| a.agent == "w1"), "{plan:?}");

    let out = dir.path().join("out");
    let o = run(&spec, &out, &["--planner", "symk-opt"]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    plan.replay(&mission).unwrap();
    assert!(plan.actions.iter().all(|a| a.agent == "w1"), "{plan:?}");
    let run_json: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let planner = &run_json["stages"]["S2"]["planner"];
    let solves = planner["solves"].as_array().unwrap();
    let kinds: Vec<(&str, &str, Option<&str>)> = solves
        .iter()
        .map(|s| {
            (
                s["engine"].as_str().unwrap(),
                s["constraint"]["kind"].as_str().unwrap(),
                s["constraint"]["rounding"].as_str(),
            )
        })
        .collect();
    assert_eq!(
        kinds,
        [
            ("symk-opt", "cost_only", None),
            ("symk-opt", "risk_units", Some("down")),
            ("symk-opt", "risk_units", Some("up")),
            ("enhsp-opt", "risk_budget", None)
        ]
    );
    // Rounded down, r1 does both: travel 1, best P 0.9486^2 below p_succ.
    assert_eq!(solves[1]["travel"].as_f64(), Some(1.0));
    assert_near!(solves[1]["best_probability_of_success"].as_f64().unwrap(), 0.9486f64.powi(2), 1e-12);
    assert_eq!((planner["travel"].as_f64(), planner["lower_bound"].as_f64()), (Some(5.0), Some(5.0)));
    assert_eq!(planner["proven_optimal"].as_bool(), Some(true));
}

#[test]
fn a_p_succ_no_allocation_reaches_stops_before_planning_with_the_best_p() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_file(dir.path(), 0.9999);
    let out = dir.path().join("out");
    let o = run(&spec, &out, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(exit::NO_FEASIBLE), "{stderr}");
    assert!(!stderr.contains("[S1]") && !stderr.contains("[S2]"), "{stderr}");
    // Each task's best agent is w1: 1 - 0.01^2 (r1: 1 - 0.2).
    let factor = (1.0 - 0.01f64.powi(2)).max(0.8);
    let best = factor * factor;
    assert!(
        stderr.contains(&format!(
            "no allocation can reach P >= 0.9999: the best is P = {best:.9} (limited by \"ta\" 0.9999, \"tb\" 0.9999)"
        )),
        "{stderr}"
    );
    assert!(!out.exists());
}
