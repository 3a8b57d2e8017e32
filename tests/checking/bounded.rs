//! Issue 8, classes 5 and 6, through the real binary: bounded work on large missions and huge bounds,
//! and reported fronts free of points that differ only by rounding.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::error::exit;
use orchestrate::mission::Mission;
use orchestrate::plan::Plan;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under a wall-clock limit and an address-space limit (`prlimit --as`: killed past the
/// first, refused memory past the second), so that a run-away run fails the test instead of hanging it.
fn orchestrate_bounded(args: &[&str], limit: Duration, memory: Option<u64>) -> Output {
    // ENHSP's JVM reserves address space by the machine's memory and fails under an address-space
    // limit, so only runs that do not plan take one.
    let mut command = match memory {
        Some(bytes) => {
            let mut c = Command::new("prlimit");
            c.arg(format!("--as={bytes}")).arg("--").arg(env!("CARGO_BIN_EXE_orchestrate"));
            c
        }
        None => Command::new(env!("CARGO_BIN_EXE_orchestrate")),
    };
    command.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = command.spawn().unwrap();
    // Drain both pipes while waiting, so that a talkative run cannot block on a full pipe.
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut p) = pipe {
                std::io::Read::read_to_end(&mut p, &mut bytes).unwrap();
            }
            bytes
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("{args:?} ran past {limit:?}: {}", String::from_utf8_lossy(&err.join().unwrap()));
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    Output { status, stdout: out.join().unwrap(), stderr: err.join().unwrap() }
}

const GIB: u64 = 1 << 30;

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The tolerance docs/reference.md states: P within 1e-12, E within 1e-9 relative (absolute below 1).
fn covers(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 >= b.0 - 1e-12 && a.1 <= b.1 + 1e-9 * a.1.abs().max(b.1.abs()).max(1.0)
}

/// pareto.json's (P, E) values.
fn values(pareto: &Value) -> Vec<(f64, f64)> {
    pareto["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["probability_of_success"].as_f64().unwrap(), s["expected_cost"].as_f64().unwrap()))
        .collect()
}

/// No reported solution equals or dominates another up to the tolerance.
fn assert_distinct(what: &str, points: &[(f64, f64)]) {
    for (i, &a) in points.iter().enumerate() {
        for (j, &b) in points.iter().enumerate() {
            assert!(i == j || !covers(a, b), "{what}: solution {i} {a:?} equals or dominates {j} {b:?}");
        }
    }
}

#[test]
#[ignore = "heavy: ENHSP plans a 30-task, 6-agent mission, then NSGA-II (~10 s)"]
fn a_30_task_mission_finishes_and_measures_its_front_against_an_epsilon_front() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("g30.json");
    let o =
        orchestrate(&["generate", "--tasks", "30", "--agents", "6", "--seed", "1", "--out", spec.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (run, _, _) = planned(dir.path(), &read_json(&spec), orchestrate::planner::Engine::Enhsp);
    let out = dir.path().join("out");
    let o = synthesize(&run, &out, &["--checker", "native", "--search", "nsga2"], 4 * GIB);
    assert!(o.status.success(), "{}", stderr(&o));
    let run = read_json(&out.join("run.json"));
    let status = run["quality"]["exact_front"].as_str().unwrap();
    assert!(status.starts_with("epsilon front (epsilon 0.001") && status.contains("(the exact front: "), "{status}");
    let quality = &run["quality"];
    assert!(quality["hypervolume"].as_f64().unwrap() > 0.0, "{run}");
    // The epsilon front's points are real, so the exact front's hypervolume is at least theirs: the
    // ratio against them bounds the true one from above, the moved points' from below.
    let (at_most, at_least) =
        (quality["hypervolume_ratio"].as_f64().unwrap(), quality["hypervolume_ratio_at_least"].as_f64().unwrap());
    assert!(0.0 < at_least && at_least <= at_most, "{quality}");
    assert_eq!(quality["epsilon"].as_f64(), Some(0.001));
    assert!(run["stages"]["S4"]["seconds"].as_f64().unwrap() < 30.0, "{run}");
}

/// An earlier run's folder (spec.json, plan.json) for a spec, planned here by `engine` without a
/// memory limit (the JVM reserves more address space than the limits below allow).
fn planned(dir: &Path, spec: &Value, engine: orchestrate::planner::Engine) -> (PathBuf, Mission, Plan) {
    let folder = dir.join("planned");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(folder.join("spec.json"), spec.to_string()).unwrap();
    let mission = Mission::parse("planned", &spec.to_string()).unwrap();
    let pddl = orchestrate::pddl::render_pddl(&mission).unwrap();
    let plan = orchestrate::workers::planner::solve(&pddl, engine, Duration::from_secs(120)).unwrap().plan;
    std::fs::write(folder.join("plan.json"), serde_json::to_string(&plan).unwrap()).unwrap();
    (folder, mission, plan)
}

/// m2 with r1 allowed 10^9 attempts at its t3 tasks (both in the plan), planned.
fn huge_run(dir: &Path) -> (PathBuf, Mission, Plan) {
    let mut v = read_json(&spec("m2"));
    for t in v["agents"][1]["tasks"].as_array_mut().unwrap() {
        if t["type"] == "t3" {
            t["number_of_retries"] = 1_000_000_000.into();
        }
    }
    planned(dir, &v, orchestrate::planner::Engine::EnhspOpt)
}

/// `orchestrate synthesize --run RUN --out OUT EXTRA...` within 120 s and `memory`.
fn synthesize(run: &Path, out: &Path, extra: &[&str], memory: u64) -> Output {
    let args = [&["synthesize", "--run", run.to_str().unwrap(), "--out", out.to_str().unwrap()][..], extra].concat();
    orchestrate_bounded(&args, Duration::from_secs(120), Some(memory))
}

#[test]
fn a_billion_retries_finish_natively_in_bounded_memory_and_storm_refuses_them() {
    let dir = tempfile::tempdir().unwrap();
    let (run, mission, plan) = huge_run(dir.path());
    let out = dir.path().join("exact");
    let o = synthesize(&run, &out, &["--checker", "native", "--search", "exact"], GIB);
    assert!(o.status.success(), "{}", stderr(&o));
    // Every reported point against the closed form P = prod(1-(1-p)^n) from the plan and the mission.
    let pareto = read_json(&out.join("pareto.json"));
    for s in pareto["solutions"].as_array().unwrap() {
        let bounds: BTreeMap<String, BTreeMap<String, u32>> =
            serde_json::from_value(s["max_attempts"].clone()).unwrap();
        let (p, e) = closed_form(&mission, &plan, &bounds);
        assert_near!(s["probability_of_success"].as_f64().unwrap(), p, 1e-9, "{s} vs P {p}");
        assert_near!(s["expected_cost"].as_f64().unwrap(), e, 1e-9, "{s} vs E {e}");
    }
    assert_distinct("huge, exact", &values(&pareto));
    assert!(values(&pareto).iter().any(|&(p, _)| p == 1.0), "a bound where success rounds to 1");

    let out = dir.path().join("nsga2");
    let o = synthesize(&run, &out, &["--checker", "native"], GIB);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(read_json(&out.join("run.json"))["quality"]["exact_front"].as_str().unwrap().starts_with("computed: "));

    // Storm would build a chain with a state per counter value: refused before it is asked.
    let o = synthesize(&run, &dir.path().join("storm"), &["--checker", "storm"], 4 * GIB);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(
        message.contains("--checker storm: agent r1's chain has ")
            && message.contains("above the limit of 10000000 states"),
        "{message}"
    );

    let o = synthesize(&run, &dir.path().join("exhaustive"), &["--checker", "native", "--search", "exhaustive"], GIB);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("attempt vectors exceed the limit of 1000000"), "{}", stderr(&o));
}

#[test]
#[ignore = "heavy: two whole vineyard runs, Storm's and the exact front (~4 s)"]
fn vineyard_fronts_hold_no_two_solutions_within_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let vineyard = spec("vineyard");
    for extra in [&[][..], &["--checker", "native", "--search", "exact"][..]] {
        let out = dir.path().join(format!("out{}", extra.len()));
        let args = [&["run", "--spec", vineyard.to_str().unwrap(), "--out", out.to_str().unwrap()][..], extra].concat();
        let o = orchestrate_bounded(&args, Duration::from_secs(300), None);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_distinct(&format!("vineyard {extra:?}"), &values(&read_json(&out.join("pareto.json"))));
    }
}
