//! S2's makespan objective against an independent optimum: a brute force over every allocation and
//! every agent's order of visits, without occupancy, in the mission's own times (speeds, durations),
//! which no plan can finish before. The plan is a schedule of its own (replayed, its makespan the
//! schedule's), its bound is never above the brute force's optimum (shared starts, zero distances and
//! a one-exit start included), and where the agents do not meet the plan reaches that optimum.

use orchestrate::mission::{Mission, Objective};
use orchestrate::plan::schedule::Schedule;
use orchestrate::planner::{Engine, KeptPlan, PlannerConfig, plan_mission};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;

fn planned(mission: &Mission, planner: &mut PlannerWorker) -> KeptPlan {
    let config =
        PlannerConfig { engine: Engine::Cpsat, objective: Some(Objective::Makespan), ..PlannerConfig::default() };
    let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
    plan_mission(mission, &config, planner, stages).0.unwrap_or_else(|e| panic!("{}: {e}", mission.name))
}

/// Floyd-Warshall in `agent`'s time: each path its distance over the agent's speed, else one unit.
fn times(mission: &Mission, agent: &str) -> Vec<Vec<f64>> {
    let n = mission.locations.len();
    let at = |id: &str| mission.locations.iter().position(|l| l == id).unwrap();
    let speed = mission.agents.iter().find(|a| a.id == agent).unwrap().speed;
    let mut d = vec![vec![f64::INFINITY; n]; n];
    for (i, row) in d.iter_mut().enumerate() {
        row[i] = 0.0;
    }
    for p in &mission.paths {
        let t = speed.map_or(1.0, |s| p.distance / s);
        let (a, b) = (at(&p.from), at(&p.to));
        d[a][b] = d[a][b].min(t);
        d[b][a] = d[b][a].min(t);
    }
    for k in 0..n {
        for a in 0..n {
            for b in 0..n {
                d[a][b] = d[a][b].min(d[a][k] + d[k][b]);
            }
        }
    }
    d
}

/// The least time `agent` takes to do `tasks`: those on its start first, then each other location
/// once, in the best order, doing its tasks there.
fn agent_time(mission: &Mission, d: &[Vec<f64>], agent: &str, tasks: &[usize]) -> f64 {
    let at = |id: &str| mission.locations.iter().position(|l| l == id).unwrap();
    let start = at(&mission.agents.iter().find(|a| a.id == agent).unwrap().location);
    let work: f64 = tasks.iter().map(|&t| mission.attempt_time(agent, &mission.tasks[t].id)).sum();
    let mut stops: Vec<usize> = tasks.iter().map(|&t| at(&mission.tasks[t].location)).filter(|&l| l != start).collect();
    stops.sort_unstable();
    stops.dedup();
    fn go(d: &[Vec<f64>], here: usize, left: &mut Vec<usize>) -> f64 {
        let mut best = if left.is_empty() { 0.0 } else { f64::INFINITY };
        for i in 0..left.len() {
            let next = left.remove(i);
            best = best.min(d[here][next] + go(d, next, left));
            left.insert(i, next);
        }
        best
    }
    work + go(d, start, &mut stops)
}

/// The least makespan without occupancy over every allocation that gamma admits and that reaches
/// p_succ at its largest bounds; tasks on a start that several agents share may be shared by them.
fn brute_force(mission: &Mission) -> f64 {
    let d: Vec<Vec<Vec<f64>>> = mission.agents.iter().map(|a| times(mission, &a.id)).collect();
    let options: Vec<Vec<usize>> = mission
        .tasks
        .iter()
        .map(|t| (0..mission.agents.len()).filter(|&a| mission.can_allocate(&mission.agents[a].id, &t.id)).collect())
        .collect();
    let mut choice = vec![0; options.len()];
    let mut best = f64::INFINITY;
    loop {
        let agents: Vec<&str> = choice.iter().zip(&options).map(|(&c, o)| mission.agents[o[c]].id.as_str()).collect();
        let p: f64 = agents
            .iter()
            .zip(&mission.tasks)
            .map(|(a, t)| orchestrate::mission::psucc::best_factor(mission, a, &t.id))
            .product();
        if p >= mission.requirements.mission_probability_of_success {
            let makespan = (0..mission.agents.len())
                .map(|a| {
                    let own: Vec<usize> = (0..agents.len()).filter(|&t| agents[t] == mission.agents[a].id).collect();
                    agent_time(mission, &d[a], &mission.agents[a].id, &own)
                })
                .fold(0.0, f64::max);
            best = best.min(makespan);
        }
        if !crate::common::next_choice(&mut choice, |t| options[t].len()) {
            return best;
        }
    }
}

/// Two corridors from two starts joined at their starts: the fast robot (speed 2) on the left, the
/// slow worker (speed 1) on the right, with durations of their own.
const APART: &str = r#"{"locations": [{"id": "a0"}, {"id": "a1"}, {"id": "a2"}, {"id": "b0"}, {"id": "b1"}, {"id": "b2"}],
    "paths": [{"start_location": "a0", "end_location": "a1", "distance": 4},
              {"start_location": "a1", "end_location": "a2", "distance": 2},
              {"start_location": "a0", "end_location": "b0", "distance": 6},
              {"start_location": "b0", "end_location": "b1", "distance": 1.5},
              {"start_location": "b1", "end_location": "b2", "distance": 2.5}],
    "tasks": [{"id": "t", "duration": 2, "instances": [{"id": "x1", "location": "a1"}, {"id": "x2", "location": "a2"},
                                                        {"id": "y1", "location": "b1"}, {"id": "y2", "location": "b2"},
                                                        {"id": "z", "location": "b0"}]}],
    "agents": [{"id": "r", "initial_location": "a0", "speed": 2, "tasks": [{"type": "t", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 2, "duration": 0.5}]},
               {"id": "w", "initial_location": "b0", "speed": 1, "tasks": [{"type": "t", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 2}]}],
    "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}}"#;

#[test]
#[ignore = "heavy: CP-SAT's makespan on a timed mission and 10 generated ones, against a brute force (~10 s)"]
fn the_makespan_objective_is_a_real_schedule_and_its_bound_never_exceeds_the_brute_forces_optimum() {
    let mut planner = PlannerWorker::new();
    let mut missions = vec![Mission::parse("apart", APART).unwrap()];
    for seed in 1..=10u64 {
        let g = orchestrate::generate::Generation {
            tasks: 5 + (seed as usize % 3),
            agents: 2 + (seed as usize % 2),
            width: 3,
            height: 2 + (seed as usize % 2),
            // Odd seeds share l1 (a corner with two exits), even ones start apart; every third has
            // paths of distance 0.
            apart: seed % 2 == 0,
            max_distance: 1 + (seed % 3) as u32,
            seed,
            ..Default::default()
        };
        let mut spec = orchestrate::generate::generate(&g).unwrap();
        let best = orchestrate::mission::psucc::best_reachable(&Mission::from_spec("b", &spec).unwrap()).probability;
        spec.constraints.mission_probability_of_success = best * 0.9;
        if seed % 3 == 0 {
            for p in &mut spec.paths {
                p.distance = 0.0;
            }
        }
        // Speeds where distances count (a zero-distance move then takes no time at all).
        for (i, a) in spec.agents.iter_mut().enumerate() {
            a.speed = (seed % 2 == 1 || seed % 3 == 0).then_some(1.0 + i as f64 * 0.5);
        }
        missions.push(Mission::from_spec(&format!("generated-{seed}"), &spec).unwrap());
    }
    for mission in &missions {
        let optimum = brute_force(mission);
        let kept = planned(mission, &mut planner);
        let r = kept.record();
        kept.plan.replay(mission).unwrap();
        let makespan = Schedule::nominal(mission, &kept.plan).makespan;
        assert!(
            (kept.value - makespan).abs() < 1e-9,
            "{}: value {} is not the schedule's {makespan}",
            mission.name,
            kept.value
        );
        // No plan finishes before the relaxation's optimum, and the bound is never above it.
        assert!(makespan >= optimum - 1e-9, "{}: {makespan} beats the brute force's {optimum}", mission.name);
        assert!(
            r.lower_bound <= optimum + 1e-6,
            "{}: bound {} above the optimum {optimum}",
            mission.name,
            r.lower_bound
        );
        if r.proven_optimal {
            assert!((makespan - optimum).abs() < 1e-6, "{}: proven {makespan}, optimum {optimum}", mission.name);
        }
        eprintln!("{}: makespan {makespan}, bound {}, brute force {optimum}", mission.name, r.lower_bound);
    }
    // Apart, the agents never meet: the plan finishes at the optimum, and says so.
    let apart = planned(&missions[0], &mut planner);
    let optimum = brute_force(&missions[0]);
    assert!((apart.value - optimum).abs() < 1e-9, "apart: {} against {optimum}", apart.value);
}

/// The vineyard with a deadline on its nominal makespan.
fn vineyard_by(deadline: f64) -> Mission {
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(crate::common::spec("vineyard")).unwrap()).unwrap();
    spec["constraints"]["deadline"] = serde_json::json!(deadline);
    Mission::parse("vineyard", &spec.to_string()).unwrap()
}

fn planned_travel(mission: &Mission, planner: &mut PlannerWorker) -> orchestrate::Result<KeptPlan> {
    let config = PlannerConfig { engine: Engine::Cpsat, ..PlannerConfig::default() };
    let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
    plan_mission(mission, &config, planner, stages).0
}

#[test]
#[ignore = "heavy: CP-SAT on the vineyard with three deadlines (~5 s)"]
fn a_deadline_that_binds_is_met_and_one_that_cannot_be_is_refused_with_its_reason() {
    let mut planner = PlannerWorker::new();
    let free = planned_travel(&crate::common::mission("vineyard"), &mut planner).unwrap();
    let unhurried = Schedule::nominal(&crate::common::mission("vineyard"), &free.plan).makespan;
    assert!(unhurried > 8.0, "the least travel's plan finishes at {unhurried}");
    // By 8: another plan, travelling more (the least travel is 8) and finishing in time.
    let mission = vineyard_by(8.0);
    let kept = planned_travel(&mission, &mut planner).unwrap();
    kept.plan.replay(&mission).unwrap();
    let makespan = Schedule::nominal(&mission, &kept.plan).makespan;
    assert!(makespan <= 8.0 && kept.travel > free.travel, "makespan {makespan}, travel {}", kept.travel);
    // By 3: some task cannot be done so soon by any agent that may do it (Floyd-Warshall's moves
    // from the start and its attempt): refused before any search, naming the deadline.
    let late = vineyard_by(3.0);
    let at = |id: &str| late.locations.iter().position(|l| l == id).unwrap();
    let soonest = late
        .tasks
        .iter()
        .map(|t| {
            late.agents
                .iter()
                .filter(|a| late.can_allocate(&a.id, &t.id))
                .map(|a| times(&late, &a.id)[at(&a.location)][at(&t.location)] + late.attempt_time(&a.id, &t.id))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(soonest > 3.0, "{soonest}");
    match planned_travel(&late, &mut planner) {
        Err(orchestrate::Error::Unsolvable { reason }) => {
            let says = format!("no plan finishes by the deadline 3: none can before {soonest}");
            assert!(reason.contains(&says), "{reason}")
        }
        other => panic!("{:?}", other.map(|k| k.record())),
    }
    // By 7: the relaxation allows it, no realised plan meets it: gave up, never "unsolvable".
    match planned_travel(&vineyard_by(7.0), &mut planner) {
        Err(orchestrate::Error::GaveUp { reason, .. }) => {
            assert!(reason.contains("no plan found finishes by the deadline 7"), "{reason}")
        }
        other => panic!("{:?}", other.map(|k| k.record())),
    }
}

#[test]
#[ignore = "heavy: the vineyard's trade-off of cost and makespan, each allocation through S3-S4 (~10 s)"]
fn the_tradeoff_gives_non_dominated_allocations_each_replayed_and_verified() {
    use orchestrate::plan::Plan;
    use orchestrate::record::ParetoReport;
    use orchestrate::tradeoff::Tradeoff;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = crate::common::orchestrate(&[
        "run",
        "--spec",
        crate::common::spec("vineyard").to_str().unwrap(),
        "--objective",
        "cost,makespan",
        "--checker",
        "native",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", crate::common::stderr(&o));
    let t: Tradeoff = serde_json::from_str(&std::fs::read_to_string(out.join("tradeoff.json")).unwrap()).unwrap();
    assert!(t.allocations.len() >= 3, "{t:?}");
    for (i, a) in t.allocations.iter().enumerate() {
        let folder = out.join(&a.folder);
        let mission = Mission::parse("vineyard", &std::fs::read_to_string(folder.join("spec.json")).unwrap()).unwrap();
        assert_eq!(mission.requirements.deadline, a.deadline);
        let plan: Plan = serde_json::from_str(&std::fs::read_to_string(folder.join("plan.json")).unwrap()).unwrap();
        // The plan keeps every rule of its mission, its deadline included, and its numbers are its own.
        plan.replay(&mission).unwrap();
        let makespan = Schedule::nominal(&mission, &plan).makespan;
        let by_hand: f64 = plan.travel(&mission)
            + plan
                .tasks()
                .map(|(agent, task)| {
                    let c = mission.capability(agent, task).unwrap();
                    (0..=c.max_attempts).map(|k| c.cost * (1.0 - c.probability_of_success).powi(k as i32)).sum::<f64>()
                })
                .sum::<f64>();
        assert!((a.makespan.nominal - makespan).abs() < 1e-9 && (a.cost - by_hand).abs() < 1e-9, "{a:?}");
        // Verified: the deployed bounds' P and E are the closed form's, and reach p_succ.
        let report: ParetoReport =
            serde_json::from_str(&std::fs::read_to_string(folder.join("pareto.json")).unwrap()).unwrap();
        let deployed = &report.solutions[report.deployed.unwrap()];
        let (p, e) = crate::common::closed_form(&mission, &plan, &deployed.max_attempts);
        assert!((deployed.probability_of_success - p).abs() < 1e-9 && (deployed.expected_cost - e).abs() < 1e-9);
        assert!(p >= mission.requirements.mission_probability_of_success);
        assert_eq!(deployed.makespan.unwrap(), a.makespan);
        // Sooner costs more: none beats another on both.
        if let Some(next) = t.allocations.get(i + 1) {
            assert!(next.makespan.nominal > a.makespan.nominal && next.cost < a.cost, "{a:?} then {next:?}");
        }
    }
    // The report: the front against makespan (each allocation's E at its nominal and worst-case
    // makespan) and a row per allocation linking to its run's report.
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains(&svg), "the page holds the figure");
    for a in &t.allocations {
        let e = a.expected_cost.unwrap();
        for m in [a.makespan.nominal, a.makespan.worst_case] {
            let point = format!("({m}, {e})</title>");
            assert!(svg.contains(&point), "{point} in {svg}");
        }
        assert!(html.contains(&format!("<a href=\"{0}/report.html\">{0}</a>", a.folder)));
        assert!(out.join(&a.folder).join("report.html").exists());
    }
}
