//! Generated missions with ids over a wide alphabet (cases, digits, `_ - .`, spaces, non-ASCII letters,
//! keywords of PDDL and PRISM) and numbers over many magnitudes, run through the real binary with the
//! real ENHSP and Storm: S0 refuses with exit 2 exactly the specs it must (control characters, empty
//! ids), and every other run succeeds, names the ids as the spec does, and reports values equal to the
//! closed form. Never exit 1, 3, 6 or 101.
//!
//! scripts/test.sh (CI) runs a few cases; the test is heavy, so a plain `cargo test` leaves it out. Run it
//! long with `ORCHESTRATE_FUZZ_CASES=500 cargo test --release --test command_line fuzz_ids -- --include-ignored`.

use crate::common::closed_form;
use orchestrate::error::exit;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::{Value, json};
use std::collections::{BTreeMap, BTreeSet};

/// Pieces of ids: what PDDL folds or refuses, what PRISM reserves, what our models compose.
const FRAGMENTS: &[&str] = &[
    "a",
    "Z",
    "r1",
    "Robot",
    "ß",
    "ä",
    "Ω",
    "日本",
    "-",
    "_",
    ".",
    " ",
    "0",
    "7",
    "module",
    "endmodule",
    "init",
    "const",
    "label",
    "define",
    "and",
    "move",
    "location",
    "agent",
    "task",
    "path",
    "x",
    "maxRetry",
    "_x_",
    "Final",
    "évo",
];
const DISTANCES: &[f64] = &[0.0, 5e-5, 1e-9, 0.1, 1.0, 3.7, 1e6, 123456789.125];
const PROBABILITIES: &[f64] = &[1e-5, 9e-5, 0.3, 0.5, 0.97, 0.999999, 1.0];
const COSTS: &[f64] = &[0.0, 1e-7, 0.5, 3.0, 1e5, 1e12];

#[derive(Debug, Clone)]
struct Case {
    locations: Vec<String>,
    agents: Vec<(String, usize)>,
    types: Vec<String>,
    /// (id, type, location)
    tasks: Vec<(String, usize, usize)>,
    /// per agent, per type: (probability, cost, retries)
    capabilities: Vec<Vec<(f64, f64, u32)>>,
    distances: Vec<f64>,
    /// A control character put into one id, which S0 must refuse.
    poison: Option<usize>,
    checker: &'static str,
}

fn id() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(FRAGMENTS), 1..4).prop_map(|parts| parts.concat())
}

/// Ids made distinct by a counter where the draw repeated itself (the spec must have unique ids).
fn distinct(ids: Vec<String>, taken: &mut BTreeSet<String>) -> Vec<String> {
    ids.into_iter()
        .map(|id| {
            let mut id = if id.trim().is_empty() { format!("{id}q") } else { id };
            while !taken.insert(id.trim().to_string()) {
                id.push('2');
            }
            id.trim().to_string()
        })
        .collect()
}

fn case() -> impl Strategy<Value = Case> {
    (3usize..=5, 1usize..=3, 2usize..=3)
        .prop_flat_map(|(locations, agents, tasks)| {
            let pick = |n: usize| prop::sample::select((0..n).collect::<Vec<_>>());
            (
                prop::collection::vec(id(), locations),
                prop::collection::vec((id(), pick(locations)), agents),
                prop::collection::vec(id(), 2),
                prop::collection::vec((id(), pick(2), pick(locations)), tasks),
                prop::collection::vec(
                    prop::collection::vec(
                        (prop::sample::select(PROBABILITIES), prop::sample::select(COSTS), 1u32..=4),
                        2,
                    ),
                    agents,
                ),
                prop::collection::vec(prop::sample::select(DISTANCES), locations * (locations - 1) / 2),
                prop::option::weighted(0.15, 0..locations),
                prop::sample::select(vec!["storm", "native"]),
            )
        })
        .prop_map(|(locations, agents, types, tasks, capabilities, distances, poison, checker)| {
            // Locations, tasks and agents each need unique ids; types too. Agents start apart, so
            // that occupancy (C3) never blocks a move on the complete graph.
            let mut taken = BTreeSet::new();
            let locations = distinct(locations, &mut taken);
            let mut taken = BTreeSet::new();
            let agent_ids = distinct(agents.iter().map(|a| a.0.clone()).collect(), &mut taken);
            let agents = agent_ids.into_iter().enumerate().map(|(i, a)| (a, i % locations.len())).collect();
            let types = distinct(types, &mut BTreeSet::new());
            let task_ids = distinct(tasks.iter().map(|t| t.0.clone()).collect(), &mut BTreeSet::new());
            let tasks = task_ids.into_iter().zip(&tasks).map(|(id, t)| (id, t.1, t.2)).collect();
            Case { locations, agents, types, tasks, capabilities, distances, poison, checker }
        })
}

fn spec_of(case: &Case) -> Value {
    let mut paths = Vec::new();
    let mut k = 0;
    for i in 0..case.locations.len() {
        for j in i + 1..case.locations.len() {
            paths.push(json!({"start_location": case.locations[i], "end_location": case.locations[j], "distance": case.distances[k]}));
            k += 1;
        }
    }
    let mut locations: Vec<Value> = case.locations.iter().map(|l| json!({"id": l})).collect();
    if let Some(i) = case.poison {
        locations[i] = json!({"id": format!("{}\u{7}", case.locations[i])});
    }
    json!({
        "locations": locations,
        "paths": paths,
        "tasks": case.types.iter().enumerate().map(|(k, t)| json!({
            "id": t,
            "instances": case.tasks.iter().filter(|x| x.1 == k)
                .map(|x| json!({"id": x.0, "location": case.locations[x.2]})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "agents": case.agents.iter().zip(&case.capabilities).map(|((a, at), caps)| json!({
            "id": a,
            "initial_location": case.locations[*at],
            "tasks": caps.iter().enumerate().map(|(k, (p, c, n))| json!({
                "type": case.types[k], "probability_of_success": p, "cost": c, "number_of_retries": n,
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        // Every PSuccess is above gamma, and every P above p_succ: each run must find a feasible plan.
        "constraints": {"mission_probability_of_success": 1e-15, "min_assignment_probability": 1e-6},
    })
}

fn check(case: &Case) -> std::result::Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("fuzz.json");
    std::fs::write(&spec, spec_of(case).to_string()).unwrap();
    let out = dir.path().join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
        .args(["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--checker", case.checker, "--population", "10", "--evaluations", "40"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    if case.poison.is_some() {
        prop_assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr);
        prop_assert!(stderr.contains("control character '\\u{7}'"), "{}", stderr);
        prop_assert!(!stderr.contains('\u{7}'), "echoed raw: {}", stderr);
        return Ok(());
    }
    prop_assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr);
    let mission = orchestrate::files::read_mission(&spec).unwrap();
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    plan.replay(&mission).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let pareto: Value = serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
    let agents: BTreeSet<&str> = case.agents.iter().map(|a| a.0.as_str()).collect();
    let tasks: BTreeSet<&str> = case.tasks.iter().map(|t| t.0.as_str()).collect();
    for s in pareto["solutions"].as_array().unwrap() {
        let bounds: BTreeMap<String, BTreeMap<String, u32>> =
            serde_json::from_value(s["max_attempts"].clone()).unwrap();
        for (agent, per_task) in &bounds {
            prop_assert!(agents.contains(agent.as_str()), "{} is no agent of the spec", agent);
            prop_assert!(per_task.keys().all(|t| tasks.contains(t.as_str())), "{:?}", per_task);
        }
        let (p, e) = closed_form(&mission, &plan, &bounds);
        let (gp, ge) = (s["probability_of_success"].as_f64().unwrap(), s["expected_cost"].as_f64().unwrap());
        prop_assert!((gp - p).abs() <= 1e-9 * p.max(1e-300), "P {} vs closed form {}", gp, p);
        prop_assert!((ge - e).abs() <= 1e-9 * e.abs().max(1.0), "E {} vs closed form {}", ge, e);
    }
    Ok(())
}

#[test]
#[ignore = "heavy: 8 generated missions through the binary with the real ENHSP and Storm (~10 s)"]
fn generated_ids_and_numbers_plan_and_verify_or_are_refused_at_s0() {
    let cases = std::env::var("ORCHESTRATE_FUZZ_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(8);
    let config = Config { cases, max_shrink_iters: 8, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha),
    );
    let result = runner.run(&case(), |c| check(&c));
    if let Err(e) = result {
        panic!("{e}");
    }
}
