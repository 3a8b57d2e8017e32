//! The S2 procedure against a scripted solver: which problems it asks for, in what order, and what it
//! concludes from the answers (proofs, gaps, budget tightening, fallbacks, errors).

use super::*;
use crate::error::exit;
use crate::planner::Solution;
use crate::planner::routing::Route;
use std::collections::VecDeque;

/// A solver that answers from a script and keeps what it was asked.
#[derive(Default)]
struct Scripted {
    pddl: VecDeque<Result<Solution>>,
    routing: VecDeque<Result<Routes>>,
    /// (engine, the problem's text or "routing" with its budget and exclusions), in order.
    asked: Vec<(Engine, String)>,
}

impl Solver for Scripted {
    fn solve_pddl(&mut self, pddl: &Pddl, engine: Engine, _: Duration) -> Result<Solution> {
        self.asked.push((engine, pddl.problem.clone()));
        self.pddl.pop_front().expect("a scripted PDDL answer")
    }

    fn solve_routing(&mut self, problem: &RoutingProblem, _: &Mission, _: Duration) -> Result<super::super::Routed> {
        let r = &problem.request;
        let asked = format!("routing {:?} forbid {} distinct ends {}", r.risk_budget, r.forbid.len(), r.distinct_ends);
        self.asked.push((Engine::Cpsat, asked));
        self.routing.pop_front().expect("a scripted routing answer").map(|routes| super::super::Routed {
            routes,
            solve_seconds: 0.01,
            overhead_seconds: 0.0,
            engine_peak_kb: 0,
        })
    }

    fn take_log(&mut self) -> String {
        "scripted log\n".into()
    }
}

/// A line l0 - l1 - l2: agent a on l0 (PSuccess 0.9), b on l2 (0.99), one attempt each, the task t on
/// l1; p_succ 0.95, so only b's plan reaches it, at the same travel (1) as a's.
fn line() -> Mission {
    let spec = serde_json::json!({
        "locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}],
        "paths": [{"start_location": "l0", "end_location": "l1", "distance": 1},
                  {"start_location": "l1", "end_location": "l2", "distance": 1}],
        "tasks": [{"id": "work", "instances": [{"id": "t", "location": "l1"}]}],
        "agents": [
            {"id": "a", "type": "robot", "initial_location": "l0",
             "tasks": [{"type": "work", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 1}]},
            {"id": "b", "type": "robot", "initial_location": "l2",
             "tasks": [{"type": "work", "probability_of_success": 0.99, "cost": 1, "number_of_retries": 1}]}],
        "constraints": {"mission_probability_of_success": 0.95, "min_assignment_probability": 0.5}
    });
    Mission::parse("line", &spec.to_string()).unwrap()
}

fn fixture(name: &str) -> Mission {
    Mission::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/fixtures/{name}.json")))
        .unwrap()
}

fn by(agent: &str, from: &str, engine: Engine, optimal: bool) -> Result<Solution> {
    let actions = vec![
        crate::plan::Action {
            index: 0,
            agent: agent.into(),
            step: crate::plan::Step::Move { from: from.into(), to: "l1".into() },
        },
        crate::plan::Action {
            index: 1,
            agent: agent.into(),
            step: crate::plan::Step::Do { task: "t".into(), location: "l1".into() },
        },
    ];
    Ok(Solution {
        plan: Plan { planner: engine.to_string(), actions },
        engine,
        proven_optimal: optimal,
        solve_seconds: 0.01,
        overhead_seconds: 0.0,
        engine_peak_kb: 0,
    })
}

fn route(agent: &str, at_start: &[&str], stops: &[(&str, &[&str])]) -> Route {
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    Route {
        agent: agent.into(),
        at_start: strings(at_start),
        stops: stops.iter().map(|(l, t)| (l.to_string(), strings(t))).collect(),
    }
}

fn routes(routes: Vec<Route>, travel: f64, optimal: bool) -> Result<Routes> {
    Ok(Routes { routes, travel, bound: travel, optimal, arcs: vec![(0, 0, 1)] })
}

struct Outcome {
    planned: Result<KeptPlan>,
    asked: Vec<(Engine, String)>,
    log: Option<String>,
}

fn plan(mission: &Mission, config: PlannerConfig, mut solver: Scripted) -> Outcome {
    let (planned, log) = plan_mission(mission, &config, &mut solver, &mut Stages::default());
    assert!(solver.pddl.is_empty() && solver.routing.is_empty(), "answers left: {:?}", solver.asked);
    let log = Some(log).filter(|l| !l.is_empty());
    Outcome { planned, asked: solver.asked, log }
}

fn config(engine: Engine) -> PlannerConfig {
    PlannerConfig { engine, ..PlannerConfig::default() }
}

#[test]
fn a_cost_only_plan_below_p_succ_leads_to_the_risk_budget_and_a_proof() {
    let mission = line();
    let mut solver = Scripted::default();
    solver.pddl.extend([by("a", "l0", Engine::EnhspOpt, true), by("b", "l2", Engine::EnhspOpt, true)]);
    let out = plan(&mission, config(Engine::EnhspOpt), solver);
    let planned = out.planned.unwrap();
    assert_eq!(planned.plan.actions[0].agent, "b");
    // The cost-only optimum (1) bounds the constrained one below: b's plan of travel 1 is proven.
    assert!(planned.proven_optimal());
    assert_eq!(planned.solves.len(), 2);
    assert_eq!(planned.solves[1].constraint, Constraint::RiskBudget { bound: RiskBudget::new(&mission).bound });
    assert!(!out.asked[0].1.contains("(risk)") && out.asked[1].1.contains("(risk)"));
    assert_eq!(out.log.as_deref(), Some("scripted log\n"));
}

#[test]
fn a_plan_at_the_rounding_edge_tightens_the_budget() {
    let mission = line();
    let mut solver = Scripted::default();
    // a's plan again within the budget (as if the engine's rounded sum let it pass), then b's.
    solver.pddl.extend([
        by("a", "l0", Engine::EnhspOpt, true),
        by("a", "l0", Engine::EnhspOpt, true),
        by("b", "l2", Engine::EnhspOpt, true),
    ]);
    let planned = plan(&mission, config(Engine::EnhspOpt), solver).planned.unwrap();
    let bounds: Vec<Constraint> = planned.solves.iter().map(|s| s.constraint).collect();
    let budget = RiskBudget::new(&mission);
    assert_eq!(
        bounds,
        [
            Constraint::CostOnly,
            Constraint::RiskBudget { bound: budget.bound },
            Constraint::RiskBudget { bound: budget.tightened(&mission, 1).bound }
        ]
    );
    assert_eq!(planned.plan.actions[0].agent, "b");
}

#[test]
fn the_classical_budget_is_rounded_down_first_and_up_when_that_misses() {
    let mission = line();
    let mut solver = Scripted::default();
    solver.pddl.extend([
        by("a", "l0", Engine::SymkOpt, true),
        by("a", "l0", Engine::SymkOpt, true),
        by("b", "l2", Engine::SymkOpt, true),
    ]);
    let planned = plan(&mission, config(Engine::SymkOpt), solver).planned.unwrap();
    let rounding: Vec<Option<Rounding>> = planned
        .solves
        .iter()
        .map(|s| match s.constraint {
            Constraint::RiskUnits(u) => Some(u.rounding),
            _ => None,
        })
        .collect();
    assert_eq!(rounding, [None, Some(Rounding::Down), Some(Rounding::Up)]);
    // Rounded down is a relaxation whose optimum (1) the rounded-up plan meets: proven.
    assert!(planned.proven_optimal());
}

#[test]
fn anytime_keeps_the_quick_plan_with_its_gap_when_the_optimal_search_times_out() {
    let mission = line();
    let mut solver = Scripted::default();
    let timeout = || Err(Error::Timeout { what: "the planner symk-opt".into(), seconds: 1.0 });
    solver.pddl.extend([by("a", "l0", Engine::Enhsp, false), by("b", "l2", Engine::Enhsp, false), timeout()]);
    let config = PlannerConfig { anytime: Some(Duration::from_secs(10)), ..config(Engine::SymkOpt) };
    let out = plan(&mission, config, solver);
    let planned = out.planned.unwrap();
    assert_eq!((planned.engine, planned.plan.actions[0].agent.as_str()), (Engine::Enhsp, "b"));
    // Only the bound of bound.rs holds: each task location entered once, 1.
    assert_eq!((planned.travel, planned.lower_bound), (1.0, 1.0));
    assert_eq!(out.asked.iter().map(|(e, _)| *e).collect::<Vec<_>>(), [Engine::Enhsp, Engine::Enhsp, Engine::SymkOpt]);
}

#[test]
fn unsolvable_and_timeout_keep_their_exit_codes_and_the_log() {
    let mission = line();
    for (answer, code) in [
        (Error::Unsolvable { reason: "proved".into() }, exit::UNSOLVABLE),
        (Error::Timeout { what: "the planner cpsat".into(), seconds: 1.0 }, exit::TIMEOUT),
        (Error::Planner("crashed".into()), exit::TOOL_FAILED),
    ] {
        let mut solver = Scripted::default();
        solver.routing.push_back(Err(answer));
        let out = plan(&mission, config(Engine::Cpsat), solver);
        assert_eq!(out.planned.err().unwrap().exit_code(), code);
        assert_eq!(out.log.as_deref(), Some("scripted log\n"));
    }
}

#[test]
fn cpsat_routes_realised_at_the_relaxed_optimum_are_proven() {
    let mission = line();
    let mut solver = Scripted::default();
    solver.routing.push_back(routes(vec![route("b", &[], &[("l1", &["t"])])], 1.0, true));
    let out = plan(&mission, config(Engine::Auto), solver);
    let planned = out.planned.unwrap();
    assert!(planned.proven_optimal());
    assert_eq!((planned.engine, planned.travel), (Engine::Cpsat, 1.0));
    // p_succ mode: the fine budget, rounded down, is the first and only ask.
    let units = super::super::routing::FINE_UNITS;
    assert_eq!(out.asked, [(Engine::Cpsat, format!("routing Some({units}) forbid 0 distinct ends false"))]);
    planned.plan.replay(&mission).unwrap();
}

#[test]
fn cpsat_routes_below_p_succ_are_asked_again_rounded_up() {
    let mission = line();
    let mut solver = Scripted::default();
    solver.routing.push_back(routes(vec![route("a", &[], &[("l1", &["t"])])], 1.0, true));
    solver.routing.push_back(routes(vec![route("b", &[], &[("l1", &["t"])])], 1.0, true));
    let planned = plan(&mission, config(Engine::Cpsat), solver).planned.unwrap();
    assert_eq!(planned.plan.actions[0].agent, "b");
    assert!(matches!(planned.solves[1].constraint, Constraint::RiskUnits(Units { rounding: Rounding::Up, .. })));
    assert!(planned.proven_optimal());
}

/// The corridor with a pocket: the harvester's route to c3 and the sprayer staying on c2 (travel 2).
fn corridor_routes() -> Result<Routes> {
    routes(vec![route("harvester", &[], &[("c3", &["harvest_c3"])]), route("sprayer", &["spray_c2"], &[])], 2.0, true)
}

#[test]
fn occupancy_that_costs_travel_is_proven_when_every_relaxed_optimum_was_tried() {
    let mission = fixture("corridor-pocket");
    // The relaxed routes again with distinct ends (the sprayer stays on c2, the harvester ends on c3),
    // then no other optimum of those nor of the relaxation: every plan of travel 2 would do these
    // routes, which no order of moves does, so the plan with the sprayer stepping aside (3) is proven
    // least travel, and SymK is not asked.
    let mut solver = Scripted::default();
    let none = || Err(Error::Unsolvable { reason: "no other optimum".into() });
    solver.routing.extend([corridor_routes(), corridor_routes(), none(), none()]);
    let out = plan(&mission, config(Engine::Cpsat), solver);
    let planned = out.planned.unwrap();
    planned.plan.replay(&mission).unwrap();
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (3.0, 3.0, true));
    // Asked: the relaxation, distinct ends, another optimum of those (their arcs forbidden), another of
    // the relaxation (its first routes forbidden too).
    let asked: Vec<&str> = out.asked.iter().map(|(_, a)| a.as_str()).collect();
    assert_eq!(asked.len(), 4, "{asked:?}");
    assert!(asked[0].ends_with("forbid 0 distinct ends false"), "{asked:?}");
    assert!(asked[1].ends_with("forbid 0 distinct ends true"), "{asked:?}");
    assert!(asked[2].ends_with("forbid 1 distinct ends true"), "{asked:?}");
    assert!(asked[3].ends_with("forbid 2 distinct ends false"), "{asked:?}");
    assert!(matches!(planned.solves[1].constraint, Constraint::DistinctEnds(_)));
}

#[test]
fn another_optimum_found_within_a_proven_optimum_is_proven_and_within_an_unproven_one_is_not() {
    let mission = fixture("corridor-pocket");
    let none = || Err(Error::Unsolvable { reason: "no other optimum".into() });
    // CP-SAT stops at the first solution within the travel asked for, so it answers FEASIBLE.
    let stopped_early = || corridor_routes().map(|r| Routes { optimal: false, ..r });
    let mut solver = Scripted::default();
    solver.routing.extend([corridor_routes(), corridor_routes(), stopped_early(), none(), none()]);
    let planned = plan(&mission, config(Engine::Cpsat), solver).planned.unwrap();
    assert!(matches!(planned.solves[2].constraint, Constraint::OtherOptimum(_)));
    assert!(planned.solves[2].proven_optimal, "within the relaxation's proven optimum");
    // The relaxation itself timed out with its routes unproven: what is found within them is not proven.
    let mut solver = Scripted::default();
    solver.routing.extend([stopped_early(), corridor_routes(), stopped_early(), none()]);
    let planned = plan(&mission, config(Engine::Cpsat), solver).planned.unwrap();
    assert!(matches!(planned.solves[2].constraint, Constraint::OtherOptimum(_)));
    assert!(!planned.solves[2].proven_optimal, "within an unproven travel");
}

#[test]
fn occupancy_that_costs_travel_falls_back_to_symk_with_the_relaxed_optimum_as_bound() {
    let mission = fixture("corridor-pocket");
    // The search for other optima times out, so not every relaxed optimum was tried: SymK is asked, and
    // times out too; the plan with the sprayer stepping aside stands, with the relaxed optimum as its
    // bound (gap 1).
    let mut solver = Scripted::default();
    let late = || Err(Error::Timeout { what: "the planner cpsat".into(), seconds: 1.0 });
    solver.routing.extend([corridor_routes(), corridor_routes(), late()]);
    solver.pddl.push_back(Err(Error::Timeout { what: "the planner symk-opt".into(), seconds: 1.0 }));
    let out = plan(&mission, config(Engine::Cpsat), solver);
    let planned = out.planned.unwrap();
    planned.plan.replay(&mission).unwrap();
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (3.0, 2.0, false));
    assert_eq!(out.asked[3].0, Engine::SymkOpt);
}

#[test]
fn a_blocked_corridor_is_unsolvable_with_the_reason() {
    let mission = fixture("corridor-closed");
    let mut solver = Scripted::default();
    solver.routing.extend([
        corridor_routes(),
        Err(Error::Unsolvable { reason: "no routes with distinct ends".into() }),
        Err(Error::Unsolvable { reason: "no other optimum".into() }),
    ]);
    solver.pddl.push_back(Err(Error::Unsolvable { reason: "symk-opt proved the problem unsolvable in 0.5 s".into() }));
    let e = plan(&mission, config(Engine::Cpsat), solver).planned.err().unwrap();
    assert_eq!(e.exit_code(), exit::UNSOLVABLE);
    assert_eq!(
        e.to_string(),
        "the planner found no plan: without the one-agent-per-location rule the least travel would be 2; with it \
         there is no plan: \"c2\" is held by \"sprayer\" on \"harvester\"'s only way to \"c3\" (symk-opt proved the \
         problem unsolvable in 0.5 s)"
    );
}
