//! Routes of the relaxed problem (routing.rs) into a plan that keeps occupancy (C3). Each agent goes
//! from stop to stop along shortest paths, any of them: at each step it may take any neighbour on a
//! shortest path to its next stop, so the travel stays the routes'. A depth-first search, bounded in
//! states, interleaves the agents so that an agent enters only an empty location (agents may share
//! their start). Where an agent that has finished (or never moves) holds a location another agent
//! must enter, it steps aside to the nearest location no other agent starts on or heads for, which
//! adds travel: the plan then is no longer the relaxed optimum, and S2 says so. Where the search
//! without step-asides ends within its bound, it has tried every order of the routes' moves along
//! shortest paths: no plan realises these routes at their travel, which S2 uses as a proof.

use super::graph::Graph;
use super::routing::Routes;
use crate::plan::{self, Action, Plan};
use crate::spec::Mission;
use std::collections::{HashMap, HashSet};

/// Interleavings tried (distinct states of progress) before the search gives up.
const MAX_STATES: usize = 200_000;

/// Why no interleaving was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocked {
    /// The location that stopped the first order tried to its end, where one was found.
    pub held: Option<Held>,
    /// The search stopped at its bound of states rather than exhausting every order.
    pub gave_up: bool,
}

/// `agent` must enter `location`, which `holder` keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    pub agent: String,
    pub location: String,
    pub holder: String,
    /// The stop the blocked agent is on its way to.
    pub target: String,
    /// No way to `target` avoids `location`.
    pub only_way: bool,
}

impl std::fmt::Display for Blocked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::spec::symbols::quoted;
        match &self.held {
            Some(h) => write!(
                f,
                "{} is held by {} on {}'s {} to {}",
                quoted(&h.location),
                quoted(&h.holder),
                quoted(&h.agent),
                if h.only_way { "only way" } else { "way" },
                quoted(&h.target)
            )?,
            None => write!(f, "no order of the agents' moves keeps one agent per location")?,
        }
        if self.gave_up {
            write!(f, " (after {MAX_STATES} orders of moves tried)")?;
        }
        Ok(())
    }
}

/// Go to `to` along a shortest path, then do `tasks` there.
#[derive(Debug, Clone, PartialEq)]
struct Leg {
    to: usize,
    tasks: Vec<usize>,
}

/// What the plan does, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    Move { agent: usize, from: usize, to: usize },
    Do { agent: usize, task: usize },
}

/// Routes under occupancy.
#[derive(Debug, Clone)]
pub struct Realised {
    /// A plan of the routes (with step-asides where it travels more), or why none was found.
    pub plan: Result<Plan, Blocked>,
    /// Every order of the routes' moves along shortest paths was tried and none keeps occupancy: no
    /// plan does these routes at their travel.
    pub exhausted: bool,
}

/// A plan from the routes, or why none was found with these routes.
pub fn realise(mission: &Mission, graph: &Graph, routes: &Routes) -> Realised {
    let starts: Vec<usize> =
        mission.agents.iter().map(|a| graph.index(&a.location).expect("a mission's location")).collect();
    let mut legs = legs(mission, graph, routes, &starts);
    let mut distances = Distances { graph, to: HashMap::new() };
    let mut pockets: Vec<Vec<usize>> = vec![Vec::new(); mission.agents.len()];
    let mut exhausted = false;
    let failed = |blocked, exhausted| Realised { plan: Err(blocked), exhausted };
    // Each repair moves one finished agent out of the way; past three a pocket per agent, give up.
    for repair in 0..=3 * mission.agents.len() {
        let mut search = Interleaving::new(graph, &starts, &legs, &mut distances);
        if search.run() {
            return Realised { plan: Ok(to_plan(mission, graph, &search.order)), exhausted };
        }
        let (deadlock, gave_up) = (search.deadlock, search.gave_up);
        drop(search);
        if repair == 0 {
            exhausted = !gave_up;
        }
        let Some(d) = deadlock else {
            return failed(Blocked { held: None, gave_up }, exhausted);
        };
        if !d.holder_finished || gave_up {
            return failed(blocked(mission, graph, d, gave_up), exhausted);
        }
        // A pocket that did not help is replaced, not followed by another one.
        if legs[d.holder].last().is_some_and(|leg| leg.tasks.is_empty() && pockets[d.holder].contains(&leg.to)) {
            legs[d.holder].pop();
        }
        match step_aside(graph, &mut distances, &starts, &legs, d.holder, &pockets[d.holder]) {
            Some(to) => {
                pockets[d.holder].push(to);
                legs[d.holder].push(Leg { to, tasks: Vec::new() });
            }
            None => return failed(blocked(mission, graph, d, gave_up), exhausted),
        }
    }
    failed(Blocked { held: None, gave_up: false }, exhausted)
}

/// Each agent's legs: its tasks at the start (a leg to where it stands), then its stops in order.
fn legs(mission: &Mission, graph: &Graph, routes: &Routes, starts: &[usize]) -> Vec<Vec<Leg>> {
    let task = |id: &str| mission.tasks.iter().position(|t| t.id == id).expect("a mission's task");
    let mut legs = vec![Vec::new(); mission.agents.len()];
    for r in &routes.routes {
        let a = mission.agents.iter().position(|x| x.id == r.agent).expect("a mission's agent");
        if !r.at_start.is_empty() {
            legs[a].push(Leg { to: starts[a], tasks: r.at_start.iter().map(|t| task(t)).collect() });
        }
        for (location, tasks) in &r.stops {
            let to = graph.index(location).expect("a mission's location");
            legs[a].push(Leg { to, tasks: tasks.iter().map(|t| task(t)).collect() });
        }
    }
    legs
}

/// Where a finished agent steps aside to: the nearest location from where it ends that no other agent
/// starts on, heads for or passes on a shortest way between its stops; failing that, the nearest one
/// no other agent starts on or heads for; failing that, the nearest (a later repair may move it on).
/// `tried` are pockets that did not help.
fn step_aside(
    graph: &Graph,
    distances: &mut Distances,
    starts: &[usize],
    legs: &[Vec<Leg>],
    agent: usize,
    tried: &[usize],
) -> Option<usize> {
    let n = graph.locations.len();
    let (mut stops, mut ways) = (vec![false; n], vec![false; n]);
    for (i, own) in legs.iter().enumerate().filter(|(i, _)| *i != agent) {
        stops[starts[i]] = true;
        let mut from = starts[i];
        for leg in own {
            stops[leg.to] = true;
            let (a, b) = (distances.to(from).to_vec(), distances.to(leg.to));
            for l in 0..n {
                ways[l] |= a[l].saturating_add(b[l]) == a[leg.to];
            }
            from = leg.to;
        }
    }
    let here = legs[agent].last().map_or(starts[agent], |leg| leg.to);
    let cost = distances.to(here).to_vec();
    let nearest = |excluded: &dyn Fn(usize) -> bool| {
        (0..n)
            .filter(|&l| l != here && !excluded(l) && !tried.contains(&l) && cost[l] < u64::MAX)
            .min_by_key(|&l| cost[l])
    };
    nearest(&|l| stops[l] || ways[l]).or_else(|| nearest(&|l| stops[l])).or_else(|| nearest(&|_| false))
}

/// Shortest-path costs to each stop, computed once a stop (the graph's paths go both ways).
struct Distances<'a> {
    graph: &'a Graph,
    to: HashMap<usize, Vec<u64>>,
}

impl Distances<'_> {
    fn to(&mut self, target: usize) -> &[u64] {
        let graph = self.graph;
        self.to
            .entry(target)
            .or_insert_with(|| graph.costs_from(target).into_iter().map(|c| c.unwrap_or(u64::MAX)).collect())
    }
}

/// A deadlock met by the search: `agent`'s next moves all enter occupied locations, `location` held
/// by `holder`.
#[derive(Debug, Clone, Copy)]
struct Deadlock {
    agent: usize,
    from: usize,
    target: usize,
    location: usize,
    holder: usize,
    holder_finished: bool,
}

struct Interleaving<'a, 'g> {
    graph: &'a Graph,
    legs: &'a [Vec<Leg>],
    distances: &'a mut Distances<'g>,
    leg: Vec<usize>,
    at: Vec<usize>,
    count: Vec<u32>,
    /// Legs not yet done that head for each location, over all agents.
    wanted: Vec<u32>,
    seen: HashSet<Vec<usize>>,
    order: Vec<Event>,
    deadlock: Option<Deadlock>,
    gave_up: bool,
}

impl<'a, 'g> Interleaving<'a, 'g> {
    fn new(graph: &'a Graph, starts: &[usize], legs: &'a [Vec<Leg>], distances: &'a mut Distances<'g>) -> Self {
        let mut count = vec![0; graph.locations.len()];
        let mut wanted = vec![0; graph.locations.len()];
        for &s in starts {
            count[s] += 1;
        }
        for leg in legs.iter().flatten() {
            wanted[leg.to] += 1;
        }
        Interleaving {
            graph,
            legs,
            distances,
            leg: vec![0; starts.len()],
            at: starts.to_vec(),
            count,
            wanted,
            seen: HashSet::new(),
            order: Vec::new(),
            deadlock: None,
            gave_up: false,
        }
    }

    fn finished(&self, agent: usize) -> bool {
        self.leg[agent] >= self.legs[agent].len()
    }

    fn run(&mut self) -> bool {
        let (advanced, events) = self.arrive();
        if (0..self.leg.len()).all(|a| self.finished(a)) {
            return true;
        }
        if self.seen.len() >= MAX_STATES {
            self.gave_up = true;
        } else if self.seen.insert(self.leg.iter().chain(&self.at).copied().collect()) {
            let mut moves: Vec<(u8, usize, usize)> = Vec::new();
            for a in 0..self.leg.len() {
                if self.finished(a) {
                    continue;
                }
                for n in self.next_steps(a) {
                    if self.count[n] == 0 {
                        moves.push((self.priority(a, n), a, n));
                    }
                }
            }
            if moves.is_empty() && !self.deadlock.is_some_and(|d| d.holder_finished) {
                self.note_deadlock();
            }
            moves.sort_unstable();
            for (_, a, to) in moves {
                let from = self.enter(a, to);
                if self.run() {
                    return true;
                }
                self.leave(a, from, to);
                if self.gave_up {
                    break;
                }
            }
        }
        self.depart(advanced, events);
        false
    }

    /// The neighbours of the agent's location on a shortest path to its next stop.
    fn next_steps(&mut self, agent: usize) -> Vec<usize> {
        let (here, target) = (self.at[agent], self.legs[agent][self.leg[agent]].to);
        let graph = self.graph;
        let to = self.distances.to(target);
        graph
            .neighbours(here)
            .filter(|&n| graph.cost(here, n).is_some_and(|c| to[n].saturating_add(c) == to[here]))
            .collect()
    }

    /// Lower is tried first: a move that frees a location another agent heads for, and never first
    /// one that parks an agent for good on a location another agent heads for.
    fn priority(&self, agent: usize, to: usize) -> u8 {
        let legs = &self.legs[agent][self.leg[agent]..];
        let own = |l: usize| legs.iter().filter(|leg| leg.to == l).count() as u32;
        let parks = legs.len() == 1 && legs[0].to == to;
        let others_want = |l: usize| self.wanted[l] > own(l);
        2 * u8::from(parks && others_want(to)) + u8::from(!others_want(self.at[agent]))
    }

    fn enter(&mut self, agent: usize, to: usize) -> usize {
        let from = self.at[agent];
        self.count[from] -= 1;
        self.count[to] += 1;
        self.at[agent] = to;
        self.order.push(Event::Move { agent, from, to });
        from
    }

    fn leave(&mut self, agent: usize, from: usize, to: usize) {
        self.order.pop();
        self.at[agent] = from;
        self.count[to] -= 1;
        self.count[from] += 1;
    }

    /// Tasks change no location: each agent standing at its next stop does its tasks there and heads
    /// for the one after. Returns the legs each agent finished, and the events added.
    fn arrive(&mut self) -> (Vec<usize>, usize) {
        let before = self.order.len();
        let advanced = (0..self.leg.len())
            .map(|a| {
                let first = self.leg[a];
                while let Some(leg) = self.legs[a].get(self.leg[a]).filter(|leg| leg.to == self.at[a]) {
                    self.order.extend(leg.tasks.iter().map(|&task| Event::Do { agent: a, task }));
                    self.wanted[leg.to] -= 1;
                    self.leg[a] += 1;
                }
                self.leg[a] - first
            })
            .collect();
        (advanced, self.order.len() - before)
    }

    /// `arrive` undone: its events are the last of the order, as every move after them was undone.
    fn depart(&mut self, advanced: Vec<usize>, events: usize) {
        for (a, n) in advanced.into_iter().enumerate() {
            for _ in 0..n {
                self.leg[a] -= 1;
                self.wanted[self.legs[a][self.leg[a]].to] += 1;
            }
        }
        self.order.truncate(self.order.len() - events);
    }

    /// The first deadlock, or the first whose holder has finished (it can step aside) once one is met.
    fn note_deadlock(&mut self) {
        let mut all = Vec::new();
        for a in 0..self.leg.len() {
            if self.finished(a) {
                continue;
            }
            for n in self.next_steps(a) {
                if let Some(holder) = (0..self.at.len()).find(|&h| h != a && self.at[h] == n) {
                    all.push(Deadlock {
                        agent: a,
                        from: self.at[a],
                        target: self.legs[a][self.leg[a]].to,
                        location: n,
                        holder,
                        holder_finished: self.finished(holder),
                    });
                }
            }
        }
        let found = all.iter().find(|d| d.holder_finished).or(all.first()).copied();
        if self.deadlock.is_none() || found.is_some_and(|d| d.holder_finished) {
            self.deadlock = found;
        }
    }
}

/// The plan of an interleaving, numbered in its order.
fn to_plan(mission: &Mission, graph: &Graph, order: &[Event]) -> Plan {
    let actions = order
        .iter()
        .enumerate()
        .map(|(index, e)| match *e {
            Event::Move { agent, from, to } => Action {
                index,
                agent: mission.agents[agent].id.clone(),
                step: plan::Step::Move { from: graph.locations[from].clone(), to: graph.locations[to].clone() },
            },
            Event::Do { agent, task } => {
                let t = &mission.tasks[task];
                Action {
                    index,
                    agent: mission.agents[agent].id.clone(),
                    step: plan::Step::Do { task: t.id.clone(), location: t.location.clone() },
                }
            }
        })
        .collect();
    Plan { planner: super::Engine::Cpsat.to_string(), actions }
}

/// What stopped the interleaving, in the mission's ids.
fn blocked(mission: &Mission, graph: &Graph, d: Deadlock, gave_up: bool) -> Blocked {
    let only_way = d.target == d.location || !reaches_avoiding(graph, d.from, d.target, d.location);
    Blocked {
        held: Some(Held {
            agent: mission.agents[d.agent].id.clone(),
            location: graph.locations[d.location].clone(),
            holder: mission.agents[d.holder].id.clone(),
            target: graph.locations[d.target].clone(),
            only_way,
        }),
        gave_up,
    }
}

/// Whether `to` can be reached from `from` without entering `avoid`.
fn reaches_avoiding(graph: &Graph, from: usize, to: usize, avoid: usize) -> bool {
    let mut seen = vec![false; graph.locations.len()];
    seen[from] = true;
    seen[avoid] = true;
    let mut stack = vec![from];
    while let Some(here) = stack.pop() {
        if here == to {
            return true;
        }
        for n in graph.neighbours(here) {
            if !seen[n] {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::routing::Route;

    fn mission(locations: &[&str], paths: &[(&str, &str)], tasks: &[(&str, &str)], agents: &[(&str, &str)]) -> Mission {
        let spec = serde_json::json!({
            "locations": locations.iter().map(|l| serde_json::json!({"id": l})).collect::<Vec<_>>(),
            "paths": paths.iter().map(|(a, b)| serde_json::json!({"start_location": a, "end_location": b, "distance": 1})).collect::<Vec<_>>(),
            "tasks": [{"id": "work", "instances": tasks.iter().map(|(t, l)| serde_json::json!({"id": t, "location": l})).collect::<Vec<_>>()}],
            "agents": agents.iter().map(|(a, l)| serde_json::json!({"id": a, "type": "robot", "initial_location": l,
                "tasks": [{"type": "work", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 1}]})).collect::<Vec<_>>(),
            "constraints": {"mission_probability_of_success": 0.1, "min_assignment_probability": 0.5}
        });
        Mission::parse("m", &spec.to_string()).unwrap()
    }

    fn routes(mission: &Mission, routes: Vec<Route>) -> Realised {
        let routes = Routes { routes, travel: 0.0, bound: 0.0, optimal: true, arcs: Vec::new() };
        realise(mission, &Graph::new(mission).unwrap(), &routes)
    }

    fn to(agent: &str, location: &str, task: &str) -> Route {
        Route { agent: agent.into(), at_start: Vec::new(), stops: vec![(location.into(), vec![task.into()])] }
    }

    /// The vineyard's 3x3 grid, l1..l9 column by column.
    fn grid(tasks: &[(&str, &str)], agents: &[(&str, &str)]) -> Mission {
        let l = ["l1", "l2", "l3", "l4", "l5", "l6", "l7", "l8", "l9"];
        let paths = [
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
        ];
        mission(&l, &paths, tasks, agents)
    }

    #[test]
    fn a_route_goes_round_an_agent_that_never_moves_at_no_extra_travel() {
        // r2 stands on l5, the middle; r1 crosses from l1 to l9 along one of the shortest paths that
        // avoid it.
        let m = grid(&[("t", "l9")], &[("r1", "l1"), ("r2", "l5")]);
        let realised = routes(&m, vec![to("r1", "l9", "t")]);
        assert!(!realised.exhausted);
        let plan = realised.plan.unwrap();
        plan.replay(&m).unwrap();
        assert_eq!(plan.travel(&m), 4.0);
        assert!(plan.actions.iter().all(|a| a.agent == "r1"));
    }

    #[test]
    fn a_finished_agent_steps_aside_and_the_plan_says_so_in_travel() {
        // r2 works on l2 and stays there, on r1's only way from l1 to l3; the pocket p beside l2.
        let m = mission(
            &["l1", "l2", "l3", "p"],
            &[("l1", "l2"), ("l2", "l3"), ("l2", "p")],
            &[("t1", "l3"), ("t2", "l2")],
            &[("r1", "l1"), ("r2", "l2")],
        );
        let stay = Route { agent: "r2".into(), at_start: vec!["t2".into()], stops: Vec::new() };
        let realised = routes(&m, vec![to("r1", "l3", "t1"), stay]);
        // Every order without the step aside was tried: no plan does these routes at their travel (2).
        assert!(realised.exhausted);
        let plan = realised.plan.unwrap();
        plan.replay(&m).unwrap();
        assert_eq!(plan.travel(&m), 3.0);
        let r2: Vec<_> = plan.sequence("r2").iter().map(|a| a.step.clone()).collect();
        assert_eq!(r2[1], plan::Step::Move { from: "l2".into(), to: "p".into() });
    }

    #[test]
    fn agents_that_must_pass_each_other_in_a_corridor_are_blocked_with_the_place() {
        let m = mission(
            &["l1", "l2", "l3"],
            &[("l1", "l2"), ("l2", "l3")],
            &[("t1", "l3"), ("t2", "l1")],
            &[("a", "l1"), ("b", "l3")],
        );
        let realised = routes(&m, vec![to("a", "l3", "t1"), to("b", "l1", "t2")]);
        assert!(realised.exhausted);
        let b = realised.plan.unwrap_err();
        let held = b.held.unwrap();
        assert!(held.only_way && !b.gave_up);
        // Whichever meets the other first: the holder stands on l2 or on its own end of the corridor (a
        // on l1, b on l3), where the other must pass.
        let places: &[&str] = match (held.agent.as_str(), held.holder.as_str()) {
            ("b", "a") => &["l1", "l2"],
            ("a", "b") => &["l2", "l3"],
            _ => panic!("{held:?}"),
        };
        assert!(places.contains(&held.location.as_str()), "{held:?}");
    }

    #[test]
    fn agents_sharing_a_start_leave_it_one_by_one() {
        // Three agents on l1; each goes to a task of its own, one of them through l1's only exit l2.
        let m = mission(
            &["l1", "l2", "l3", "l4", "l5"],
            &[("l1", "l2"), ("l2", "l3"), ("l2", "l4"), ("l4", "l5")],
            &[("t3", "l3"), ("t4", "l4"), ("t5", "l5")],
            &[("a", "l1"), ("b", "l1"), ("c", "l1")],
        );
        let plan = routes(&m, vec![to("a", "l3", "t3"), to("b", "l4", "t4"), to("c", "l5", "t5")]).plan.unwrap();
        plan.replay(&m).unwrap();
        assert_eq!(plan.travel(&m), 2.0 + 2.0 + 3.0);
    }
}
