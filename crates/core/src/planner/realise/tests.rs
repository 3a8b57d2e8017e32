use super::*;
use crate::planner::routing::Route;
use std::collections::{BTreeMap, BinaryHeap};

/// A mission of one task type on the given roadmap; `paths` as (from, to, distance).
fn mission(
    locations: &[&str],
    paths: &[(&str, &str, f64)],
    tasks: &[(&str, &str)],
    agents: &[(&str, &str)],
) -> Mission {
    let spec = serde_json::json!({
        "locations": locations.iter().map(|l| serde_json::json!({"id": l})).collect::<Vec<_>>(),
        "paths": paths.iter().map(|(a, b, d)| serde_json::json!({"start_location": a, "end_location": b, "distance": d})).collect::<Vec<_>>(),
        "tasks": [{"id": "work", "instances": tasks.iter().map(|(t, l)| serde_json::json!({"id": t, "location": l})).collect::<Vec<_>>()}],
        "agents": agents.iter().map(|(a, l)| serde_json::json!({"id": a, "type": "robot", "initial_location": l,
            "tasks": [{"type": "work", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 1}]})).collect::<Vec<_>>(),
        "constraints": {"mission_probability_of_success": 0.1, "min_assignment_probability": 0.5}
    });
    Mission::parse("m", &spec.to_string()).unwrap()
}

/// A deadline that never passes: the tests bound the search by its states alone, so that their
/// results depend on nothing but the mission.
fn still_deadline() -> crate::clock::Deadline {
    crate::clock::Deadline::after(&crate::clock::still(), std::time::Duration::from_secs(1))
}

fn unit(paths: &[(&'static str, &'static str)]) -> Vec<(&'static str, &'static str, f64)> {
    paths.iter().map(|&(a, b)| (a, b, 1.0)).collect()
}

fn realised(mission: &Mission, routes: Vec<Route>) -> Realised {
    let routes = Routes { routes, units: 0, bound_units: 0, travel: 0.0, bound: 0.0, optimal: true, arcs: Vec::new() };
    let graph = Graph::new(mission);
    let r = realise(mission, &graph, &routes, Limits::until(still_deadline()));
    if let Ok(plan) = &r.plan {
        plan.replay(mission).unwrap_or_else(|e| panic!("{e}: {}", plan.to_text()));
        assert_eq!(graph.scaling.cost(plan.travel(mission)), r.travel.unwrap(), "{}", plan.to_text());
    }
    r
}

fn to(agent: &str, location: &str, task: &str) -> Route {
    Route { agent: agent.into(), at_start: Vec::new(), stops: vec![(location.into(), vec![task.into()])] }
}

fn stay(agent: &str, task: &str) -> Route {
    Route { agent: agent.into(), at_start: vec![task.into()], stops: Vec::new() }
}

/// The vineyard's 3x3 grid, l1..l9 column by column.
fn grid(tasks: &[(&str, &str)], agents: &[(&str, &str)]) -> Mission {
    let l = ["l1", "l2", "l3", "l4", "l5", "l6", "l7", "l8", "l9"];
    let paths = unit(&[
        ("l1", "l2"),
        ("l2", "l3"),
        ("l4", "l5"),
        ("l5", "l6"),
        ("l7", "l8"),
        ("l8", "l9"),
        ("l1", "l4"),
        ("l4", "l7"),
        ("l2", "l5"),
        ("l5", "l8"),
        ("l3", "l6"),
        ("l6", "l9"),
    ]);
    mission(&l, &paths, tasks, agents)
}

#[test]
fn a_route_goes_round_an_agent_that_never_moves_at_no_extra_travel() {
    // r2 stands on l5, the middle; r1 crosses from l1 to l9 along one of the shortest paths that
    // avoid it.
    let m = grid(&[("t", "l9")], &[("r1", "l1"), ("r2", "l5")]);
    let r = realised(&m, vec![to("r1", "l9", "t")]);
    assert_eq!((r.travel, r.routes_travel, r.least, r.settled), (Some(4), 4, 4, Settled::NotNeeded));
    assert!(r.plan.unwrap().actions.iter().all(|a| a.agent == "r1"));
}

/// A corridor c1 - c2 - c3 with a pocket p beside c2 (at `pocket` distance): the sprayer works on c2
/// and stays, on the harvester's only way to c3.
fn corridor(pocket: f64) -> Mission {
    mission(
        &["c1", "c2", "c3", "p"],
        &[("c1", "c2", 1.0), ("c2", "c3", 1.0), ("c2", "p", pocket)],
        &[("t1", "c3"), ("t2", "c2")],
        &[("harvester", "c1"), ("sprayer", "c2")],
    )
}

#[test]
fn a_finished_agent_steps_aside_and_the_search_proves_that_it_must() {
    let m = corridor(1.0);
    let r = realised(&m, vec![to("harvester", "c3", "t1"), stay("sprayer", "t2")]);
    // The routes travel 2; the sprayer's step aside makes 3, which the search proves least.
    assert_eq!((r.routes_travel, r.travel, r.least, r.settled), (2, Some(3), 3, Settled::Exhausted));
    let plan = r.plan.unwrap();
    let sprayer: Vec<_> = plan.sequence("sprayer").iter().map(|a| a.step.clone()).collect();
    assert_eq!(sprayer[1], plan::Step::Move { from: "c2".into(), to: "p".into() });
}

#[test]
fn a_step_aside_of_distance_zero_costs_nothing_and_keeps_the_routes_travel() {
    // The pocket is at distance 0: the plan travels the routes' 2, which no plan can beat.
    let m = corridor(0.0);
    let r = realised(&m, vec![to("harvester", "c3", "t1"), stay("sprayer", "t2")]);
    assert_eq!((r.routes_travel, r.travel, r.least), (2, Some(2), 2));
}

#[test]
fn agents_that_must_pass_each_other_in_a_corridor_are_blocked_with_the_place_and_a_proof() {
    let m = mission(
        &["l1", "l2", "l3"],
        &unit(&[("l1", "l2"), ("l2", "l3")]),
        &[("t1", "l3"), ("t2", "l1")],
        &[("a", "l1"), ("b", "l3")],
    );
    let r = realised(&m, vec![to("a", "l3", "t1"), to("b", "l1", "t2")]);
    assert_eq!((r.least, r.settled), (u64::MAX, Settled::Exhausted));
    let b = r.plan.unwrap_err();
    assert!(b.proven);
    let held = b.held.unwrap();
    assert!(held.only_way, "{held:?}");
    assert!(["a", "b"].contains(&held.holder.as_str()), "{held:?}");
}

#[test]
fn agents_pass_each_other_in_a_corridor_on_a_location_that_holds_two() {
    let mut m = mission(
        &["l1", "l2", "l3"],
        &unit(&[("l1", "l2"), ("l2", "l3")]),
        &[("t1", "l3"), ("t2", "l1")],
        &[("a", "l1"), ("b", "l3")],
    );
    m.capacities = vec![1, 2, 1];
    let routes = || vec![to("a", "l3", "t1"), to("b", "l1", "t2")];
    // Each walks the corridor once, both on l2 at one time: the routes' own travel.
    let r = realised(&m, routes());
    assert_eq!((r.routes_travel, r.travel, r.least), (4, Some(4), 4));
    let plan = r.plan.unwrap();
    assert!(plan.replay(&m).is_ok());
    // The paper's rule refuses the same plan: l2 is occupied when the second agent enters it.
    let mut one = m.clone();
    one.capacities = vec![1; 3];
    assert!(plan.replay(&one).unwrap_err().to_string().ends_with("l2 is occupied"), "{}", plan.to_text());
    // In time too: both meet on l2 at 1, cross, and are done at 3 (a move and a task a unit each).
    let graph = Graph::new(&m);
    let routes =
        Routes { routes: routes(), units: 0, bound_units: 0, travel: 0.0, bound: 0.0, optimal: true, arcs: Vec::new() };
    let soonest = realise(&m, &graph, &routes, Limits { soonest: true, ..Limits::until(still_deadline()) });
    let plan = soonest.plan.unwrap();
    plan.replay(&m).unwrap();
    assert_eq!(plan::schedule::Schedule::nominal(&m, &plan).makespan, 3.0, "{}", plan.to_text());
}

#[test]
fn agents_that_must_pass_at_a_t_junction_use_its_arm() {
    // w - m - e with the arm m - s: a goes from w to e, b from e to w; one waits in the arm.
    let m = mission(
        &["w", "m", "e", "s"],
        &unit(&[("w", "m"), ("m", "e"), ("m", "s")]),
        &[("te", "e"), ("tw", "w")],
        &[("a", "w"), ("b", "e")],
    );
    let r = realised(&m, vec![to("a", "e", "te"), to("b", "w", "tw")]);
    // 4 without occupancy; into the arm and out again costs 2 more, and nothing less will do.
    assert_eq!((r.routes_travel, r.travel, r.least), (4, Some(6), 6));
}

#[test]
fn agents_sharing_a_start_leave_it_one_by_one() {
    // Three agents on l1; each goes to a task of its own, one of them through l1's only exit l2.
    let m = mission(
        &["l1", "l2", "l3", "l4", "l5"],
        &unit(&[("l1", "l2"), ("l2", "l3"), ("l2", "l4"), ("l4", "l5")]),
        &[("t3", "l3"), ("t4", "l4"), ("t5", "l5")],
        &[("a", "l1"), ("b", "l1"), ("c", "l1")],
    );
    let r = realised(&m, vec![to("a", "l3", "t3"), to("b", "l4", "t4"), to("c", "l5", "t5")]);
    assert_eq!(r.travel, Some(2 + 2 + 3));
}

#[test]
fn a_pocket_reached_only_through_the_waiting_agents_cell_is_used() {
    // A corridor l1 - l2 - l3 - l4 with the pocket p off l3; w works on l3 and stays; m must reach l4.
    let m = mission(
        &["l1", "l2", "l3", "l4", "p"],
        &unit(&[("l1", "l2"), ("l2", "l3"), ("l3", "l4"), ("l3", "p")]),
        &[("t4", "l4"), ("t3", "l3")],
        &[("m", "l1"), ("w", "l3")],
    );
    let r = realised(&m, vec![to("m", "l4", "t4"), stay("w", "t3")]);
    assert_eq!((r.routes_travel, r.travel, r.least), (3, Some(4), 4));
}

#[test]
fn the_prioritised_execution_realises_a_crowded_grid_without_search() {
    // Eight agents on the 3x3 grid, one location free; each goes to the next location round the ring.
    let ring = ["l1", "l2", "l3", "l6", "l9", "l8", "l7", "l4"];
    let agents: Vec<(String, String)> =
        ring.iter().enumerate().map(|(i, l)| (format!("a{i}"), l.to_string())).collect();
    let tasks: Vec<(String, String)> =
        ring.iter().enumerate().map(|(i, _)| (format!("t{i}"), ring[(i + 1) % ring.len()].to_string())).collect();
    fn pairs(v: &[(String, String)]) -> Vec<(&str, &str)> {
        v.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect()
    }
    let m = grid(&pairs(&tasks), &pairs(&agents));
    let routes = (0..ring.len()).map(|i| to(&format!("a{i}"), ring[(i + 1) % ring.len()], &format!("t{i}"))).collect();
    let graph = Graph::new(&m);
    let r = realise(
        &m,
        &graph,
        &Routes { routes, units: 0, bound_units: 0, travel: 0.0, bound: 0.0, optimal: true, arcs: vec![] },
        Limits { states: 0, ..Limits::until(still_deadline()) },
    );
    let plan = r.plan.unwrap();
    plan.replay(&m).unwrap();
    assert_eq!(r.method, Some(Method::Prioritised));
    assert!(r.travel.unwrap() >= 8);
}

/// Every plan of the routes, by Dijkstra over (locations, the tasks done) with tasks as actions of
/// their own, written apart from the search under test: the least travel in units, or None.
fn least_by_brute_force(mission: &Mission, routes: &[Route]) -> Option<u64> {
    let capacity = &mission.capacities;
    let graph = Graph::new(mission);
    let n = mission.agents.len();
    let agent = |id: &str| mission.agents.iter().position(|a| a.id == id).unwrap();
    // Each agent's stops, in order, as locations.
    let mut stops: Vec<Vec<usize>> = vec![Vec::new(); n];
    for r in routes {
        let a = agent(&r.agent);
        if !r.at_start.is_empty() {
            stops[a].push(graph.index(&mission.agents[a].location).unwrap());
        }
        stops[a].extend(r.stops.iter().map(|(l, _)| graph.index(l).unwrap()));
    }
    type State = (Vec<usize>, Vec<usize>);
    let start: State = (mission.agents.iter().map(|a| graph.index(&a.location).unwrap()).collect(), vec![0; n]);
    let mut best: BTreeMap<State, u64> = BTreeMap::from([(start.clone(), 0)]);
    let mut queue = BinaryHeap::from([std::cmp::Reverse((0u64, start))]);
    while let Some(std::cmp::Reverse((cost, (at, done)))) = queue.pop() {
        if best[&(at.clone(), done.clone())] < cost {
            continue;
        }
        if (0..n).all(|a| done[a] == stops[a].len()) {
            return Some(cost);
        }
        let mut next: Vec<(u64, State)> = Vec::new();
        for a in 0..n {
            if done[a] < stops[a].len() && stops[a][done[a]] == at[a] {
                let mut d = done.clone();
                d[a] += 1;
                next.push((cost, (at.clone(), d)));
            }
            for &(to, c) in graph.edges(at[a]) {
                if (at.iter().filter(|&&l| l == to).count() as u32) < capacity[to] {
                    let mut moved = at.clone();
                    moved[a] = to;
                    next.push((cost + c, (moved, done.clone())));
                }
            }
        }
        for (c, s) in next {
            if best.get(&s).is_none_or(|&b| c < b) {
                best.insert(s.clone(), c);
                queue.push(std::cmp::Reverse((c, s)));
            }
        }
    }
    None
}

#[test]
fn the_search_finds_the_least_travel_an_independent_brute_force_finds_on_random_missions() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut blocked = 0;
    // The last 30 cases with locations that hold one or two agents.
    for case in 0..90 {
        // A random connected roadmap of 5-7 locations (a random tree plus a few chords), distances 0-2.
        let size = rng.random_range(5..=7);
        let names: Vec<String> = (0..size).map(|i| format!("l{i}")).collect();
        let mut paths: Vec<(usize, usize, f64)> =
            (1..size).map(|i| (rng.random_range(0..i), i, f64::from(rng.random_range(0..=2u8)))).collect();
        for _ in 0..rng.random_range(0..=2) {
            let (a, b) = (rng.random_range(0..size), rng.random_range(0..size));
            if a != b && !paths.iter().any(|&(x, y, _)| (x, y) == (a, b) || (x, y) == (b, a)) {
                paths.push((a, b, 1.0));
            }
        }
        let agents = rng.random_range(2..=3);
        let starts: Vec<usize> = (0..agents).map(|_| rng.random_range(0..size)).collect();
        let tasks: Vec<(String, String)> =
            (0..rng.random_range(2..=4)).map(|t| (format!("t{t}"), names[rng.random_range(0..size)].clone())).collect();
        let loc: Vec<&str> = names.iter().map(String::as_str).collect();
        let p: Vec<(&str, &str, f64)> = paths.iter().map(|&(a, b, d)| (loc[a], loc[b], d)).collect();
        let t: Vec<(&str, &str)> = tasks.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        let ids: Vec<String> = (0..agents).map(|a| format!("a{a}")).collect();
        let ag: Vec<(&str, &str)> = ids.iter().zip(&starts).map(|(a, &s)| (a.as_str(), loc[s])).collect();
        let mut m = mission(&loc, &p, &t, &ag);
        if case >= 60 {
            m.capacities = (0..size).map(|_| rng.random_range(1..=2)).collect();
        }
        // Each task to a random agent, in the order drawn; tasks on an agent's start done there first.
        let mut routes: Vec<Route> =
            ids.iter().map(|a| Route { agent: a.clone(), at_start: Vec::new(), stops: Vec::new() }).collect();
        for (task, location) in &tasks {
            let a = rng.random_range(0..agents);
            let r = &mut routes[a];
            if r.stops.is_empty() && *location == loc[starts[a]] {
                r.at_start.push(task.clone());
            } else {
                match r.stops.last_mut().filter(|(l, _)| l == location) {
                    Some((_, here)) => here.push(task.clone()),
                    None => r.stops.push((location.clone(), vec![task.clone()])),
                }
            }
        }
        let expected = least_by_brute_force(&m, &routes);
        let r = realised(&m, routes.clone());
        match expected {
            Some(least) => {
                assert_eq!(r.least, least, "case {case}: {routes:?}");
                assert!(r.travel.is_some_and(|t| t >= least), "case {case}");
                if r.settled != Settled::NotNeeded {
                    assert_eq!(r.travel, Some(least), "case {case}: the search finds the least travel");
                }
            }
            None => {
                blocked += 1;
                assert!(r.plan.as_ref().is_err_and(|b| b.proven), "case {case}: {routes:?}");
                assert_eq!(r.least, u64::MAX);
            }
        }
    }
    assert!(blocked > 0, "some case is unrealisable");
}
