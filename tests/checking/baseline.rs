//! The full-MDP baseline (RQ1) with the real Storm, checked against policies evaluated by hand.
//!
//! In M1-M3 every task lies away from the shared start, and a failed agent stays at its task's location,
//! so no other agent can take the task over: the mission succeeds only if each task's first agent
//! succeeds. The optimal front is then spanned by "one agent after the other" policies, evaluated below
//! in closed form, and by stopping at once (P 0, cost 0); a policy may randomise, so the front is the
//! lower envelope of the mixtures of its vertices.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::baseline::{BaselineConfig, run_baseline};
use orchestrate::record::{BaselinePoint, BaselineResult, BaselineStatus};
use std::time::Duration;

/// Storm's multi-objective precision, which the baseline asks for.
const TOLERANCE: f64 = 1e-6;

fn config(max_states: u64) -> BaselineConfig {
    BaselineConfig { max_states, timeout: Duration::from_secs(300), bounded_cost: None, memory_limit: None }
}

fn solve(name: &str, config: &BaselineConfig) -> BaselineResult {
    let result = run_baseline(&mission(name), config, &Default::default()).unwrap();
    println!(
        "{name}: {:?}, {:?} states, {:?} transitions, {:.3} s, front {:?}",
        result.status,
        result.states,
        result.transitions,
        result.seconds,
        result.points.iter().map(|x| (x.probability_of_success, x.expected_cost)).collect::<Vec<_>>()
    );
    result
}

/// One task of a sequential policy: the distance moved to reach it, then PSuccess, CostT and the bound.
#[derive(Clone, Copy)]
struct Leg {
    distance: f64,
    p: f64,
    cost: f64,
    bound: u32,
}

/// P and E of doing the legs in order, everyone stopping at the first give-up: a task with bound n
/// succeeds w.p. 1-q^n and costs c(1 + q + ... + q^(n-1)) + c q^n, the last term the give-up step.
fn sequential(legs: &[Leg]) -> (f64, f64) {
    let (mut reach, mut cost) = (1.0, 0.0);
    for l in legs {
        let q: f64 = 1.0 - l.p;
        let attempts: f64 = (0..l.bound).map(|k| q.powi(k as i32)).sum();
        cost += reach * (l.distance + l.cost * (attempts + q.powi(l.bound as i32)));
        reach *= 1.0 - q.powi(l.bound as i32);
    }
    (reach, cost)
}

/// Every sequential policy whose legs follow `routes` (distance, agent index) with all bounds.
fn policies(agents: &[(f64, f64, u32)], routes: &[Vec<(f64, usize)>]) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0)];
    for route in routes {
        let mut bounds = vec![1u32; route.len()];
        loop {
            let legs: Vec<Leg> = route
                .iter()
                .zip(&bounds)
                .map(|(&(distance, a), &bound)| Leg { distance, p: agents[a].0, cost: agents[a].1, bound })
                .collect();
            out.push(sequential(&legs));
            // The next bound vector, like an odometer.
            let Some(i) = (0..route.len()).find(|&i| bounds[i] < agents[route[i].1].2) else { break };
            bounds[i] += 1;
            bounds[..i].iter_mut().for_each(|b| *b = 1);
        }
    }
    out
}

/// The least cost at probability p over the mixtures of the front's vertices (None above Pmax).
fn front_cost(points: &[BaselinePoint], p: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for a in points {
        for b in points {
            let (pa, pb) = (a.probability_of_success, b.probability_of_success);
            if pa <= p && p <= pb {
                let t = if pb > pa { (p - pa) / (pb - pa) } else { 1.0 };
                let c = a.expected_cost + t * (b.expected_cost - a.expected_cost);
                best = Some(best.map_or(c, |x: f64| x.min(c)));
            }
        }
    }
    best
}

/// Checks the front against the hand-evaluated policies: it weakly dominates each, its vertices are
/// among them (nothing better exists in these missions), and its Pmax is theirs.
fn assert_front(result: &BaselineResult, policies: &[(f64, f64)]) {
    assert_eq!(result.status, BaselineStatus::Solved);
    let front = &result.points;
    let top = front.last().unwrap().probability_of_success;
    for &(p, e) in policies {
        assert!(p <= top + TOLERANCE, "policy ({p}, {e}) beats the front's Pmax {top}");
        let p = p.min(top);
        let c = front_cost(front, p).unwrap_or_else(|| panic!("no front point reaches P {p}: {front:?}"));
        assert!(c <= e + TOLERANCE * (1.0 + e), "policy ({p}, {e}) beats the front ({c}): {front:?}");
    }
    for x in front {
        assert!(
            policies.iter().any(|&(p, e)| (p - x.probability_of_success).abs() <= TOLERANCE
                && (e - x.expected_cost).abs() <= TOLERANCE * (1.0 + e)),
            "front point {x:?} is no policy evaluated by hand"
        );
    }
    let pmax = policies.iter().map(|x| x.0).fold(0.0, f64::max);
    assert_near!(front.last().unwrap().probability_of_success, pmax, TOLERANCE, "Pmax {pmax}: {front:?}");
}

/// PSuccess, CostT and the largest bound of worker1 and r1 in a mission.
fn agents(name: &str) -> Vec<(f64, f64, u32)> {
    let m = mission(name);
    ["worker1", "r1"]
        .iter()
        .map(|a| {
            let c = m.capability(a, &m.tasks[0].id).unwrap();
            (c.probability_of_success, c.cost, c.max_attempts)
        })
        .collect()
}

const WORKER: usize = 0;
const ROBOT: usize = 1;

/// M1/M3 (3x3 grid, start l1, tasks at l4, l7, l9): one agent does all three (l1-l4-l7-l8-l9), or the
/// first two tasks go to one agent and the other then takes a free way to l9 (l1-l2-l3-l6-l9), or one
/// agent does l4 and the other goes round it to l7 (l1-l2-l5-l8-l7) and on to l9.
fn grid_routes() -> Vec<Vec<(f64, usize)>> {
    let mut routes = Vec::new();
    for (a, b) in [(WORKER, ROBOT), (ROBOT, WORKER)] {
        routes.push(vec![(1.0, a), (1.0, a), (2.0, a)]);
        routes.push(vec![(1.0, a), (1.0, a), (4.0, b)]);
        routes.push(vec![(1.0, a), (4.0, b), (2.0, b)]);
    }
    routes
}

#[test]
fn m1_front_is_the_hull_of_the_single_agent_policies() {
    let result = solve("m1", &config(1_000_000));
    assert_front(&result, &policies(&agents("m1"), &grid_routes()));
    // The robot alone (0.97^3) and the worker alone (0.99^3, at Pmax) are both on the front.
    let front: Vec<(f64, f64)> = result.points.iter().map(|x| (x.probability_of_success, x.expected_cost)).collect();
    assert_eq!(front.len(), 3, "{front:?}");
    assert_near!(front[1].0, 0.97f64.powi(3), TOLERANCE);
    assert_near!(front[2].0, 0.99f64.powi(3), TOLERANCE);
}

#[test]
fn m2_front_reaches_the_closed_form_pmax() {
    let result = solve("m2", &config(1_000_000));
    // M2 (3x2 grid, start l1, tasks at l3 and l6): one agent does both (l1-l3-l5-l6), or one does l3 and
    // the other goes round it to l6 (l1-l2-l4-l6).
    let mut routes = Vec::new();
    for (a, b) in [(WORKER, ROBOT), (ROBOT, WORKER)] {
        routes.push(vec![(1.0, a), (2.0, a)]);
        routes.push(vec![(1.0, a), (3.0, b)]);
    }
    assert_front(&result, &policies(&agents("m2"), &routes));
    // Pmax: the worker does both tasks with 3 attempts each, at cost 1 + E + (1-q^3)(2 + E).
    let s = 1.0 - 0.01f64.powi(3);
    let e = 5.0 * (1.0 + 0.01 + 0.0001) + 5.0 * 0.01f64.powi(3);
    let last = result.points.last().unwrap();
    assert_near!(last.probability_of_success, s * s, TOLERANCE, "{last:?}");
    assert_near!(last.expected_cost, (1.0 + e + s * (2.0 + e)), TOLERANCE, "{last:?}");
}

#[test]
fn m3_is_solved_and_the_robot_with_ten_attempts_is_optimal() {
    let result = solve("m3", &config(1_000_000));
    assert_front(&result, &policies(&agents("m3"), &grid_routes()));
}

#[test]
fn the_bounded_cost_form_gives_the_same_front_when_the_bound_covers_every_mission() {
    let unbounded = solve("m2", &config(1_000_000));
    let bounded = solve("m2", &BaselineConfig { bounded_cost: Some(50), ..config(1_000_000) });
    assert_eq!(bounded.status, BaselineStatus::Solved);
    assert_eq!(bounded.points.len(), unbounded.points.len(), "{:?}", bounded.points);
    for (a, b) in bounded.points.iter().zip(&unbounded.points) {
        assert_near!(a.probability_of_success, b.probability_of_success, TOLERANCE, "{a:?} {b:?}");
        assert_near!(a.expected_cost, b.expected_cost, TOLERANCE * (1.0 + b.expected_cost), "{a:?} {b:?}");
    }
}

#[test]
fn the_vineyard_is_too_large_and_serialises_as_pareto_baseline_json() {
    let result = solve("vineyard", &config(100_000));
    assert_eq!(result.status, BaselineStatus::TooLarge);
    assert!(result.points.is_empty() && result.states.is_none());
    let json = serde_json::to_value(&result).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["schema_version", "status", "states", "transitions", "seconds", "points"]);
    assert_eq!(json["status"], "too large");
}

#[test]
#[ignore = "heavy: waits out Storm's timeout (~3 s)"]
fn a_timeout_kills_storm_and_says_so() {
    let timeout = Duration::from_secs(3);
    let result = solve("vineyard", &BaselineConfig { timeout, ..config(100_000_000) });
    assert_eq!(result.status, BaselineStatus::Timeout);
    assert!(result.seconds >= 3.0 && result.seconds < 10.0, "{}", result.seconds);
    assert_eq!(serde_json::to_value(&result).unwrap()["status"], "timeout");
}

#[test]
fn solved_results_serialise_their_points() {
    let result = solve("m2", &config(1_000_000));
    let json = serde_json::to_value(&result).unwrap();
    assert_eq!(json["status"], "solved");
    assert_eq!(json["states"], result.states.unwrap());
    assert_eq!(json["points"][0], serde_json::json!({"probability_of_success": 0.0, "expected_cost": 0.0}));
}

#[test]
fn a_memory_budget_changes_nothing_of_a_model_within_it() {
    let free = solve("m2", &config(1_000_000));
    let budgeted = solve("m2", &BaselineConfig { memory_limit: Some(4 << 30), ..config(1_000_000) });
    assert_eq!(budgeted.status, BaselineStatus::Solved);
    assert_eq!((budgeted.states, budgeted.transitions), (free.states, free.transitions));
    assert_eq!(budgeted.points, free.points);
}

#[test]
#[ignore = "heavy: Storm explores the vineyard's full MDP until 256 MiB are spent (about 10 s)"]
fn storm_past_its_memory_budget_is_out_of_memory_not_an_error() {
    // No state cap below 10^8: only the budget stops the build.
    let result = solve("vineyard", &BaselineConfig { memory_limit: Some(1 << 28), ..config(100_000_000) });
    assert_eq!(result.status, BaselineStatus::OutOfMemory);
    assert_eq!((result.states, result.points.len()), (None, 0));
    assert_eq!(serde_json::to_value(&result).unwrap()["status"], "out of memory");
}

#[test]
fn a_state_cap_past_storms_range_is_refused_before_storm_is_asked() {
    let past = orchestrate::baseline::MAX_STATES + 1;
    let e = run_baseline(&mission("m2"), &config(past), &Default::default()).unwrap_err();
    assert_eq!(e.to_string(), format!("max_states: {past} is not a number of states from 1 to 4294967294"));
    // The largest is taken: M2 solves under it.
    assert_eq!(solve("m2", &config(orchestrate::baseline::MAX_STATES)).status, BaselineStatus::Solved);
}
