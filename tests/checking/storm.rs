//! The built-in checker against the real Storm, and the exact front against exhaustive search.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::checker::native::{NativeChecker, agent_size, product_size};
use orchestrate::checker::{Checker, Composition, Query, Scope};
use orchestrate::error::exit;
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::plan::{Action, Plan, Step};
use orchestrate::search::{Evaluator, exact};
use orchestrate::workers::storm::StormChecker;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, VecDeque};
use std::time::Duration;

fn storm() -> StormChecker {
    StormChecker::new(2, Duration::from_secs(300)).unwrap()
}

/// A plan for model checking only (it ignores occupancy, which the retry model does not see): each task
/// goes to a random capable agent, which walks shortest paths to its tasks in turn.
fn synthetic_plan(mission: &Mission, rng: &mut ChaCha8Rng) -> Plan {
    let mut at: HashMap<String, String> = mission.agents.iter().map(|a| (a.id.clone(), a.location.clone())).collect();
    let mut actions = Vec::new();
    for t in &mission.tasks {
        let capable: Vec<&str> =
            mission.agents.iter().filter(|a| mission.can_allocate(&a.id, &t.id)).map(|a| a.id.as_str()).collect();
        let agent = capable[rng.random_range(0..capable.len())];
        for (from, to) in shortest_path(mission, &at[agent], &t.location) {
            actions.push(Action { index: actions.len(), agent: agent.into(), step: Step::Move { from, to } });
        }
        at.insert(agent.into(), t.location.clone());
        actions.push(Action {
            index: actions.len(),
            agent: agent.into(),
            step: Step::Do { task: t.id.clone(), location: t.location.clone() },
        });
    }
    Plan { planner: "synthetic".into(), actions }
}

fn shortest_path(mission: &Mission, from: &str, to: &str) -> Vec<(String, String)> {
    let mut previous: HashMap<String, String> = HashMap::new();
    let mut queue = VecDeque::from([from.to_string()]);
    while let Some(here) = queue.pop_front() {
        if here == to {
            break;
        }
        for p in &mission.paths {
            for (a, b) in [(&p.from, &p.to), (&p.to, &p.from)] {
                if *a == here && b != from && !previous.contains_key(b) {
                    previous.insert(b.clone(), here.clone());
                    queue.push_back(b.clone());
                }
            }
        }
    }
    let mut steps = Vec::new();
    let mut here = to.to_string();
    while here != from {
        let back = previous[&here].clone();
        steps.push((back.clone(), here));
        here = back;
    }
    steps.reverse();
    steps
}

/// The retry model of a generated mission under a synthetic plan.
fn generated_model(tasks: usize, agents: usize, seed: u64, rng: &mut ChaCha8Rng) -> RetryModel {
    let g = Generation { tasks, agents, seed, ..Generation::default() };
    let mission = Mission::from_spec("g", &generate(&g).unwrap()).unwrap();
    RetryModel::new(&mission, &synthetic_plan(&mission, rng)).unwrap()
}

fn random_attempts(model: &RetryModel, rng: &mut ChaCha8Rng) -> Vec<u32> {
    model.genes.iter().map(|g| rng.random_range(1..=g.max_attempts)).collect()
}

fn assert_close(a: &[orchestrate::search::Solution], b: &[orchestrate::search::Solution], what: &str) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_near!(x.probability_of_success, y.probability_of_success, 1e-9, "{what}: {x:?} vs {y:?}");
        assert_near!(x.expected_cost, y.expected_cost, 1e-9, "{what}: {x:?} vs {y:?}");
    }
}

#[test]
#[ignore = "heavy: Storm checks 500 vineyard vectors and the exact front (~13 s)"]
fn native_equals_storm_per_agent_on_500_vineyard_vectors() {
    let mission = mission("vineyard");
    let model = RetryModel::new(&mission, &example3()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let vectors: Vec<Vec<u32>> = (0..500).map(|_| random_attempts(&model, &mut rng)).collect();
    let mut native = NativeChecker;
    let mut storm = storm();
    let a = Evaluator::new(&model, &mut native, Composition::PerAgent).evaluate(&vectors).unwrap();
    let b = Evaluator::new(&model, &mut storm, Composition::PerAgent).evaluate(&vectors).unwrap();
    assert_close(&a, &b, "vineyard");
    // And on every point of the exact front.
    let front: Vec<Vec<u32>> = exact::pareto_front(&model, exact::REFERENCE_BUDGET, &orchestrate::clock::still())
        .unwrap()
        .solutions
        .into_iter()
        .map(|s| s.attempts)
        .collect();
    let a = Evaluator::new(&model, &mut native, Composition::PerAgent).evaluate(&front).unwrap();
    let b = Evaluator::new(&model, &mut storm, Composition::PerAgent).evaluate(&front).unwrap();
    assert_close(&a, &b, "vineyard front");
}

#[test]
#[ignore = "heavy: Storm checks 5 of 100 generated missions, one of every fourth family (~20 s)"]
fn native_equals_storm_on_100_generated_missions() {
    // The 100 missions are 20 families (tasks 10-13 by agents 2-6) of five each; every run checks
    // every fourth family, one of its five, by rotation (twenty runs check all 100).
    let rotation = crate::common::rotation("storm");
    let mut storm = storm();
    let mut native = NativeChecker;
    for k in (0..100u64).filter(|k| (k / 20 + rotation).is_multiple_of(5) && (k + rotation).is_multiple_of(4)) {
        let mut rng = ChaCha8Rng::seed_from_u64(11 + k);
        let model = generated_model(10 + (k % 4) as usize, 2 + (k % 5) as usize, k, &mut rng);
        let vectors = vec![random_attempts(&model, &mut rng)];
        let a = Evaluator::new(&model, &mut native, Composition::PerAgent).evaluate(&vectors).unwrap();
        let b = Evaluator::new(&model, &mut storm, Composition::PerAgent).evaluate(&vectors).unwrap();
        assert_close(&a, &b, &format!("mission {k}"));
        // The analytic sizes are the ones Storm builds (checked on two families, for time).
        for (i, agent) in model.agents.iter().enumerate().filter(|_| k % 10 == 0) {
            let q = Query { scope: Scope::Agent(i), attempts: vectors[0][agent.genes.clone()].to_vec() };
            let m = storm.check(&model, &[q]).unwrap()[0];
            let size = agent_size(agent, &vectors[0][agent.genes.clone()]);
            assert_eq!((m.states, m.transitions), (size.states, size.transitions), "mission {k} agent {i}");
        }
    }
}

#[test]
#[ignore = "heavy: Storm builds 12 monolithic products of up to a million states (~9 s)"]
fn native_equals_storm_monolithic_up_to_a_million_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut storm = storm();
    let mut native = NativeChecker;
    let mut checked = 0;
    let mut largest = 0u128;
    let mut k = 0u64;
    while checked < 12 {
        k += 1;
        let model = generated_model(3 + (k % 6) as usize, 2 + (k % 3) as usize, 100 + k, &mut rng);
        let attempts = random_attempts(&model, &mut rng);
        let sizes: Vec<_> = model.agents.iter().map(|a| agent_size(a, &attempts[a.genes.clone()])).collect();
        let (states, transitions) = product_size(&sizes);
        if states > 1_000_000 {
            continue;
        }
        let q = [Query { scope: Scope::Mission, attempts }];
        let s = storm.check(&model, &q).unwrap()[0];
        let n = native.check(&model, &q).unwrap()[0];
        assert_near!(s.probability, n.probability, 1e-9, "{s:?} vs {n:?}");
        assert_near!(s.expected_cost, n.expected_cost, 1e-9, "{s:?} vs {n:?}");
        assert_eq!((s.states as u128, s.transitions as u128), (states, transitions));
        largest = largest.max(states);
        checked += 1;
    }
    eprintln!("largest monolithic model checked: {largest} states");
}

#[test]
#[ignore = "heavy: Storm builds the 1.8-million-state Example 3 product twice (~18 s)"]
fn storm_builds_the_example3_product_with_the_papers_states_and_each_forms_transitions() {
    // The paper's Table RQ1, row M4 (and its RQ3 table, 10 tasks and 4 agents): 1,825,976 states and
    // 3,822,145 transitions for the Example 3 plan at maximum bounds. Storm builds the same states; our
    // model has a self-loop command for a stopped agent, which in the product adds one transition to
    // each state where one agent has stopped and the other has not (4,706,646); written without it
    // (Stopped::Deadlock), only the 156 x 1,111 states where both have stopped keep a self-loop, which
    // Storm adds, and the count is the paper's. Same P and E.
    let model = RetryModel::new(&mission("vineyard"), &example3()).unwrap();
    let q = [Query { scope: Scope::Mission, attempts: model.max_attempts() }];
    let ours = StormChecker::new(1, Duration::from_secs(600)).unwrap().check(&model, &q).unwrap()[0];
    assert_eq!((ours.states, ours.transitions), (1_825_976, 4_706_646));
    let paper = StormChecker::new(1, Duration::from_secs(600))
        .unwrap()
        .with_stopped(Stopped::Deadlock)
        .check(&model, &q)
        .unwrap()[0];
    assert_eq!((paper.states, paper.transitions), (1_825_976, 3_822_145));
    let native = NativeChecker.check(&model, &q).unwrap()[0];
    for m in [ours, paper] {
        assert!((m.probability - native.probability).abs() < 1e-12, "{m:?} vs {native:?}");
        assert!((m.expected_cost - native.expected_cost).abs() < 1e-9, "{m:?} vs {native:?}");
    }
}

#[test]
#[ignore = "heavy: ENHSP-opt plans m1 and m2, then every attempt vector of 22 missions is checked (~6 s)"]
fn exact_equals_exhaustive_on_m1_m2_and_20_generated_missions() {
    let mut missions: Vec<(String, RetryModel)> = Vec::new();
    for name in ["m1", "m2"] {
        let m = mission(name);
        let plan = orchestrate::workers::planner::solve(
            &orchestrate::pddl::render_pddl(&m).unwrap(),
            orchestrate::planner::Engine::EnhspOpt,
            Duration::from_secs(120),
        )
        .unwrap()
        .plan;
        missions.push((name.into(), RetryModel::new(&m, &plan).unwrap()));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut k = 0u64;
    while missions.len() < 22 {
        k += 1;
        let model = generated_model(2 + (k % 5) as usize, 1 + (k % 4) as usize, 500 + k, &mut rng);
        if model.space_size() <= 1_000_000 {
            missions.push((format!("generated {k}"), model));
        }
    }
    for (name, model) in &missions {
        let front = exact::pareto_front(model, exact::REFERENCE_BUDGET, &orchestrate::clock::still()).unwrap();
        let mut native = NativeChecker;
        let mut evaluator = Evaluator::new(model, &mut native, Composition::PerAgent);
        let all = exact::exhaustive(&mut evaluator, 1_000_000).unwrap();
        // The exact front counts every vector that reaches each of its points.
        let points: std::collections::HashSet<(u64, u64)> =
            front.solutions.iter().map(|s| (s.probability_of_success.to_bits(), s.expected_cost.to_bits())).collect();
        let vectors = all
            .iter()
            .filter(|s| points.contains(&(s.probability_of_success.to_bits(), s.expected_cost.to_bits())))
            .count() as u64;
        // Both reported fronts (made distinct up to the tolerance) agree point for point.
        let brute = orchestrate::search::ParetoSet::from_solutions(&all, 0.95);
        let reported = front.clone().distinct();
        let value = |s: &orchestrate::search::Solution| (s.probability_of_success, s.expected_cost);
        let mut b: Vec<(f64, f64)> = brute.solutions.iter().map(value).collect();
        b.sort_by(|x, y| x.partial_cmp(y).unwrap());
        let mut a: Vec<(f64, f64)> = reported.solutions.iter().map(value).collect();
        a.sort_by(|x, y| x.partial_cmp(y).unwrap());
        assert_eq!(a.len(), b.len(), "{name}: point count");
        for (x, y) in a.iter().zip(&b) {
            assert_near!(x.0, y.0, 1e-12, "{name}: {x:?} vs {y:?}");
            assert_near!(x.1, y.1, 1e-12, "{name}: {x:?} vs {y:?}");
        }
        assert_eq!(reported.merged.iter().sum::<u64>(), vectors, "{name}: merged vectors");
    }
}

#[test]
fn a_failing_check_is_retried_once_then_an_error_never_a_value() {
    // A timeout far below Storm's start-up: the first try and the retry on a fresh worker both fail.
    let mission = mission("vineyard");
    let model = RetryModel::new(&mission, &example3()).unwrap();
    let mut checker = StormChecker::new(1, Duration::from_millis(1)).unwrap();
    let e = Evaluator::new(&model, &mut checker, Composition::PerAgent).evaluate(&[model.max_attempts()]).unwrap_err();
    assert_eq!(e.exit_code(), exit::TIMEOUT, "{e}");
    assert!(e.to_string().contains("a Storm check timed out"), "{e}");
}

#[test]
fn the_exact_front_weakly_dominates_nsga2_on_the_vineyard_plan() {
    use orchestrate::report::compare::weakly_dominates;
    use orchestrate::search::nsga2::{Nsga2Config, run};
    let mission = mission("vineyard");
    let model = RetryModel::new(&mission, &example3()).unwrap();
    let exact: Vec<(f64, f64)> = exact::pareto_front(&model, exact::REFERENCE_BUDGET, &orchestrate::clock::still())
        .unwrap()
        .solutions
        .iter()
        .map(|s| (s.probability_of_success, s.expected_cost))
        .collect();
    for seed in 1..=5 {
        let mut native = NativeChecker;
        let mut evaluator = Evaluator::new(&model, &mut native, Composition::PerAgent);
        let population =
            run(&mut evaluator, 0.95, &Nsga2Config { seed, ..Nsga2Config::default() }, &[], &mut |_, _| {}).unwrap();
        let ga: Vec<(f64, f64)> = population.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect();
        assert!(weakly_dominates(&exact, &ga), "seed {seed}");
    }
}

#[test]
fn the_pinned_storm_solver_is_exact_to_1e_12() {
    // The topological solver is pinned in the worker; iterative solvers would be off by ~1e-7 here.
    let mission = mission("vineyard");
    let plan = example3();
    let model = RetryModel::new(&mission, &plan).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let vectors: Vec<Vec<u32>> = (0..20).map(|_| random_attempts(&model, &mut rng)).collect();
    let mut checker = storm();
    let ours = Evaluator::new(&model, &mut checker, Composition::PerAgent).evaluate(&vectors).unwrap();
    for s in ours {
        let bounds = orchestrate::record::attempts_by_agent(&model, &s.attempts);
        let (p, e) = closed_form(&mission, &plan, &bounds);
        assert_near!(s.probability_of_success, p, 1e-12, "{s:?} vs {p} {e}");
        assert_near!(s.expected_cost, e, 1e-12, "{s:?} vs {p} {e}");
    }
}
