//! The planner portfolio with the real engines: every engine's plan replays against the mission (C1-C5),
//! and the default (SymK on the classical encoding) finds the least travel that ENHSP-opt proves on
//! the numeric one, on generated missions and on one with decimal distances and agents apart.

use orchestrate::assert_near;
use orchestrate::generate::{Generation, generate};
use orchestrate::planner::{Engine, Planner, Solution};
use orchestrate::spec::Mission;
use serde_json::Value;
use std::time::Duration;

fn generated(tasks: usize, agents: usize, seed: u64) -> Value {
    serde_json::to_value(generate(&Generation { tasks, agents, seed, width: 3, height: 3 }).unwrap()).unwrap()
}

/// Distances 1, 1.25 and 1.5 in turn (SymK's costs scaled by 100), agents on l1, l3, l5, ... .
fn uneven(mut spec: Value) -> Value {
    for (i, p) in spec["paths"].as_array_mut().unwrap().iter_mut().enumerate() {
        p["distance"] = serde_json::json!(1.0 + 0.25 * (i % 3) as f64);
    }
    for (k, a) in spec["agents"].as_array_mut().unwrap().iter_mut().enumerate() {
        a["initial_location"] = serde_json::json!(format!("l{}", 2 * k % 9 + 1));
    }
    spec
}

fn solve(planner: &mut Planner, mission: &Mission, engine: Engine) -> Solution {
    let dir = tempfile::tempdir().unwrap();
    let pddl = engine.cost_only_pddl(mission).unwrap();
    let solution = planner.solve(&pddl, dir.path(), engine, Duration::from_secs(300)).unwrap();
    solution.plan.replay(mission).unwrap_or_else(|e| panic!("{engine} on {}: {e}", mission.name));
    solution
}

#[test]
fn the_default_finds_the_least_travel_enhsp_opt_proves_and_every_plan_replays() {
    let missions = [
        ("g6x2", generated(6, 2, 1)),
        ("g7x3", generated(7, 3, 2)),
        ("g8x2", generated(8, 2, 3)),
        ("g9x2", generated(9, 2, 4)),
        ("g6x4-uneven", uneven(generated(6, 4, 5))),
        ("g8x3-uneven", uneven(generated(8, 3, 6))),
    ];
    // One worker for all solves, as a run or an adaptation keeps it.
    let mut planner = Planner::new();
    for (name, spec) in missions {
        let mission = Mission::parse(name, &spec.to_string()).unwrap();
        let default = Engine::Auto.resolve(&mission);
        assert_eq!(default, Engine::SymkOpt, "{name}");
        let symk = solve(&mut planner, &mission, default);
        let enhsp_opt = solve(&mut planner, &mission, Engine::EnhspOpt);
        let enhsp = solve(&mut planner, &mission, Engine::Enhsp);
        assert!(symk.proven_optimal && enhsp_opt.proven_optimal && !enhsp.proven_optimal, "{name}");
        let (least, theirs) = (symk.plan.travel(&mission), enhsp_opt.plan.travel(&mission));
        assert_near!(least, theirs, 1e-9, "{name}: symk-opt travels {least}, enhsp-opt {theirs}");
        assert!(enhsp.plan.travel(&mission) >= least - 1e-9, "{name}: the satisficing plan beats the optimum");
    }
}

mod common;

#[test]
fn an_anytime_budget_keeps_a_quick_plan_and_then_the_proven_optimal_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = common::orchestrate(&[
        "run",
        "--spec",
        common::spec("vineyard").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--checker",
        "native",
        "--planner-budget",
        "120",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let run: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["config"]["planner_budget_s"].as_f64(), Some(120.0));
    let planner = &run["stages"]["S2"]["planner"];
    let solves = planner["solves"].as_array().unwrap();
    // ENHSP's satisficing plan first, then SymK's, whose least travel is proven: 8 moves of distance 1.
    assert_eq!(
        (solves[0]["engine"].as_str(), solves.last().unwrap()["engine"].as_str()),
        (Some("enhsp"), Some("symk-opt"))
    );
    assert_eq!((planner["engine"].as_str(), planner["travel"].as_f64()), (Some("symk-opt"), Some(8.0)));
    assert_eq!((planner["proven_optimal"].as_bool(), planner["gap"].as_f64()), (Some(true), Some(0.0)));
    let plan = orchestrate::plan::Plan::load(&out.join("plan.json")).unwrap();
    assert_eq!(plan.travel(&common::mission("vineyard")), 8.0);
    // The files left are the kept plan's: the classical problem SymK solved.
    assert!(std::fs::read_to_string(out.join("problem.pddl")).unwrap().contains("(:metric minimize (total-cost))"));
}

/// Fast Downward's driver (under SymK) writes its task file into the working folder: two runs started
/// side by side from one folder must each plan their own mission.
#[test]
fn runs_side_by_side_in_one_folder_plan_their_own_missions() {
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<_> = ["m1", "m2", "m3"]
        .iter()
        .map(|name| {
            let child = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
                .args(["run", "--spec", common::spec(name).to_str().unwrap(), "--out", name])
                .args(["--checker", "native", "--planner-mode", "paper"])
                .current_dir(dir.path())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            (name, child)
        })
        .collect();
    for (name, child) in runs {
        let o = child.wait_with_output().unwrap();
        // M1's plan has no feasible solution (exit 5), with its files.
        assert!(matches!(o.status.code(), Some(0 | 5)), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let mission = common::mission(name);
        let plan = orchestrate::plan::Plan::load(&dir.path().join(name).join("plan.json")).unwrap();
        plan.replay(&mission).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
