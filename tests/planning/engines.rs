//! The planner portfolio with the real engines: every engine's plan replays against the mission (C1-C5);
//! SymK on the classical encoding finds the least travel that ENHSP-opt proves on the numeric one, and
//! the default (CP-SAT on the routing relaxation, realised under occupancy) the one SymK proves, on
//! generated missions (agents together and apart, decimal distances, p_succ binding) and on missions
//! where occupancy costs travel or forbids every plan.

use crate::common;
use orchestrate::assert_near;
use orchestrate::error::exit;
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::planner::{Engine, KeptPlan, PlannerConfig, PlannerMode, Solution, plan_mission};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;
use serde_json::Value;
use std::time::Duration;

fn generated(tasks: usize, agents: usize, seed: u64) -> Value {
    serde_json::to_value(generate(&Generation { tasks, agents, seed, ..Generation::default() }).unwrap()).unwrap()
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

fn solve(planner: &mut PlannerWorker, mission: &Mission, engine: Engine) -> Solution {
    let pddl = engine.cost_only_pddl(mission).unwrap();
    let solution = planner.solve(&pddl, engine, Duration::from_secs(300)).unwrap();
    solution.plan.replay(mission).unwrap_or_else(|e| panic!("{engine} on {}: {e}", mission.name));
    solution
}

#[test]
#[ignore = "heavy: SymK, ENHSP-opt and ENHSP on 4 of 6 generated missions (~20 s)"]
fn symk_finds_the_least_travel_enhsp_opt_proves_and_every_plan_replays() {
    // The uneven two in every run, two of the four others by rotation.
    let rotation = common::rotation("symk") as usize;
    let missions = [
        ("g6x2", generated(6, 2, 1)),
        ("g7x3", generated(7, 3, 2)),
        ("g8x2", generated(8, 2, 3)),
        ("g9x2", generated(9, 2, 4)),
        ("g6x4-uneven", uneven(generated(6, 4, 5))),
        ("g8x3-uneven", uneven(generated(8, 3, 6))),
    ];
    // One worker for all solves, as a run or an adaptation keeps it.
    let mut planner = PlannerWorker::new();
    let taken = missions.into_iter().enumerate().filter(|(i, _)| *i >= 4 || (i + rotation).is_multiple_of(2));
    for (_, (name, spec)) in taken {
        let mission = Mission::parse(name, &spec.to_string()).unwrap();
        let symk = solve(&mut planner, &mission, Engine::SymkOpt);
        let enhsp_opt = solve(&mut planner, &mission, Engine::EnhspOpt);
        let enhsp = solve(&mut planner, &mission, Engine::Enhsp);
        assert!(symk.proven_optimal && enhsp_opt.proven_optimal && !enhsp.proven_optimal, "{name}");
        let (least, theirs) = (symk.plan.travel(&mission), enhsp_opt.plan.travel(&mission));
        assert_near!(least, theirs, 1e-9, "{name}: symk-opt travels {least}, enhsp-opt {theirs}");
        assert!(enhsp.plan.travel(&mission) >= least - 1e-9, "{name}: the satisficing plan beats the optimum");
    }
}

/// S1-S2 of `run` on a mission with the engine and mode given.
fn planned(
    mission: &Mission,
    engine: Engine,
    mode: PlannerMode,
    planner: &mut PlannerWorker,
) -> orchestrate::Result<KeptPlan> {
    let config = PlannerConfig { engine, mode, ..PlannerConfig::default() };
    plan_mission(
        mission,
        &config,
        planner,
        &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic()),
    )
    .0
}

/// The fleet kind of mission (agents apart, distances 1-3, each agent its own capabilities), with p_succ
/// just below the best any allocation reaches: only the allocations that give nearly every task its best
/// agent meet it.
fn binding(tasks: usize, agents: usize, seed: u64) -> Mission {
    let g = Generation { tasks, agents, seed, apart: true, max_distance: 3, varied: true, ..Generation::default() };
    let spec = generate(&g).unwrap();
    let best = orchestrate::mission::psucc::best_reachable(&Mission::from_spec("b", &spec).unwrap()).probability;
    let mut spec = serde_json::to_value(spec).unwrap();
    spec["constraints"]["mission_probability_of_success"] = serde_json::json!(best * 0.999);
    Mission::parse(&format!("binding{tasks}x{agents}"), &spec.to_string()).unwrap()
}

#[test]
#[ignore = "heavy: CP-SAT and SymK on 9 missions, two at a time (~40 s)"]
fn cpsat_proves_the_least_travel_symk_opt_proves_on_generated_missions_and_where_occupancy_binds() {
    // A quarter of the 20 generated (ten families of size, grid, agents together or apart, each in
    // two distance ranges) in every run, by rotation, so that four runs take all.
    let rotation = common::rotation("engines");
    let mut missions: Vec<Mission> = Vec::new();
    let mut n = 0;
    for (tasks, agents, grid, apart) in [
        (6, 2, (3, 3), false),
        (7, 3, (3, 3), false),
        (8, 2, (4, 3), false),
        (8, 3, (4, 4), false),
        (6, 4, (5, 5), false),
        (6, 2, (3, 3), true),
        (7, 3, (4, 3), true),
        (6, 3, (4, 4), true),
        (7, 2, (5, 5), true),
        (6, 3, (5, 5), true),
    ] {
        for max_distance in [1, 3] {
            n += 1;
            if !(n + rotation).is_multiple_of(4) {
                continue;
            }
            let g = Generation {
                tasks,
                agents,
                seed: n,
                width: grid.0,
                height: grid.1,
                apart,
                max_distance,
                ..Generation::default()
            };
            missions.push(Mission::from_spec(&format!("g{n}"), &generate(&g).unwrap()).unwrap());
        }
    }
    missions.push(Mission::parse("uneven", &uneven(generated(8, 3, 6)).to_string()).unwrap());
    missions.push(binding(8, 3, 3));
    for name in ["corridor-pocket", "worker-robot-p7"] {
        missions.push(
            orchestrate::files::read_mission(
                &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/{name}.json")),
            )
            .unwrap(),
        );
    }
    let bound_by_occupancy = common::side_by_side(&missions, |half| {
        let mut planner = PlannerWorker::new();
        half.iter().filter(|mission| cpsat_equals_symk_opt(mission, &mut planner)).count()
    });
    // The two fixtures at least: the pocket (2 -> 3) and the worker and robot on p7 (3 -> 4).
    let occupancy_bound: usize = bound_by_occupancy.iter().sum();
    assert!(occupancy_bound >= 2, "{occupancy_bound}");
    let binding = &missions[missions.len() - 3];
    let cost_only = planned(binding, Engine::SymkOpt, PlannerMode::Paper, &mut PlannerWorker::new()).unwrap();
    let p = orchestrate::mission::psucc::probability_of(binding, cost_only.plan.tasks());
    assert!(p < binding.requirements.mission_probability_of_success, "p_succ does not bind: {p}");
}

/// Both engines prove the same least travel and both plans replay and reach p_succ; true where
/// occupancy made the least travel larger than the relaxation's.
fn cpsat_equals_symk_opt(mission: &Mission, planner: &mut PlannerWorker) -> bool {
    let name = &mission.name;
    let ours = planned(mission, Engine::Cpsat, PlannerMode::Psucc, planner).unwrap_or_else(|e| panic!("{name}: {e}"));
    let symk = planned(mission, Engine::SymkOpt, PlannerMode::Psucc, planner).unwrap();
    for p in [&ours, &symk] {
        p.plan.replay(mission).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(p.proven_optimal(), "{name}: {:?}", p.record());
        let best = orchestrate::mission::psucc::probability_of(mission, p.plan.tasks());
        assert!(best >= mission.requirements.mission_probability_of_success, "{name}: P = {best}");
    }
    assert_near!(ours.travel, symk.travel, 1e-9, "{name}: cpsat travels {}, symk-opt {}", ours.travel, symk.travel);
    assert_near!(ours.travel, ours.plan.travel(mission), 1e-9, "{name}");
    // The relaxation's optimum below the true one: occupancy cost travel, and S2 found it.
    let relaxed = ours.solves[0].travel.unwrap();
    relaxed < ours.travel - 1e-9
}

#[test]
#[ignore = "heavy: two runs through the binary, one a SymK proof of unsolvability (~4 s)"]
fn the_corridors_come_out_with_travel_3_and_as_unsolvable() {
    let dir = tempfile::tempdir().unwrap();
    let fixture =
        |name: &str| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/{name}.json"));
    // `run` of a fixture into a folder of the temporary one.
    let plan_fixture = |name: &str, out: &std::path::Path| {
        let (spec, out) = (fixture(name), out.to_str().unwrap().to_string());
        common::orchestrate(&["run", "--spec", spec.to_str().unwrap(), "--out", &out, "--checker", "native"])
    };
    let out = dir.path().join("pocket");
    let o = plan_fixture("corridor-pocket", &out);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
    let run: Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let s2 = &run["stages"]["S2"]["planner"];
    assert_eq!((s2["travel"].as_f64(), s2["proven_optimal"].as_bool()), (Some(3.0), Some(true)), "{s2}");
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    plan.replay(&orchestrate::files::read_mission(&fixture("corridor-pocket")).unwrap()).unwrap();
    assert!(std::fs::read_to_string(out.join("planner.log")).unwrap().contains("== cpsat"));

    let closed = dir.path().join("closed");
    let o = plan_fixture("corridor-closed", &closed);
    assert_eq!(o.status.code(), Some(exit::UNSOLVABLE));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let last = stderr.lines().last().unwrap();
    // Every routing of the relaxation was tried and the search proved that no plan does it: no
    // other engine was needed.
    assert!(
        last.starts_with(
            "error: the planner found no plan: without the one-agent-per-location rule the least travel would be 2; \
             with it there is no plan, as no plan does the relaxation's only routing: \"c2\" is held by \"sprayer\" \
             on \"harvester\"'s only way to \"c3\", and no order of moves, detours and step-asides does these routes"
        ),
        "{stderr}"
    );
    // One line, the engine's log in planner.log of the folder the message names.
    assert_eq!(stderr.lines().filter(|l| l.starts_with("error")).count(), 1, "{stderr}");
    assert!(last.contains(&format!("{}", closed.join("planner.log").display())), "{last}");
    let log = std::fs::read_to_string(closed.join("planner.log")).unwrap();
    assert!(log.contains("== cpsat") && !log.contains("== symk-opt"), "{log}");
}

#[test]
#[ignore = "heavy: ENHSP, then SymK to a proven optimum on the vineyard (~5 s)"]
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
        "--planner",
        "symk-opt",
        "--planner-budget",
        "120",
    ]);
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", String::from_utf8_lossy(&o.stderr));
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
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    assert_eq!(plan.travel(&common::mission("vineyard")), 8.0);
    // The files left are the kept plan's: the classical problem SymK solved.
    assert!(std::fs::read_to_string(out.join("problem.pddl")).unwrap().contains("(:metric minimize (total-cost))"));
}

/// Fast Downward's driver (under SymK) writes its task file into the working folder: two runs started
/// side by side from one folder must each plan their own mission.
#[test]
#[ignore = "heavy: three SymK runs side by side (~4 s)"]
fn runs_side_by_side_in_one_folder_plan_their_own_missions() {
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<_> = ["m1", "m2", "m3"]
        .iter()
        .map(|name| {
            let child = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
                .args(["run", "--spec", common::spec(name).to_str().unwrap(), "--out", name])
                .args(["--checker", "native", "--planner-mode", "paper", "--planner", "symk-opt"])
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
        assert!(
            matches!(o.status.code(), Some(exit::SUCCESS | exit::NO_FEASIBLE)),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mission = common::mission(name);
        let plan =
            orchestrate::files::read_json::<orchestrate::plan::Plan>(&dir.path().join(name).join("plan.json")).unwrap();
        plan.replay(&mission).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
