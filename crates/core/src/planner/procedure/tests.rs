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
        let asked = format!("routing {:?} forbid {}", r.risk_budget, r.forbid.len());
        self.asked.push((Engine::Cpsat, asked));
        self.routing.pop_front().expect("a scripted routing answer").map(|routes| super::super::Routed {
            routes: Routes { arcs: arcs(problem, &routes.routes), ..routes },
            solve_seconds: 0.01,
            overhead_seconds: 0.0,
            engine_peak_kb: 0,
        })
    }

    fn take_log(&mut self) -> String {
        "scripted log\n".into()
    }
}

/// The arcs of routes in the problem's numbers, as the engine's reply has them.
fn arcs(problem: &RoutingProblem, routes: &[Route]) -> Vec<(usize, usize, usize)> {
    let node = |l: &str| problem.nodes.iter().position(|n| n == l).unwrap();
    let mut arcs = Vec::new();
    for r in routes.iter().filter(|r| !r.stops.is_empty()) {
        let g = problem.groups.iter().position(|members| members.contains(&r.agent)).unwrap();
        let start = problem.request.groups[g].start;
        let mut from = start;
        for (l, _) in &r.stops {
            arcs.push((g, from, node(l)));
            from = node(l);
        }
        arcs.push((g, from, start));
    }
    arcs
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

/// A fixture's JSON, to change before parsing.
fn fixture_json(name: &str) -> serde_json::Value {
    crate::testing::json(&format!("tests/fixtures/{name}.json"))
}

fn fixture(name: &str) -> Mission {
    crate::testing::fixture(name)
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

/// Routes of a mission with unit distances (a unit of travel is one unit of the problem).
fn routes(routes: Vec<Route>, travel: u64, optimal: bool) -> Result<Routes> {
    let t = travel as f64;
    Ok(Routes { routes, units: travel, bound_units: travel, travel: t, bound: t, optimal, arcs: vec![(0, 0, 1)] })
}

struct Outcome {
    planned: Result<KeptPlan>,
    asked: Vec<(Engine, String)>,
    log: Option<String>,
}

fn plan(mission: &Mission, config: PlannerConfig, mut solver: Scripted) -> Outcome {
    let (planned, log) =
        plan_mission(mission, &config, &mut solver, &mut Stages::new(Default::default(), crate::clock::still()));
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
fn unsolvable_and_engine_errors_keep_their_exit_codes_and_the_log_and_a_time_out_keeps_the_greedy_plan() {
    let mission = line();
    for (answer, code) in [
        (Error::Unsolvable { reason: "proved".into() }, exit::UNSOLVABLE),
        (Error::Planner("crashed".into()), exit::TOOL_FAILED),
    ] {
        let mut solver = Scripted::default();
        solver.routing.push_back(Err(answer));
        let out = plan(&mission, config(Engine::Cpsat), solver);
        assert_eq!(out.planned.err().unwrap().exit_code(), code);
        assert_eq!(out.log.as_deref(), Some("scripted log\n"));
    }
    // CP-SAT found nothing in its time: the greedy routes' plan stands, here proven by bound.rs (t's
    // location must be entered, at 1).
    let mut solver = Scripted::default();
    solver.routing.push_back(late());
    let out = plan(&mission, config(Engine::Cpsat), solver);
    let planned = out.planned.unwrap();
    assert_eq!((planned.travel, planned.proven_optimal()), (1.0, true));
    assert_eq!(planned.solves[0].outcome, SolveOutcome::TimedOut);
}

#[test]
fn cpsat_routes_realised_at_the_relaxed_optimum_are_proven() {
    let mission = line();
    let mut solver = Scripted::default();
    solver.routing.push_back(routes(vec![route("b", &[], &[("l1", &["t"])])], 1, true));
    let out = plan(&mission, config(Engine::Auto), solver);
    let planned = out.planned.unwrap();
    assert!(planned.proven_optimal());
    assert_eq!((planned.engine, planned.travel), (Engine::Cpsat, 1.0));
    // p_succ mode: the fine budget, rounded down, is the first and only ask.
    let units = super::super::routing::FINE_UNITS;
    assert_eq!(out.asked, [(Engine::Cpsat, format!("routing Some({units}) forbid 0"))]);
    assert_eq!(planned.realisations.len(), 1);
    assert_eq!(planned.realisations[0].settled, Settled::NotNeeded);
    planned.plan.replay(&mission).unwrap();
}

#[test]
fn cpsat_routes_below_p_succ_are_asked_again_rounded_up_and_no_allocation_of_their_visits_counts() {
    // The line with b one location further (l3): a's plan travels 1 but misses p_succ, b's travels 2.
    let mut spec: serde_json::Value = serde_json::from_str(&serde_json::to_string(&line().to_spec()).unwrap()).unwrap();
    spec["locations"].as_array_mut().unwrap().push(serde_json::json!({"id": "l3"}));
    spec["paths"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"start_location": "l2", "end_location": "l3", "distance": 1}));
    spec["agents"][1]["initial_location"] = serde_json::json!("l3");
    let mission = Mission::parse("line3", &spec.to_string()).unwrap();
    let mut solver = Scripted::default();
    // The relaxation (its budget rounded down) gives a's routes; the conservative budget b's; then no
    // routing is left.
    solver.routing.push_back(routes(vec![route("a", &[], &[("l1", &["t"])])], 1, true));
    solver.routing.push_back(routes(vec![route("b", &[], &[("l1", &["t"])])], 2, true));
    solver.routing.push_back(none());
    let planned = plan(&mission, config(Engine::Cpsat), solver).planned.unwrap();
    assert_eq!(planned.plan.actions[0].agent, "b");
    assert!(matches!(planned.solves[1].constraint, Constraint::RiskUnits(Units { rounding: Rounding::Up, .. })));
    // a's routes bring only a to t, which no allocation can make reach p_succ: they are no plan's
    // routes and do not lower the bound, so b's plan (2) is proven.
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (2.0, 2.0, true));
    // Only the greedy routes (b's) were realised.
    assert_eq!(planned.realisations.len(), 1);
    assert_eq!(planned.realisations[0].solve, None);
}

/// The corridor with a pocket: the harvester's route to c3 and the sprayer staying on c2 (travel 2).
fn corridor_routes() -> Result<Routes> {
    routes(vec![route("harvester", &[], &[("c3", &["harvest_c3"])]), route("sprayer", &["spray_c2"], &[])], 2, true)
}

fn none() -> Result<Routes> {
    Err(Error::Unsolvable { reason: "no routing left".into() })
}

fn late() -> Result<Routes> {
    Err(Error::Timeout { what: "the planner cpsat".into(), seconds: 1.0 })
}

/// What each solve asked: its forbidden routings.
fn asked(out: &Outcome) -> Vec<&str> {
    out.asked.iter().map(|(_, a)| a.split_once(") ").map_or(a.as_str(), |(_, rest)| rest)).collect()
}

#[test]
fn occupancy_that_costs_travel_is_proven_when_every_routing_was_tried() {
    let mission = fixture("corridor-pocket");
    // The relaxed routes, then no routing left: every plan's routes are the routing tried, which the
    // search proved takes 3, so the plan with the sprayer stepping aside (3) is proven least travel,
    // and SymK is not asked.
    let mut solver = Scripted::default();
    solver.routing.extend([corridor_routes(), none()]);
    let out = plan(&mission, config(Engine::Cpsat), solver);
    assert_eq!(asked(&out), ["forbid 0", "forbid 1"]);
    let planned = out.planned.unwrap();
    planned.plan.replay(&mission).unwrap();
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (3.0, 3.0, true));
    assert!(matches!(planned.solves[1].constraint, Constraint::OtherRouting { tried: 1, .. }));
    // The proof's evidence is recorded: the infeasible answer, and each routing's least travel.
    assert_eq!(planned.solves[1].outcome, SolveOutcome::Infeasible);
    assert_eq!(planned.enumerated_to, None, "every routing was tried");
    assert!(planned.realisations.iter().all(|r| r.least == Some(3.0) && r.settled == Settled::Exhausted));
}

#[test]
fn a_step_aside_of_distance_zero_is_no_proof_of_more_travel() {
    // The corridor's pocket at distance 0: the sprayer steps aside for free, so the relaxed optimum (2)
    // is realised and proven; a proof that assumed each extra move costs a unit would claim 3.
    let mut spec = fixture_json("corridor-pocket");
    spec["paths"][2]["distance"] = serde_json::json!(0);
    let mission = Mission::parse("pocket0", &spec.to_string()).unwrap();
    let mut solver = Scripted::default();
    solver.routing.extend([corridor_routes()]);
    let planned = plan(&mission, config(Engine::Cpsat), solver).planned.unwrap();
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (2.0, 2.0, true));
}

#[test]
fn a_routing_answer_not_proven_optimal_proves_only_its_bound() {
    let mission = fixture("corridor-pocket");
    // CP-SAT stopped with travel 2 and a bound of 1: every routing travels 1 at least, nothing more,
    // and without the relaxation's optimum no enumeration can raise that in time; SymK times out: the
    // plan keeps its gap.
    let unproven = || corridor_routes().map(|r| Routes { optimal: false, bound_units: 1, bound: 1.0, ..r });
    let mut solver = Scripted::default();
    solver.routing.extend([unproven()]);
    solver.pddl.push_back(Err(Error::Timeout { what: "the planner symk-opt".into(), seconds: 1.0 }));
    let out = plan(&mission, config(Engine::Cpsat), solver);
    let planned = out.planned.unwrap();
    // bound.rs: the harvester must travel 2 to c3.
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (3.0, 2.0, false));
    let outcomes: Vec<SolveOutcome> = planned.solves.iter().map(|s| s.outcome).collect();
    use SolveOutcome::*;
    assert_eq!(outcomes, [Solved, TimedOut]);
    assert_eq!(planned.solves[1].engine, Engine::SymkOpt);
    assert!(planned.solves[1].reason.as_deref().unwrap().starts_with("to close the gap"), "{:?}", planned.solves[1]);
}

#[test]
fn occupancy_that_costs_travel_falls_back_to_symk_with_the_relaxed_optimum_as_bound() {
    let mission = fixture("corridor-pocket");
    // The search for other routings times out, so not every routing was tried: SymK is asked, and
    // times out too; the plan with the sprayer stepping aside stands, with the relaxed optimum as its
    // bound (gap 1).
    let mut solver = Scripted::default();
    solver.routing.extend([corridor_routes(), late()]);
    solver.pddl.push_back(Err(Error::Timeout { what: "the planner symk-opt".into(), seconds: 1.0 }));
    let out = plan(&mission, config(Engine::Cpsat), solver);
    let planned = out.planned.unwrap();
    planned.plan.replay(&mission).unwrap();
    assert_eq!((planned.travel, planned.lower_bound, planned.proven_optimal()), (3.0, 2.0, false));
    assert_eq!(out.asked[2].0, Engine::SymkOpt);
}

#[test]
fn a_blocked_corridor_is_proven_unsolvable_by_its_routings_alone() {
    let mission = fixture("corridor-closed");
    let mut solver = Scripted::default();
    solver.routing.extend([corridor_routes(), none()]);
    let e = plan(&mission, config(Engine::Cpsat), solver).planned.err().unwrap();
    assert_eq!(e.exit_code(), exit::UNSOLVABLE);
    assert_eq!(
        e.to_string(),
        "the planner found no plan: without the one-agent-per-location rule the least travel would be 2; with it \
         there is no plan, as no plan does the relaxation's only routing: \"c2\" is held by \"sprayer\" on \
         \"harvester\"'s only way to \"c3\", and no order of moves, detours and step-asides does these routes"
    );
}

#[test]
fn routings_that_cannot_be_realised_on_a_large_mission_give_up_with_exit_4_not_6() {
    // The closed corridor's routings with more than 12 tasks: none realised, the enumeration stopped by
    // time, so nothing is proven either way.
    let mut spec = fixture_json("corridor-closed");
    let instances = spec["tasks"][1]["instances"].as_array_mut().unwrap();
    for i in 0..12 {
        instances.push(serde_json::json!({"id": format!("spray_more{i}"), "location": "c2"}));
    }
    let mission = Mission::parse("closed13", &spec.to_string()).unwrap();
    let mut more = route("sprayer", &["spray_c2"], &[]);
    more.at_start.extend((0..12).map(|i| format!("spray_more{i}")));
    let mut solver = Scripted::default();
    solver.routing.extend([routes(vec![route("harvester", &[], &[("c3", &["harvest_c3"])]), more], 2, true), late()]);
    let e = plan(&mission, config(Engine::Cpsat), solver).planned.err().unwrap();
    assert_eq!(e.exit_code(), exit::TIMEOUT, "{e}");
    assert!(e.to_string().contains("none of the 1 routings tried could be realised"), "{e}");
}
