//! Routes of the relaxed problem (routing.rs) into a plan that keeps occupancy (C3): each route is
//! expanded into moves along shortest paths (around the locations other agents stand on or need, where
//! a path of equal travel allows), and the agents' moves are interleaved so that an agent enters only an
//! empty location (agents may share their start). The interleaving is a depth-first search over the
//! agents' progress, bounded in states. Where an agent that has finished (or never moves) holds a
//! location another agent must enter, it steps aside to the nearest location nobody needs, which adds
//! travel: the plan then is no longer the relaxed optimum, and S2 says so.

use super::graph::Graph;
use super::routing::Routes;
use crate::plan::{self, Action, Plan};
use crate::spec::Mission;
use std::collections::HashSet;

/// Interleavings tried (distinct states of progress) before the search gives up.
const MAX_STATES: usize = 200_000;

/// Why no interleaving was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocked {
    /// The location that stopped the last order tried, where one was found.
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
    /// The task location the blocked agent is on its way to.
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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    Move(usize),
    Do(usize),
}

/// A plan from the routes, or why none was found with these routes.
pub fn realise(mission: &Mission, graph: &Graph, routes: &Routes) -> Result<Plan, Blocked> {
    let starts: Vec<usize> =
        mission.agents.iter().map(|a| graph.index(&a.location).expect("a mission's location")).collect();
    let mut itineraries = expand(mission, graph, routes, &starts);
    // Each repair moves one finished agent out of the way; more than one per agent is a loop.
    for _ in 0..=2 * mission.agents.len() {
        let mut search = Interleaving::new(graph.locations.len(), &starts, &itineraries);
        if search.run() {
            return Ok(to_plan(mission, graph, &starts, &itineraries, &search.order));
        }
        let deadlock = search.deadlock.ok_or_else(|| blocked(mission, graph, &itineraries, None, true))?;
        let holder = deadlock.holder;
        let finished = search.finished_at_deadlock.get(holder).copied().unwrap_or(false);
        if !finished || search.gave_up {
            return Err(blocked(mission, graph, &itineraries, Some(deadlock), search.gave_up));
        }
        match step_aside(graph, &starts, &itineraries, holder) {
            Some(moves) => itineraries[holder].extend(moves.into_iter().map(Step::Move)),
            None => return Err(blocked(mission, graph, &itineraries, Some(deadlock), false)),
        }
    }
    Err(blocked(mission, graph, &itineraries, None, true))
}

/// Each agent's steps: its tasks at the start, then for each stop the moves of a shortest path and the
/// tasks there. Agents without a route have none.
fn expand(mission: &Mission, graph: &Graph, routes: &Routes, starts: &[usize]) -> Vec<Vec<Step>> {
    let task = |id: &str| mission.tasks.iter().position(|t| t.id == id).expect("a mission's task");
    let agent = |id: &str| mission.agents.iter().position(|a| a.id == id).expect("a mission's agent");
    // How many agents stand on or visit each location.
    let mut busy = vec![0u64; graph.locations.len()];
    let mut visits: Vec<Vec<usize>> = vec![Vec::new(); mission.agents.len()];
    for (i, &s) in starts.iter().enumerate() {
        visits[i].push(s);
    }
    for r in &routes.routes {
        visits[agent(&r.agent)].extend(r.stops.iter().map(|(l, _)| graph.index(l).expect("a location")));
    }
    for v in &visits {
        for &l in v.iter().collect::<HashSet<_>>() {
            busy[l] += 1;
        }
    }
    let mut itineraries = vec![Vec::new(); mission.agents.len()];
    for r in &routes.routes {
        let i = agent(&r.agent);
        let own: HashSet<usize> = visits[i].iter().copied().collect();
        let penalty = |l: usize| busy[l] - u64::from(own.contains(&l));
        let steps = &mut itineraries[i];
        steps.extend(r.at_start.iter().map(|t| Step::Do(task(t))));
        let mut here = starts[i];
        for (location, tasks) in &r.stops {
            let to = graph.index(location).expect("a location");
            steps.extend(graph.shortest_from(here, penalty).path(to).into_iter().map(Step::Move));
            steps.extend(tasks.iter().map(|t| Step::Do(task(t))));
            here = to;
        }
    }
    itineraries
}

/// The moves that take `agent`, finished, from where it ends to the nearest location that no other
/// agent starts on, passes or ends on.
fn step_aside(graph: &Graph, starts: &[usize], itineraries: &[Vec<Step>], agent: usize) -> Option<Vec<usize>> {
    let mut needed = vec![false; graph.locations.len()];
    for (i, steps) in itineraries.iter().enumerate().filter(|(i, _)| *i != agent) {
        needed[starts[i]] = true;
        for s in steps {
            if let Step::Move(l) = s {
                needed[*l] = true;
            }
        }
    }
    let here = end_of(&itineraries[agent], starts[agent]);
    let tree = graph.shortest_from(here, |_| 0);
    (0..graph.locations.len())
        .filter(|&l| l != here && !needed[l])
        .filter_map(|l| tree.cost(l).map(|c| (c, l)))
        .min()
        .map(|(_, l)| tree.path(l))
}

fn end_of(steps: &[Step], start: usize) -> usize {
    steps.iter().rev().find_map(|s| if let Step::Move(l) = s { Some(*l) } else { None }).unwrap_or(start)
}

/// A deadlock met by the search: `agent`'s next move enters `location`, where `holder` stands.
#[derive(Debug, Clone, Copy)]
struct Deadlock {
    agent: usize,
    /// The blocked move's index in the agent's steps, and where the agent stands.
    step: usize,
    from: usize,
    location: usize,
    holder: usize,
}

struct Interleaving<'a> {
    itineraries: &'a [Vec<Step>],
    next: Vec<usize>,
    at: Vec<usize>,
    count: Vec<u32>,
    /// Moves into each location not yet made, by any agent.
    wanted: Vec<u32>,
    seen: HashSet<Vec<usize>>,
    /// (agent, step index) in the order found.
    order: Vec<(usize, usize)>,
    deadlock: Option<Deadlock>,
    finished_at_deadlock: Vec<bool>,
    gave_up: bool,
}

impl<'a> Interleaving<'a> {
    fn new(locations: usize, starts: &[usize], itineraries: &'a [Vec<Step>]) -> Interleaving<'a> {
        let mut count = vec![0; locations];
        let mut wanted = vec![0; locations];
        for &s in starts {
            count[s] += 1;
        }
        for steps in itineraries {
            for s in steps {
                if let Step::Move(l) = s {
                    wanted[*l] += 1;
                }
            }
        }
        Interleaving {
            itineraries,
            next: vec![0; starts.len()],
            at: starts.to_vec(),
            count,
            wanted,
            seen: HashSet::new(),
            order: Vec::new(),
            deadlock: None,
            finished_at_deadlock: Vec::new(),
            gave_up: false,
        }
    }

    fn finished(&self, agent: usize) -> bool {
        self.next[agent] >= self.itineraries[agent].len()
    }

    fn run(&mut self) -> bool {
        let done = self.do_tasks();
        if (0..self.next.len()).all(|a| self.finished(a)) {
            return true;
        }
        if self.seen.len() >= MAX_STATES {
            self.gave_up = true;
        } else if self.seen.insert(self.next.clone()) {
            let mut movable: Vec<(u8, usize, usize)> = (0..self.next.len())
                .filter_map(|a| match self.itineraries[a].get(self.next[a]) {
                    Some(&Step::Move(to)) if self.count[to] == 0 => Some((self.priority(a, to), a, to)),
                    _ => None,
                })
                .collect();
            if movable.is_empty() && self.deadlock.is_none() {
                self.note_deadlock();
            }
            movable.sort_unstable();
            for (_, a, to) in movable {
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
        self.undo_tasks(done);
        false
    }

    /// Lower is tried first: a move that frees a location someone still needs, and never first one that
    /// parks an agent for good on a location others still need.
    fn priority(&self, agent: usize, to: usize) -> u8 {
        let rest = &self.itineraries[agent][self.next[agent] + 1..];
        let parks = !rest.iter().any(|s| matches!(s, Step::Move(_)));
        let others_need = self.wanted[to] > 1 || (self.wanted[to] == 1 && !parks);
        let frees = self.wanted[self.at[agent]] > 0;
        2 * u8::from(parks && others_need) + u8::from(!frees)
    }

    fn enter(&mut self, agent: usize, to: usize) -> usize {
        let from = self.at[agent];
        self.count[from] -= 1;
        self.count[to] += 1;
        self.wanted[to] -= 1;
        self.at[agent] = to;
        self.order.push((agent, self.next[agent]));
        self.next[agent] += 1;
        from
    }

    fn leave(&mut self, agent: usize, from: usize, to: usize) {
        self.next[agent] -= 1;
        self.order.pop();
        self.at[agent] = from;
        self.wanted[to] += 1;
        self.count[to] -= 1;
        self.count[from] += 1;
    }

    /// Tasks change no location: each agent does the ones it stands before now. Returns how many.
    fn do_tasks(&mut self) -> Vec<usize> {
        (0..self.next.len())
            .map(|a| {
                let before = self.next[a];
                while let Some(Step::Do(_)) = self.itineraries[a].get(self.next[a]) {
                    self.order.push((a, self.next[a]));
                    self.next[a] += 1;
                }
                self.next[a] - before
            })
            .collect()
    }

    /// The tasks of `do_tasks` undone: they are the last entries of the order, as every move after them
    /// was undone before.
    fn undo_tasks(&mut self, done: Vec<usize>) {
        let total: usize = done.iter().sum();
        for (a, n) in done.into_iter().enumerate() {
            self.next[a] -= n;
        }
        self.order.truncate(self.order.len() - total);
    }

    /// The first deadlock, preferring one whose holder has finished (it can step aside).
    fn note_deadlock(&mut self) {
        let blocked =
            (0..self.next.len()).filter_map(|a| match self.itineraries[a].get(self.next[a]) {
                Some(&Step::Move(to)) => (0..self.at.len())
                    .find(|&h| h != a && self.at[h] == to)
                    .map(|holder| Deadlock { agent: a, step: self.next[a], from: self.at[a], location: to, holder }),
                _ => None,
            });
        let all: Vec<Deadlock> = blocked.collect();
        self.deadlock = all.iter().find(|d| self.finished(d.holder)).or(all.first()).copied();
        self.finished_at_deadlock = (0..self.next.len()).map(|a| self.finished(a)).collect();
    }
}

/// The plan of an interleaving, numbered in its order.
fn to_plan(
    mission: &Mission,
    graph: &Graph,
    starts: &[usize],
    itineraries: &[Vec<Step>],
    order: &[(usize, usize)],
) -> Plan {
    let mut at = starts.to_vec();
    let actions = order
        .iter()
        .enumerate()
        .map(|(index, &(a, i))| {
            let agent = mission.agents[a].id.clone();
            let step = match itineraries[a][i] {
                Step::Move(to) => {
                    let from = std::mem::replace(&mut at[a], to);
                    plan::Step::Move { from: graph.locations[from].clone(), to: graph.locations[to].clone() }
                }
                Step::Do(t) => {
                    let task = &mission.tasks[t];
                    plan::Step::Do { task: task.id.clone(), location: task.location.clone() }
                }
            };
            Action { index, agent, step }
        })
        .collect();
    Plan { planner: super::Engine::Cpsat.to_string(), actions }
}

/// What stopped the interleaving, in the mission's ids.
fn blocked(
    mission: &Mission,
    graph: &Graph,
    itineraries: &[Vec<Step>],
    deadlock: Option<Deadlock>,
    gave_up: bool,
) -> Blocked {
    let name = |a: usize| mission.agents[a].id.clone();
    let Some(d) = deadlock else {
        return Blocked { held: None, gave_up };
    };
    // The task location the blocked agent heads for: where it does its next task.
    let mut target = d.from;
    for s in &itineraries[d.agent][d.step..] {
        match s {
            Step::Move(l) => target = *l,
            Step::Do(_) => break,
        }
    }
    let only_way = target == d.location || !reaches_avoiding(graph, d.from, target, d.location);
    Blocked {
        held: Some(Held {
            agent: name(d.agent),
            location: graph.locations[d.location].clone(),
            holder: name(d.holder),
            target: graph.locations[target].clone(),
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
