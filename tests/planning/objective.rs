//! S2's cost objective: travel plus each task's expected cost by its agent, against an independent
//! optimum (a brute force over allocations and orders without occupancy, and symk-opt's least travel
//! of each allocation that could beat cpsat's plan), and the ward where the nurse's shorter route
//! loses to the robot's cheaper deliveries.

use crate::common;
use orchestrate::mission::{Mission, Objective};
use orchestrate::planner::{Engine, KeptPlan, PlannerConfig, plan_mission};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;
use std::collections::HashMap;

fn planned(mission: &Mission, objective: Objective, planner: &mut PlannerWorker) -> KeptPlan {
    let config = PlannerConfig { engine: Engine::Cpsat, objective: Some(objective), ..PlannerConfig::default() };
    let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
    plan_mission(mission, &config, planner, stages).0.unwrap_or_else(|e| panic!("{}: {e}", mission.name))
}

/// The expected cost of a task's attempts and give-up with `n` attempts at most, summed term by term.
fn expected(p: f64, cost: f64, n: u32) -> f64 {
    (0..=n).map(|k| cost * (1.0 - p).powi(k as i32)).sum()
}

/// Floyd-Warshall over the roadmap (paths both ways).
fn distances(mission: &Mission) -> HashMap<(String, String), f64> {
    let l = &mission.locations;
    let mut d: HashMap<(String, String), f64> = HashMap::new();
    for a in l {
        for b in l {
            d.insert((a.clone(), b.clone()), if a == b { 0.0 } else { f64::INFINITY });
        }
    }
    for p in &mission.paths {
        for (a, b) in [(&p.from, &p.to), (&p.to, &p.from)] {
            let e = d.get_mut(&(a.clone(), b.clone())).unwrap();
            *e = e.min(p.distance);
        }
    }
    for k in l {
        for a in l {
            for b in l {
                let via = d[&(a.clone(), k.clone())] + d[&(k.clone(), b.clone())];
                if via < d[&(a.clone(), b.clone())] {
                    d.insert((a.clone(), b.clone()), via);
                }
            }
        }
    }
    d
}

/// The least open route from `start` over `stops` (each visited once, in any order).
fn least_route(d: &HashMap<(String, String), f64>, start: &str, stops: &[String]) -> f64 {
    fn go(d: &HashMap<(String, String), f64>, here: &str, left: &mut Vec<String>) -> f64 {
        if left.is_empty() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for i in 0..left.len() {
            let next = left.remove(i);
            best = best.min(d[&(here.to_string(), next.clone())] + go(d, &next, left));
            left.insert(i, next);
        }
        best
    }
    go(d, start, &mut stops.to_vec())
}

/// Every allocation that gamma admits, that reaches p_succ at its largest bounds and keeps every
/// agent within its max_work, with its
/// assignments' expected cost and its least travel without occupancy (each agent on its best open
/// route): a lower bound on the travel of every plan of it.
fn allocations(mission: &Mission) -> Vec<(Vec<String>, f64, f64)> {
    let d = distances(mission);
    let options: Vec<Vec<(&str, f64, f64)>> = mission
        .tasks
        .iter()
        .map(|t| {
            mission
                .agents
                .iter()
                .filter(|a| mission.can_allocate(&a.id, &t.id))
                .map(|a| {
                    let c = mission.capability(&a.id, &t.id).unwrap();
                    let p = c.probability_of_success;
                    (a.id.as_str(), expected(p, c.cost, c.max_attempts), 1.0 - (1.0 - p).powi(c.max_attempts as i32))
                })
                .collect()
        })
        .collect();
    let mut all = Vec::new();
    let mut choice = vec![0usize; options.len()];
    loop {
        let (mut assigned, mut p) = (0.0, 1.0);
        let mut stops: HashMap<&str, Vec<String>> = HashMap::new();
        for (t, &k) in choice.iter().enumerate() {
            let (agent, cost, success) = options[t][k];
            assigned += cost;
            p *= success;
            let at = &mission.tasks[t].location;
            let list = stops.entry(agent).or_default();
            if !list.contains(at) && mission.agent(agent).unwrap().location != *at {
                list.push(at.clone());
            }
        }
        let pairs = choice.iter().enumerate().map(|(t, &k)| (options[t][k].0, mission.tasks[t].id.as_str()));
        if p >= mission.requirements.mission_probability_of_success && mission.over_work(pairs).is_none() {
            let travel: f64 = stops.iter().map(|(a, s)| least_route(&d, &mission.agent(a).unwrap().location, s)).sum();
            let agents = choice.iter().enumerate().map(|(t, &k)| options[t][k].0.to_string()).collect();
            all.push((agents, assigned, travel));
        }
        if !common::next_choice(&mut choice, |t| options[t].len()) {
            return all;
        }
    }
}

/// The mission with the allocation fixed: each task its own type, which only its agent can do.
fn fixed(mission: &Mission, agents: &[String]) -> Mission {
    let mut spec = serde_json::to_value(mission.to_spec()).unwrap();
    let capability = |a: &str, t: &str| mission.capability(a, t).unwrap();
    spec["tasks"] = mission
        .tasks
        .iter()
        .map(|t| serde_json::json!({"id": t.id, "instances": [{"id": t.id, "location": t.location}]}))
        .collect();
    for (i, a) in mission.agents.iter().enumerate() {
        // The allocation meets the limits: symk-opt, which takes none, plans it.
        spec["agents"][i].as_object_mut().unwrap().remove("max_work");
        spec["agents"][i]["tasks"] = mission
            .tasks
            .iter()
            .zip(agents)
            .filter(|(_, by)| **by == a.id)
            .map(|(t, _)| {
                let c = capability(&a.id, &t.id);
                serde_json::json!({"type": t.id, "probability_of_success": c.probability_of_success,
                                   "cost": c.cost, "number_of_retries": c.max_attempts})
            })
            .collect();
    }
    spec.as_object_mut().unwrap().remove("objective");
    Mission::from_spec(&mission.name, &serde_json::from_value(spec).unwrap()).unwrap()
}

/// The least value of any plan, found without cpsat: over every allocation whose value without
/// occupancy is at most `ours` (no other can be below it), symk-opt's least travel of the mission with
/// that allocation fixed (an independent optimal search, occupancy included) plus its assignments.
/// Also the least value without occupancy, over every allocation.
fn least_value(mission: &Mission, ours: f64, planner: &mut PlannerWorker) -> (f64, f64) {
    let (mut least, mut relaxed_least) = (f64::INFINITY, f64::INFINITY);
    for (agents, assigned, relaxed) in allocations(mission) {
        relaxed_least = relaxed_least.min(relaxed + assigned);
        if relaxed + assigned > ours + 1e-6 {
            continue;
        }
        let config = PlannerConfig { engine: Engine::SymkOpt, ..PlannerConfig::default() };
        let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
        match plan_mission(&fixed(mission, &agents), &config, planner, stages).0 {
            Ok(symk) => {
                assert!(symk.proven_optimal(), "{}: symk-opt {:?}", mission.name, symk.record());
                least = least.min(symk.travel + assigned);
            }
            // Occupancy leaves this allocation without a plan.
            Err(orchestrate::Error::Unsolvable { .. }) => {}
            Err(e) => panic!("{}: symk-opt on {agents:?}: {e}", mission.name),
        }
    }
    (least, relaxed_least)
}

/// A plan's value summed by hand: its travel and, per task, the expected cost term by term.
fn value_by_hand(mission: &Mission, plan: &orchestrate::plan::Plan) -> f64 {
    let assigned: f64 = plan
        .tasks()
        .map(|(a, t)| {
            let c = mission.capability(a, t).unwrap();
            expected(c.probability_of_success, c.cost, c.max_attempts)
        })
        .sum();
    plan.travel(mission) + assigned
}

#[test]
#[ignore = "heavy: CP-SAT on the ward and on 8 of 14 generated missions (zero distances, a shared start), symk-opt on the allocations that could beat it (~20 s)"]
fn the_cost_objective_plans_the_least_travel_plus_expected_cost_that_a_brute_force_finds() {
    let mut planner = PlannerWorker::new();
    let mut missions = vec![common::mission("ward"), ward_with_limits(3.2, None).unwrap()];
    // The zero distances (13) and the shared start (14) in every run, half of the others by rotation.
    let rotation = common::rotation("objective");
    for seed in (1..=14u64).filter(|s| *s >= 13 || (s + rotation).is_multiple_of(2)) {
        let g = orchestrate::generate::Generation {
            tasks: 5 + (seed % 3) as usize,
            agents: 2 + (seed % 2) as usize,
            seed,
            width: 4,
            height: 3,
            apart: seed % 2 == 0,
            varied: true,
            max_distance: 3,
            ..Default::default()
        };
        let mut spec = orchestrate::generate::generate(&g).unwrap();
        // p_succ within reach (run stops before planning otherwise), and binding on some.
        let best = orchestrate::mission::psucc::best_reachable(&Mission::from_spec("b", &spec).unwrap()).probability;
        spec.constraints.mission_probability_of_success = best * if seed % 3 == 0 { 0.999 } else { 0.9 };
        // Where a proof's assumptions fail: paths of distance 0 (a free step aside), a shared start.
        if seed == 13 {
            spec.paths.iter_mut().step_by(2).for_each(|p| p.distance = 0.0);
        }
        if seed == 14 {
            spec.agents[1].initial_location = spec.agents[0].initial_location.clone();
        }
        // A work limit that binds: the first agent may take about a third of the tasks.
        if seed % 4 == 1 {
            let m = Mission::from_spec("w", &spec).unwrap();
            let most: f64 = m.tasks.iter().filter_map(|t| m.work(&m.agents[0].id, &t.id)).fold(0.0, f64::max);
            spec.agents[0].max_work = Some(most * g.tasks as f64 / 3.0);
        }
        missions.push(Mission::from_spec(&format!("g{seed}"), &spec).unwrap());
    }
    let mut proven = 0;
    for mission in &missions {
        let name = &mission.name;
        let kept = planned(mission, Objective::Cost, &mut planner);
        kept.plan.replay(mission).unwrap_or_else(|e| panic!("{name}: {e}"));
        orchestrate::assert_near!(kept.value, value_by_hand(mission, &kept.plan), 1e-9, "{name}");
        let (least, relaxed) = least_value(mission, kept.value, &mut planner);
        assert!(kept.value >= least - 1e-6, "{name}: value {} below the least {least}", kept.value);
        assert!(kept.lower_bound <= least + 1e-6, "{name}: bound {} above the least value {least}", kept.lower_bound);
        if kept.proven_optimal() {
            orchestrate::assert_near!(kept.value, least, 1e-6, "{name}: proven, but a plan has less");
            proven += 1;
        }
        // The ward's two robots cannot both end in room4: occupancy costs 0.5 above the relaxation.
        if name == "ward" {
            orchestrate::assert_near!(least - relaxed, 0.5, 1e-9, "{name}");
        }
    }
    assert!(proven >= missions.len() - 2, "proven on {proven} of {}", missions.len());
}

/// The ward with the courier's work limited (and the nurse's, where given); None where S0 refuses it.
fn ward_with_limits(courier: f64, nurse: Option<f64>) -> Option<Mission> {
    let mut spec: orchestrate::mission::Spec =
        serde_json::from_str(&std::fs::read_to_string(common::spec("ward")).unwrap()).unwrap();
    spec.agents[1].max_work = Some(courier);
    spec.agents[0].max_work = nurse;
    Mission::from_spec("ward-limited", &spec).ok()
}

#[test]
#[ignore = "heavy: CP-SAT on the ward with work limits (~2 s)"]
fn a_work_limit_that_binds_is_met_by_the_plan_and_one_that_cannot_be_met_is_proven_so() {
    let mut planner = PlannerWorker::new();
    // About three deliveries' work for the courier: the fourth goes to the nurse.
    let limited = ward_with_limits(3.2, None).unwrap();
    let kept = planned(&limited, Objective::Cost, &mut planner);
    kept.plan.replay(&limited).unwrap();
    let work = |agent: &str| {
        kept.plan.tasks().filter(|(a, _)| *a == agent).map(|(a, t)| limited.work(a, t).unwrap()).sum::<f64>()
    };
    assert!(work("courier") <= 3.2, "{}", work("courier"));
    assert_eq!(kept.plan.tasks().filter(|(a, _)| *a == "courier").count(), 3);
    assert_eq!(kept.plan.tasks().filter(|(a, _)| *a == "nurse").count(), 1);
    // One delivery's work for the courier, none for the nurse (hers is 4.0404): no plan, proven.
    let none = ward_with_limits(2.0, Some(4.0)).unwrap();
    let config = PlannerConfig { engine: Engine::Cpsat, ..PlannerConfig::default() };
    let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
    match plan_mission(&none, &config, &mut planner, stages).0 {
        Err(orchestrate::Error::Unsolvable { reason }) => {
            assert!(reason.contains("max_work (\"nurse\" 4, \"courier\" 2)"), "{reason}")
        }
        other => panic!("{:?}", other.map(|k| k.record())),
    }
    // The PDDL engines take no limits, and say which engine does.
    let config = PlannerConfig { engine: Engine::SymkOpt, ..PlannerConfig::default() };
    let e = plan_mission(&limited, &config, &mut planner, stages).0.unwrap_err();
    assert!(e.to_string().contains("max_work is planned by cpsat"), "{e}");
}

#[test]
#[ignore = "heavy: CP-SAT on the ward under both objectives (~2 s)"]
fn on_the_ward_no_delivery_is_left_to_the_nurse_that_a_robot_does_for_less() {
    let mut planner = PlannerWorker::new();
    let ward = common::mission("ward");
    let by_travel = planned(&ward, Objective::Travel, &mut planner);
    let by_cost = planned(&ward, Objective::Cost, &mut planner);
    let humans: Vec<&str> = ward.agents.iter().filter(|a| a.kind == "human").map(|a| a.id.as_str()).collect();
    let human_tasks = |k: &KeptPlan| k.plan.tasks().filter(|(a, _)| humans.contains(a)).count();
    // Least travel gives the nurse the deliveries (her way to the rooms is one unit shorter) ...
    assert!(human_tasks(&by_travel) > 0, "{:?}", by_travel.plan.tasks().collect::<Vec<_>>());
    // ... the cost objective gives each of them to a robot whose expected cost for it is lower.
    let cost = |a: &str, t: &str| {
        let c = ward.capability(a, t).unwrap();
        expected(c.probability_of_success, c.cost, c.max_attempts)
    };
    for (nurse, task) in by_travel.plan.tasks().filter(|(a, _)| humans.contains(a)) {
        let (robot, _) = by_cost.plan.tasks().find(|(_, t)| *t == task).unwrap();
        assert!(!humans.contains(&robot), "{task} stays with {robot}");
        assert!(cost(robot, task) < cost(nurse, task), "{task}: {robot} is not cheaper than {nurse}");
    }
    assert_eq!(human_tasks(&by_cost), 0);
    assert!(by_cost.proven_optimal() && by_travel.proven_optimal());
    // Each plan is the best by its own measure.
    assert!(by_cost.plan.travel(&ward) >= by_travel.travel - 1e-9);
    let (cost_plan, travel_plan) = (value_by_hand(&ward, &by_cost.plan), value_by_hand(&ward, &by_travel.plan));
    assert!(cost_plan < travel_plan - 1.0, "{cost_plan} against {travel_plan}");
}
