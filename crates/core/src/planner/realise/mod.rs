//! Routes of the relaxed problem (routing.rs) into a plan that keeps occupancy (C3): multi-agent path
//! finding where each agent's route is its list of waypoints, in order, and where it ends is free.
//!
//! Two searches, the second only where the first leaves a question open:
//! - `fleet`: prioritised execution for any number of agents. Agents walk shortest ways to their next
//!   stop one move at a time, waiting (the order of moves) where a location is held; where every agent
//!   waits, one of them makes its whole leg, going round agents or pushing them along a chain to the
//!   nearest free location (a step-aside; agents at rest and finished ones too), whichever costs the
//!   least travel. Each such leg is progress that is never undone, so it ends.
//! - `search`: A* over the joint states (every agent's location and progress), any move of any agent
//!   into a free location, on travel in units with the routes' own travel left as the heuristic. Within
//!   its bound of states it finds these routes' least travel, or proves that no plan of them travels
//!   less than a bound: the evidence that S2's lower bound rests on.
//! - `timed`, for the makespan objective: prioritised planning in time around the locations the
//!   agents before hold; its plan stands where it finishes sooner than the prioritised execution's.

mod fleet;
mod search;
mod timed;

use super::routing::Routes;
use crate::clock::{Deadline, Timer};
use crate::mission::Mission;
use crate::mission::graph::{Distances, Graph, Length, UNREACHABLE};
use crate::plan::{self, Action, Plan};
use serde::{Deserialize, Serialize};

/// How much exhaustive search one realisation may make.
#[derive(Debug, Clone)]
pub struct Limits {
    /// Joint states the search may keep (0: no search).
    pub states: usize,
    /// When it stops in any case.
    pub deadline: Deadline,
    /// Search for a plan travelling less than the prioritised one (else only where there is none).
    pub improve: bool,
    /// Look for the plan that finishes soonest (the makespan objective), not the least travel.
    pub soonest: bool,
}

impl Limits {
    /// The search's default bound: about 100 MB of states at most.
    pub const STATES: usize = 400_000;

    pub fn until(deadline: Deadline) -> Limits {
        Limits { states: Limits::STATES, deadline, improve: true, soonest: false }
    }
}

/// Go to `to` along some way, then do `tasks` there.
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

impl Event {
    fn agent(&self) -> usize {
        match *self {
            Event::Move { agent, .. } | Event::Do { agent, .. } => agent,
        }
    }
}

/// Which search made a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Prioritised execution with waits, detours and step-asides.
    Prioritised,
    /// The exhaustive search: the least travel of these routes.
    Exhaustive,
    /// Prioritised planning in time: the plan that finishes soonest of those it found.
    Timed,
}

/// What the exhaustive search settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Settled {
    /// Not run: the prioritised plan travels the routes' own travel, which no plan of them can beat.
    NotNeeded,
    /// Every plan of these routes below the bound was looked at.
    Exhausted,
    /// Stopped at its bound of states or time: `least` is the least travel still open.
    GaveUp,
    /// Not run: no time or states were allowed.
    Skipped,
}

/// Routes under occupancy.
#[derive(Debug, Clone)]
pub struct Realised {
    /// A plan of the routes (travelling more than them where occupancy costs travel), or why none.
    pub plan: Result<Plan, Blocked>,
    pub method: Option<Method>,
    /// The plan's travel in units.
    pub travel: Option<u64>,
    /// The routes' own travel in units: what a plan of them travels without occupancy.
    pub routes_travel: u64,
    /// No plan of these routes travels less, in units (u64::MAX: no plan does them at all).
    pub least: u64,
    pub settled: Settled,
    /// Joint states the exhaustive search kept.
    pub states: usize,
    pub seconds: f64,
}

/// Why no plan was found for some routes.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocked {
    /// Where the prioritised execution stopped.
    pub held: Option<Held>,
    /// The exhaustive search looked at every plan of the routes and found none.
    pub proven: bool,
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
        use crate::mission::symbols::quoted;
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
            None => write!(f, "no order of the agents' moves keeps every location within its capacity")?,
        }
        if self.proven {
            write!(f, ", and no order of moves, detours and step-asides does these routes")?;
        }
        Ok(())
    }
}

/// A plan from the routes, or why none was found, and what is known of every plan of them.
pub fn realise(mission: &Mission, graph: &Graph, routes: &Routes, limits: Limits) -> Realised {
    let timer = Timer::start(limits.deadline.clock());
    let starts: Vec<usize> =
        mission.agents.iter().map(|a| graph.index(&a.location).expect("a mission's location")).collect();
    let legs = legs(mission, graph, routes, &starts);
    let mut distances = Distances::new(graph);
    let routes_travel = routes_travel(&legs, &starts, &mut distances);
    let mut found: Option<(Vec<Event>, u64, Method)> = None;
    let mut held = None;
    match fleet::run(&legs, &starts, &mut distances) {
        Ok((events, travel)) => found = Some((events, travel, Method::Prioritised)),
        Err(d) => held = Some(d.held(mission, graph)),
    }
    if limits.soonest {
        return soonest(mission, graph, found, held, routes_travel, &timer, &legs, &starts);
    }
    let mut least = routes_travel;
    let mut settled = Settled::NotNeeded;
    let mut states = 0;
    if found.as_ref().is_none_or(|(_, travel, _)| *travel > routes_travel) {
        settled = Settled::Skipped;
        let wanted = found.is_none() || limits.improve;
        if wanted && limits.states > 0 && !limits.deadline.passed() {
            // Only a plan travelling less than the one found is of interest.
            let below = found.as_ref().map_or(u64::MAX, |(_, travel, _)| travel - 1);
            let outcome = search::run(&legs, &starts, &mut distances, below, &limits);
            states = outcome.states;
            match outcome.result {
                search::Result::Found { moves, travel } => {
                    found = Some((replay(&legs, &starts, &graph.capacity, &moves), travel, Method::Exhaustive));
                    least = travel;
                    settled = Settled::Exhausted;
                }
                search::Result::Exhausted => {
                    least = below.saturating_add(1);
                    settled = Settled::Exhausted;
                }
                search::Result::GaveUp { open } => {
                    least = least.max(open);
                    settled = Settled::GaveUp;
                }
            }
        }
    }
    let (plan, method, travel) = match found {
        Some((events, travel, method)) => (Ok(to_plan(mission, graph, &events)), Some(method), Some(travel)),
        None => (Err(Blocked { held, proven: least == u64::MAX }), None, None),
    };
    Realised { plan, method, travel, routes_travel, least, settled, states, seconds: timer.seconds() }
}

/// The plan that finishes soonest of the prioritised execution's and the timed one's.
#[allow(clippy::too_many_arguments)]
fn soonest(
    mission: &Mission,
    graph: &Graph,
    prioritised: Option<(Vec<Event>, u64, Method)>,
    held: Option<Held>,
    routes_travel: u64,
    timer: &Timer,
    legs: &[Vec<Leg>],
    starts: &[usize],
) -> Realised {
    let makespan = |plan: &Plan| plan::schedule::Schedule::nominal(mission, plan).makespan;
    let mut best = prioritised.map(|(events, travel, method)| {
        let plan = to_plan(mission, graph, &events);
        (makespan(&plan), plan, travel, method)
    });
    if let Some((events, _)) = timed::run(mission, legs, starts) {
        let plan = to_plan(mission, graph, &events);
        let travel = events
            .iter()
            .filter_map(|e| match *e {
                Event::Move { from, to, .. } => graph.edges(from).iter().find(|&&(n, _)| n == to).map(|&(_, c)| c),
                Event::Do { .. } => None,
            })
            .fold(0u64, u64::saturating_add);
        let time = makespan(&plan);
        if plan.replay(mission).is_ok() && best.as_ref().is_none_or(|b| time < b.0) {
            best = Some((time, plan, travel, Method::Timed));
        }
    }
    let (plan, method, travel) = match best {
        Some((_, plan, travel, method)) => (Ok(plan), Some(method), Some(travel)),
        None => (Err(Blocked { held, proven: false }), None, None),
    };
    let least = travel.map_or(routes_travel, |t| t.min(routes_travel));
    Realised {
        plan,
        method,
        travel,
        routes_travel,
        least,
        settled: Settled::Skipped,
        states: 0,
        seconds: timer.seconds(),
    }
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

/// The routes' own travel: every agent along shortest ways from stop to stop.
fn routes_travel(legs: &[Vec<Leg>], starts: &[usize], distances: &mut Distances) -> u64 {
    legs.iter()
        .zip(starts)
        .map(|(own, &start)| {
            let mut from = start;
            own.iter()
                .map(|leg| {
                    let d = distances.between(from, leg.to).0;
                    from = leg.to;
                    d
                })
                .fold(0u64, u64::saturating_add)
        })
        .fold(0u64, u64::saturating_add)
}

/// Where the agents stand and how far along their legs they are: what both searches move.
#[derive(Debug, Clone)]
struct Progress<'l> {
    legs: &'l [Vec<Leg>],
    at: Vec<usize>,
    /// Agents on each location (more than its capacity only on a start not yet left by all).
    count: Vec<u32>,
    /// How many agents each location holds at once.
    capacity: &'l [u32],
    /// The next leg of each agent.
    leg: Vec<usize>,
}

impl<'l> Progress<'l> {
    fn new(legs: &'l [Vec<Leg>], starts: &[usize], capacity: &'l [u32]) -> Progress<'l> {
        let mut count = vec![0; capacity.len()];
        for &s in starts {
            count[s] += 1;
        }
        Progress { legs, at: starts.to_vec(), count, capacity, leg: vec![0; starts.len()] }
    }

    /// Whether an agent may enter the location.
    fn free(&self, location: usize) -> bool {
        self.count[location] < self.capacity[location]
    }

    fn finished(&self, agent: usize) -> bool {
        self.leg[agent] >= self.legs[agent].len()
    }

    fn all_finished(&self) -> bool {
        (0..self.at.len()).all(|a| self.finished(a))
    }

    /// The agent's next stop.
    fn target(&self, agent: usize) -> Option<usize> {
        self.legs[agent].get(self.leg[agent]).map(|leg| leg.to)
    }

    /// Moves the agent (into a free location), then does the tasks of every leg it now stands at.
    fn step(&mut self, agent: usize, to: usize, events: &mut Vec<Event>) {
        let from = self.at[agent];
        debug_assert!(self.free(to), "a move enters a free location");
        self.count[from] -= 1;
        self.count[to] += 1;
        self.at[agent] = to;
        events.push(Event::Move { agent, from, to });
        self.arrive(agent, events);
    }

    /// Tasks change no location: an agent standing at its next stop does its tasks there at once (no
    /// plan gains by waiting with them) and heads for the one after.
    fn arrive(&mut self, agent: usize, events: &mut Vec<Event>) {
        while let Some(leg) = self.legs[agent].get(self.leg[agent]).filter(|leg| leg.to == self.at[agent]) {
            events.extend(leg.tasks.iter().map(|&task| Event::Do { agent, task }));
            self.leg[agent] += 1;
        }
    }
}

/// The events of a list of moves, with every task done where its agent arrives.
fn replay(legs: &[Vec<Leg>], starts: &[usize], capacity: &[u32], moves: &[(usize, usize)]) -> Vec<Event> {
    let mut progress = Progress::new(legs, starts, capacity);
    let mut events = Vec::new();
    for a in 0..starts.len() {
        progress.arrive(a, &mut events);
    }
    for &(agent, to) in moves {
        progress.step(agent, to, &mut events);
    }
    events
}

/// The plan of the events, numbered in their order.
fn to_plan(mission: &Mission, graph: &Graph, events: &[Event]) -> Plan {
    let actions = events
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

/// Whether a step from `here` to its neighbour `next` (of `cost`) is on a shortest way to the target
/// whose lengths are `to`.
fn on_shortest_way(to: &[Length], here: usize, next: usize, cost: u64) -> bool {
    to[here] != UNREACHABLE && crate::mission::graph::extend(to[next], cost) == to[here]
}

#[cfg(test)]
mod tests;
