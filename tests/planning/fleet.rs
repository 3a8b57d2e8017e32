//! Fleet scale without false answers: plans where agents start apart and occupancy binds, proofs that
//! hold on zero distances, shared starts and step-asides (against symk-opt, the independent optimal
//! engine), and S4 that finds the feasible bounds a plan has.

use crate::common;
use orchestrate::checker::Composition;
use orchestrate::checker::native::NativeChecker;
use orchestrate::clock::Deadline;
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::mission::graph::Graph;
use orchestrate::model::RetryModel;
use orchestrate::plan::Plan;
use orchestrate::planner::realise::{Limits, realise};
use orchestrate::planner::routing::RoutingProblem;
use orchestrate::planner::{Engine, KeptPlan, PlannerConfig, PlannerMode, plan_mission};
use orchestrate::progress::Progress;
use orchestrate::search::{SearchConfig, synthesis};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;
use std::time::Duration;

fn planned(
    mission: &Mission,
    engine: Engine,
    planner: &mut PlannerWorker,
    timeout: Duration,
) -> orchestrate::Result<KeptPlan> {
    let config = PlannerConfig { engine, timeout, mode: PlannerMode::Psucc, anytime: None, objective: None };
    plan_mission(
        mission,
        &config,
        planner,
        &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic()),
    )
    .0
}

fn fixture(name: &str) -> Mission {
    orchestrate::files::read_mission(&common::root().join(format!("tests/fixtures/{name}.json"))).unwrap()
}

/// cpsat's plan and symk-opt's, both replayed: a proven cpsat travel equals symk-opt's proven one, and
/// no cpsat bound is above it.
fn agree(mission: &Mission, ours: &KeptPlan, symk: &KeptPlan) {
    let name = &mission.name;
    for p in [ours, symk] {
        p.plan.replay(mission).unwrap_or_else(|e| panic!("{name}: {e}"));
        let best = orchestrate::mission::psucc::probability_of(mission, p.plan.tasks());
        assert!(best >= mission.requirements.mission_probability_of_success, "{name}: P = {best}");
    }
    assert!(symk.proven_optimal(), "{name}: symk-opt {:?}", symk.record());
    assert!(
        ours.lower_bound <= symk.travel + 1e-9,
        "{name}: cpsat's bound {} is above the optimum {}",
        ours.lower_bound,
        symk.travel
    );
    if ours.proven_optimal() {
        orchestrate::assert_near!(
            ours.travel,
            symk.travel,
            1e-9,
            "{name}: cpsat proves {}, symk-opt {}",
            ours.travel,
            symk.travel
        );
    }
}

#[test]
#[ignore = "heavy: cpsat and symk-opt on five fixtures where occupancy binds (~15 s)"]
fn no_proof_above_the_optimum_on_zero_distances_step_asides_shared_starts_and_dead_ends() {
    let mut planner = PlannerWorker::new();
    let minute = Duration::from_secs(60);
    for (name, travel) in [
        ("corridor-pocket", 3.0),
        ("t-junction", 16.0),
        ("corridor-waiting-pocket", 4.0),
        ("shared-start-pocket0", 5.5),
        ("dead-end-p-succ", 7.0),
    ] {
        let mission = fixture(name);
        let ours = planned(&mission, Engine::Cpsat, &mut planner, minute).unwrap_or_else(|e| panic!("{name}: {e}"));
        // p_succ gives the dead end's task to the surveyor (the inspector's 0.5 is below it), so the same
        // mission without the inspector's survey is the same problem, which symk-opt solves cost-only in
        // seconds where its risk budget takes a minute.
        let oracle = if name == "dead-end-p-succ" {
            let mut spec = mission.to_spec();
            spec.agents[1].tasks.retain(|c| c.task_type != "survey");
            Mission::from_spec(name, &spec).unwrap()
        } else {
            mission.clone()
        };
        let symk = planned(&oracle, Engine::SymkOpt, &mut planner, minute).unwrap_or_else(|e| panic!("{name}: {e}"));
        agree(&mission, &ours, &symk);
        assert!(ours.proven_optimal(), "{name}: {:?}", ours.record());
        assert_eq!((ours.travel, symk.travel), (travel, travel), "{name}");
        // The relaxation was below: occupancy cost travel, and the proof says how far it looked.
        assert!(ours.record().solves[0].travel.unwrap() < travel || name == "shared-start-pocket0", "{name}");
    }
}

/// A mission of the fleet kind: agents apart on a grid, some pairs moved onto one start, p_succ just
/// under the best some allocation reaches where `binding`.
fn fleet(
    tasks: usize,
    agents: usize,
    (width, height): (usize, usize),
    seed: u64,
    binding: bool,
    shared: bool,
) -> Mission {
    let g = Generation { tasks, agents, seed, width, height, apart: true, varied: binding, ..Generation::default() };
    let mut spec = generate(&g).unwrap();
    if shared {
        spec.agents[1].initial_location = spec.agents[0].initial_location.clone();
    }
    if binding {
        let best = orchestrate::mission::psucc::best_reachable(&Mission::from_spec("b", &spec).unwrap()).probability;
        spec.constraints.mission_probability_of_success = best * 0.995;
    }
    Mission::from_spec(
        &format!("g{tasks}x{agents}s{seed}{}{}", if binding { "b" } else { "" }, if shared { "s" } else { "" }),
        &spec,
    )
    .unwrap()
}

#[test]
#[ignore = "heavy: cpsat on 32 generated missions with agents apart, symk-opt on 14 of them, two at a time (~40 s)"]
fn cpsat_proves_what_symk_opt_proves_on_generated_missions_with_agents_apart() {
    let rotation = common::rotation("fleet");
    let mut missions = Vec::new();
    let mut seed = 0;
    for (tasks, agents, grid) in [
        (8, 2, (3, 3)),
        (8, 3, (4, 3)),
        (9, 2, (4, 4)),
        (9, 3, (3, 3)),
        (10, 2, (4, 4)),
        (10, 3, (5, 5)),
        (11, 2, (3, 3)),
        (12, 2, (5, 5)),
    ] {
        for (binding, shared) in [(false, false), (true, false), (false, true), (true, true)] {
            seed += 1;
            missions.push(fleet(tasks, agents, grid, seed, binding, shared));
        }
    }
    // symk-opt proves in about a second where p_succ leaves the allocation free and the mission is
    // small (up to 27 agent-tasks); where p_succ binds its search takes 1 to 35 s, so each run
    // compares two of those, taken by rotation (so every one in four runs); from 30 agent-tasks
    // (10 x 3) it takes 20 s to past two minutes, and cpsat's own record is checked there. cpsat
    // plans all 32.
    let size = |i: usize| missions[i].tasks.len() * missions[i].agents.len();
    let (cheap, dear): (Vec<usize>, Vec<usize>) =
        (0..missions.len()).filter(|&i| size(i) < 30).partition(|&i| !missions[i].name.contains('b'));
    let sampled: Vec<usize> = (0..2).map(|k| dear[(rotation as usize + k * dear.len() / 2) % dear.len()]).collect();
    let plans: Vec<(&Mission, bool)> =
        missions.iter().enumerate().map(|(i, m)| (m, cheap.contains(&i) || sampled.contains(&i))).collect();
    let results = common::side_by_side(&plans, |half| {
        let mut planner = PlannerWorker::new();
        let (mut compared, mut proven) = (0, 0);
        for (mission, with_symk) in half {
            let ours = planned(mission, Engine::Cpsat, &mut planner, Duration::from_secs(120))
                .unwrap_or_else(|e| panic!("{}: {e}", mission.name));
            consistent(mission, &ours);
            if !with_symk {
                continue;
            }
            let Ok(symk) = planned(mission, Engine::SymkOpt, &mut planner, Duration::from_secs(45)) else {
                eprintln!("{}: symk-opt did not finish in 45 s; cpsat's record alone was checked", mission.name);
                continue;
            };
            agree(mission, &ours, &symk);
            compared += 1;
            proven += usize::from(ours.proven_optimal());
        }
        (compared, proven)
    });
    let (compared, proven) = results.iter().fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
    assert!(compared > cheap.len(), "symk-opt finished on {compared} missions only");
    assert!(proven >= compared / 2, "cpsat proved {proven} of {compared}");
}

/// What cpsat's record says of itself holds: its plan replays, reaches p_succ and travels what it
/// says, and its bound is at most that.
fn consistent(mission: &Mission, ours: &KeptPlan) {
    let name = &mission.name;
    ours.plan.replay(mission).unwrap_or_else(|e| panic!("{name}: {e}"));
    let best = orchestrate::mission::psucc::probability_of(mission, ours.plan.tasks());
    assert!(best >= mission.requirements.mission_probability_of_success, "{name}: P = {best}");
    orchestrate::assert_near!(ours.travel, ours.plan.travel(mission), 1e-9, "{name}");
    assert!(ours.lower_bound <= ours.travel + 1e-9, "{name}: bound {} above travel {}", ours.lower_bound, ours.travel);
}

/// A plan of the mission without Python: the routes of the local search, realised.
fn greedy_plan(mission: &Mission) -> Plan {
    let graph = Graph::new(mission);
    let problem = RoutingProblem::new(mission, &graph, None).unwrap();
    let clock = orchestrate::workers::clock::monotonic();
    let routes = problem.drafted(mission, &Deadline::after(&clock, Duration::from_secs(5))).unwrap();
    let limits = Limits { states: 0, ..Limits::until(Deadline::after(&clock, Duration::from_secs(10))) };
    let realised = realise(mission, &graph, &routes, limits);
    let plan = realised.plan.unwrap_or_else(|b| panic!("{}: {b}", mission.name));
    plan.replay(mission).unwrap();
    plan
}

#[test]
fn s4_finds_the_feasible_bounds_of_fleet_plans_whose_p_succ_binds() {
    let mut checker = NativeChecker;
    for seed in 0..20u64 {
        let (tasks, agents, grid) =
            [(20, 6, (5, 5)), (30, 6, (5, 5)), (40, 8, (6, 6)), (50, 10, (6, 6))][seed as usize % 4];
        let g = Generation {
            tasks,
            agents,
            seed,
            width: grid.0,
            height: grid.1,
            apart: true,
            varied: true,
            ..Generation::default()
        };
        let mut spec = generate(&g).unwrap();
        // p_succ within 5% below the plan's best P: only a corner of the bounds reaches it.
        spec.constraints.mission_probability_of_success = 0.01;
        let mission = Mission::from_spec("fleet", &spec).unwrap();
        let plan = greedy_plan(&mission);
        let model = RetryModel::new(&mission, &plan).unwrap();
        let top = orchestrate::checker::native::largest_probability(&model);
        let p_succ = top * (1.0 - 0.05 * (seed as f64 + 0.5) / 20.0);
        let config = SearchConfig { checker: orchestrate::checker::CheckerKind::Native, ..SearchConfig::default() };
        let (set, _, _) = synthesis::run(
            &model,
            &mut checker,
            &config,
            p_succ,
            &Progress::default(),
            &orchestrate::workers::clock::monotonic(),
        )
        .unwrap();
        assert!(set.has_feasible(), "seed {seed}: nothing reaches {p_succ} (largest bounds {top})");
        // The largest bounds' point, or one that dominates it, is on the front.
        let max = orchestrate::search::Evaluator::new(&model, &mut NativeChecker, Composition::PerAgent)
            .evaluate(&[model.max_attempts()])
            .unwrap()
            .remove(0);
        assert!(
            set.solutions.iter().any(|s| s.attempts == max.attempts
                || s.dominates(&max)
                || (s.probability_of_success >= max.probability_of_success && s.expected_cost <= max.expected_cost)),
            "seed {seed}: the front lacks the largest bounds {max:?}"
        );
    }
}

#[test]
fn the_prioritised_execution_realises_fleets_of_hundreds_of_tasks() {
    for (tasks, agents, grid, apart) in [(100, 20, (8, 8), true), (200, 40, (12, 12), true), (500, 50, (20, 20), false)]
    {
        let g =
            Generation { tasks, agents, width: grid.0, height: grid.1, apart, varied: apart, ..Generation::default() };
        let mission = Mission::from_spec("fleet", &generate(&g).unwrap()).unwrap();
        let plan = greedy_plan(&mission);
        assert_eq!(plan.tasks().count(), tasks);
    }
}
