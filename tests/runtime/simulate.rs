//! Monte Carlo against the verified values: the vineyard (Example 3, synthesised once with the native
//! checker) and a one-task mission whose values, with and without adaptation, are known in closed form.

use crate::common::*;
use orchestrate::adapt::{AdaptConfig, Adaptation};
use orchestrate::assert_near;
use orchestrate::checker::CheckerKind;
use orchestrate::mission::Mission;
use orchestrate::pipeline;
use orchestrate::plan::{Action, Plan, Step};
use orchestrate::record::ReportedSolution;
use orchestrate::search::SearchConfig;
use orchestrate::session::Session;
use orchestrate::simulate::{SimulationConfig, normal_cdf, normal_quantile, simulate};
use std::collections::BTreeMap;

fn inside(value: f64, interval: [f64; 2]) -> bool {
    interval[0] <= value && value <= interval[1]
}

#[test]
#[ignore = "heavy: 20000 simulated executions with adaptation (~1 s in release, ~6 s in debug)"]
fn vineyard_verified_values_lie_in_the_999_intervals_of_20000_runs() {
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let input = run_folder(dir.path(), "vineyard", &example3());
    let run = dir.path().join("run");
    let config = SearchConfig { checker: CheckerKind::Native, ..SearchConfig::default() };
    pipeline::synthesize(&input, &run, &config, &mut session).unwrap();
    let knowledge = orchestrate::monitor::knowledge(&run, AdaptConfig::default()).unwrap();
    let report = simulate(
        &knowledge,
        &SimulationConfig { runs: 20_000, seed: 7, adaptive: true, ..SimulationConfig::default() },
        &mut session,
    )
    .unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&report).unwrap());
    let (p, e) = closed_form(knowledge.mission(), knowledge.plan(), &knowledge.deployed().max_attempts);
    assert_near!(report.verified_probability, p, 1e-12);
    assert_near!(report.verified_cost, e, 1e-9);
    assert!(inside(report.verified_probability, report.success_interval), "{report:?}");
    assert!(inside(report.verified_cost, report.cost_interval), "{report:?}");
    // The deployed plan gives each t3 task one attempt; A1 moves to plans with more after a failure.
    // Example 3's schedule ends at 12 when every first attempt succeeds; a successful run lies between
    // that and the deployed bounds' worst case.
    let d = report.duration.clone().unwrap();
    assert_eq!(d.nominal, 12.0, "{d:?}");
    assert!(d.nominal <= d.median && d.median <= d.p99 && d.p99 <= d.max && d.max <= d.worst_case, "{d:?}");
    let adaptive = report.adaptive.clone().unwrap();
    assert!(adaptive.adaptations > 0);
    assert!(adaptive.success_interval[0] > report.success_interval[1], "{adaptive:?}");
}

/// One agent: a move of 2, then x with PSuccess 0.5 and cost 1; p_succ 0.5. The set bounds x by 1
/// (deployed; P .5, E 2 + 1.5) or 3 (P .875, E 2 + 1.875).
fn one_task() -> Adaptation {
    one_task_bounded(&[1, 3])
}

/// The one-task mission with a set of these bounds of x, the first deployed.
fn one_task_bounded(bounds: &[u32]) -> Adaptation {
    one_task_timed(bounds, "")
}

/// The one-task mission with `timing` (JSON members) added to the agent's capability for t.
fn one_task_timed(bounds: &[u32], timing: &str) -> Adaptation {
    let spec = r#"{"locations": [{"id": "l0"}, {"id": "l1"}],
        "paths": [{"start_location": "l0", "end_location": "l1", "distance": 2}],
        "tasks": [{"id": "t", "instances": [{"id": "x", "location": "l1"}]}],
        "agents": [{"id": "a", "initial_location": "l0", "tasks": [{"type": "t", "probability_of_success": 0.5, "cost": 1, "number_of_retries": 3TIMING}]SPEED}],
        "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}}"#;
    let (duration, speed) = timing.split_once('|').unwrap_or(("", ""));
    let mission = Mission::parse("one", &spec.replace("TIMING", duration).replace("SPEED", speed)).unwrap();
    let plan = Plan {
        planner: "hand".into(),
        actions: vec![
            Action { index: 0, agent: "a".into(), step: Step::Move { from: "l0".into(), to: "l1".into() } },
            Action { index: 1, agent: "a".into(), step: Step::Do { task: "x".into(), location: "l1".into() } },
        ],
    };
    let bound = |n: u32| ReportedSolution {
        probability_of_success: 0.0,
        expected_cost: 0.0,
        feasible: true,
        merged: None,
        makespan: None,
        max_attempts: BTreeMap::from([("a".to_string(), BTreeMap::from([("x".to_string(), n)]))]),
    };
    Adaptation::new(mission, plan, bounds.iter().map(|&n| bound(n)).collect(), 0, AdaptConfig::default()).unwrap()
}

#[test]
fn the_durations_of_successful_runs_have_the_closed_forms_mean_and_quantiles() {
    // Bound 3 deployed: a successful run moves and makes K attempts, K = k with probability
    // 0.5^k / 0.875 for k = 1, 2, 3. Untimed, the move and each attempt take one unit; timed, the move
    // takes its distance 2 over the speed 0.8 (2.5) and each attempt 1.5.
    for (timing, step, attempt) in [("", 1.0, 1.0), (r#", "duration": 1.5|, "speed": 0.8"#, 2.5, 1.5)] {
        let knowledge = one_task_timed(&[3], timing);
        let runs = 40_000;
        let config = SimulationConfig { runs, seed: 5, ..SimulationConfig::default() };
        let d = simulate(&knowledge, &config, &mut Session::default()).unwrap().duration.unwrap();
        let weights = [0.5, 0.25, 0.125].map(|w| w / 0.875);
        let time = |k: u32| step + attempt * f64::from(k);
        let mean: f64 = weights.iter().zip(1..).map(|(w, k)| w * time(k)).sum();
        let second: f64 = weights.iter().zip(1..).map(|(w, k)| w * time(k).powi(2)).sum();
        // The mean of about 35,000 successful runs, within 4.5 of its standard errors.
        let error = ((second - mean * mean) / (0.875 * runs as f64)).sqrt();
        assert_near!(d.mean, mean, 4.5 * error, "{d:?}");
        // P(K = 1) = 0.571 (the median one attempt); P(K <= 2) = 0.857 < 0.9 (90% and 99%: three).
        assert_eq!((d.median, d.p90, d.p99, d.max), (time(1), time(3), time(3), time(3)), "{d:?}");
        assert_eq!((d.nominal, d.worst_case), (time(1), time(3)));
    }
}

#[test]
fn one_task_matches_the_closed_form_with_and_without_adaptation() {
    let mut session = Session::default();
    let knowledge = one_task();
    let runs = 20_000;
    let report = simulate(
        &knowledge,
        &SimulationConfig { runs, seed: 3, adaptive: true, ..SimulationConfig::default() },
        &mut session,
    )
    .unwrap();
    let (p, e) = closed_form(knowledge.mission(), knowledge.plan(), &knowledge.deployed().max_attempts);
    assert_eq!((p, e), (0.5, 3.5));
    assert_eq!((report.verified_probability, report.verified_cost), (p, e));
    assert!(inside(0.5, report.success_interval) && inside(3.5, report.cost_interval), "{report:?}");
    // The first failure spends the bound: A1 deploys 3 attempts, as if they had been deployed at once.
    let adaptive = report.adaptive.clone().unwrap();
    assert!(inside(0.875, adaptive.success_interval) && inside(3.875, adaptive.cost_interval), "{adaptive:?}");
    // The 99.95% point of the normal distribution (not normal_quantile, which is tested below).
    let z = 3.2905267314919255;
    let half = z * (runs as f64 * 0.25).sqrt();
    assert_near!(adaptive.adaptations as f64, runs as f64 / 2.0, half, "{adaptive:?}");
    // The report serialises with exactly its keys.
    let json = serde_json::to_value(&report).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let expected = [
        "schema_version",
        "runs",
        "success_rate",
        "success_interval",
        "mean_cost",
        "cost_interval",
        "verified_probability",
        "verified_cost",
        "adaptive",
        "duration",
    ];
    assert_eq!(keys, expected);
    assert_eq!(json["adaptive"].as_object().unwrap().len(), 5);
}

#[test]
fn a_simulation_is_reproducible_from_its_seed_and_checks_its_config() {
    let mut session = Session::default();
    let knowledge = one_task();
    let config = SimulationConfig { runs: 500, seed: 11, ..SimulationConfig::default() };
    let a = simulate(&knowledge, &config, &mut session).unwrap();
    assert_eq!(a, simulate(&knowledge, &config, &mut session).unwrap());
    assert!(serde_json::to_value(&a).unwrap().get("adaptive").is_none());
    assert_ne!(a, simulate(&knowledge, &SimulationConfig { seed: 12, ..config }, &mut session).unwrap());
    let e = simulate(&knowledge, &SimulationConfig { confidence: 1.0, ..config }, &mut session).unwrap_err();
    assert_eq!(e.to_string(), "confidence 1: is not in (0, 1)");
    let e = simulate(&knowledge, &SimulationConfig { runs: 1, ..config }, &mut session).unwrap_err();
    assert_eq!(e.to_string(), "runs 1: is less than 2");
}

#[test]
fn the_normal_quantile_matches_known_values() {
    // From Python's statistics.NormalDist().inv_cdf (Wichura's AS241).
    let known = [
        (0.5, 0.0),
        (0.975, 1.9599639845400536),
        (0.995, 2.5758293035489),
        (0.9995, 3.2905267314919255),
        (0.9, 1.2815515655446008),
        (0.3, -0.5244005127080407),
        (0.001, -3.090232306167813),
        (0.02, -2.0537489106318225),
        (0.02425, -1.9729610513118845),
        (0.999999, 4.753424308817089),
        (1e-10, -6.361340902404056),
    ];
    for (p, z) in known {
        let q = normal_quantile(p);
        assert_near!(q, z, 1e-9 * z.abs().max(1.0), "{p}: {q} vs {z}");
        assert_near!(normal_cdf(z), p, 1e-14 * p.max(1e-3), "cdf({z}) = {} vs {p}", normal_cdf(z));
    }
}

#[test]
fn timed_moves_and_attempts_give_the_hand_computed_schedule_and_duration() {
    // A corridor l0 -3- l1 -1.5- l2. b (speed 0.5) starts on l1, does y there (the type's duration
    // 2), moves to l2 (1.5 / 0.5 = 3) and does z (its own duration 1.25). a (speed 2) waits for b to
    // have left l1, moves there (3 / 2 = 1.5) and does x (0.7). Every attempt succeeds.
    let spec = r#"{"locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}],
        "paths": [{"start_location": "l0", "end_location": "l1", "distance": 3},
                  {"start_location": "l1", "end_location": "l2", "distance": 1.5}],
        "tasks": [{"id": "t", "duration": 2, "instances": [{"id": "x", "location": "l1"}, {"id": "y", "location": "l1"}]},
                  {"id": "u", "instances": [{"id": "z", "location": "l2"}]}],
        "agents": [{"id": "a", "initial_location": "l0", "speed": 2, "tasks": [{"type": "t", "probability_of_success": 1, "cost": 1, "number_of_retries": 2, "duration": 0.7}]},
                   {"id": "b", "initial_location": "l1", "speed": 0.5, "tasks": [{"type": "t", "probability_of_success": 1, "cost": 1, "number_of_retries": 2},
                                                                                 {"type": "u", "probability_of_success": 1, "cost": 1, "number_of_retries": 2, "duration": 1.25}]}],
        "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}}"#;
    let mission = Mission::parse("corridor", spec).unwrap();
    let step = |agent: &str, step: Step| (agent.to_string(), step);
    let steps = [
        step("b", Step::Do { task: "y".into(), location: "l1".into() }),
        step("b", Step::Move { from: "l1".into(), to: "l2".into() }),
        step("a", Step::Move { from: "l0".into(), to: "l1".into() }),
        step("a", Step::Do { task: "x".into(), location: "l1".into() }),
        step("b", Step::Do { task: "z".into(), location: "l2".into() }),
    ];
    let actions = steps.into_iter().enumerate().map(|(index, (agent, step))| Action { index, agent, step }).collect();
    let plan = Plan { planner: "hand".into(), actions };
    plan.replay(&mission).unwrap();
    let schedule = orchestrate::plan::schedule::Schedule::nominal(&mission, &plan);
    let expected = [(0.0, 2.0), (2.0, 5.0), (5.0, 6.5), (6.5, 7.2), (5.0, 6.25)];
    for (a, (start, end)) in schedule.actions.iter().zip(expected) {
        assert_near!(a.start(), start, 1e-9);
        assert_near!(a.end(), end, 1e-9);
    }
    assert_near!(schedule.makespan, 7.2, 1e-9);
    // Bounds of 2. Every attempt succeeds, so every run lasts the nominal 7.2; in the worst case the
    // bounds allow, y ends at 4, b leaves l1 at 7, z ends at 9.5, a moves 7 to 8.5 and x ends at 9.9.
    let bounds = BTreeMap::from([
        ("a".to_string(), BTreeMap::from([("x".to_string(), 2)])),
        ("b".to_string(), BTreeMap::from([("y".to_string(), 2), ("z".to_string(), 2)])),
    ]);
    let solution = ReportedSolution {
        probability_of_success: 1.0,
        expected_cost: 0.0,
        feasible: true,
        merged: None,
        makespan: None,
        max_attempts: bounds,
    };
    let knowledge = Adaptation::new(mission, plan, vec![solution], 0, AdaptConfig::default()).unwrap();
    let config = SimulationConfig { runs: 100, seed: 1, ..SimulationConfig::default() };
    let d = simulate(&knowledge, &config, &mut Session::default()).unwrap().duration.unwrap();
    for value in [d.mean, d.median, d.max, d.nominal] {
        assert_near!(value, 7.2, 1e-9, "{d:?}");
    }
    assert_near!(d.worst_case, 9.9, 1e-9, "{d:?}");
}
