//! Realisation in time, for the makespan objective: prioritised planning with safe intervals (SIPP,
//! Phillips and Likhachev 2011). Agents are planned one after another; each finds, leg by leg, the
//! earliest arrival at its next stop around the times the agents planned before it hold locations,
//! waiting or going round where that is sooner, and then holds its own. A location is held from the
//! start of the move into it to the end of the move out of it (the schedule's rule: plan::schedule),
//! an agent not yet planned holds its start for ever, and one that is done holds its last stop for
//! ever. Where no order of the agents tried gives every agent its legs, the travel's prioritised
//! execution (fleet.rs) stands: this search may fail, never give a plan that breaks C3 (the plan is
//! replayed).

use super::{Event, Leg};
use crate::mission::Mission;
use crate::mission::timing::times_from;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Times closer than this are one time (sums of durations round differently).
const EPS: f64 = 1e-9;

/// How often the agent that finishes last is put first and the agents planned again.
const REORDERS: usize = 8;

/// A location held by `agent` during [from, to).
#[derive(Debug, Clone, Copy)]
struct Hold {
    from: f64,
    to: f64,
    agent: usize,
    /// Held since the start, by an agent that starts there.
    start: bool,
}

/// A timed event: its start and end, and what it does.
type Timed = (f64, f64, Event);

/// An agent's timed events, and the holds they make: (location, hold).
type Timeline = (Vec<Timed>, Vec<(usize, Hold)>);

/// A state of the search: a location and the start of a free interval there (its bits).
type State = (usize, u64);

/// The plan's events in time order and its nominal makespan, the least over a few orders of the
/// agents; None where no order gives every agent its legs.
pub(super) fn run(mission: &Mission, legs: &[Vec<Leg>], starts: &[usize]) -> Option<(Vec<Event>, f64)> {
    let n = starts.len();
    // The agent that has most to do first: the others go round it.
    let work: Vec<f64> = (0..n)
        .map(|a| {
            legs[a]
                .iter()
                .flat_map(|l| &l.tasks)
                .map(|&t| mission.attempt_time(&mission.agents[a].id, &mission.tasks[t].id))
                .sum::<f64>()
                + legs[a].len() as f64
        })
        .collect();
    let mut by_work: Vec<usize> = (0..n).collect();
    by_work.sort_by(|&a, &b| work[b].total_cmp(&work[a]));
    let mut orders = vec![by_work.clone(), (0..n).collect(), (0..n).rev().collect()];
    by_work.reverse();
    orders.push(by_work);
    let mut best: Option<(Vec<Timed>, f64, Vec<usize>)> = None;
    let mut tried = std::collections::HashSet::new();
    let mut consider = |order: Vec<usize>, best: &mut Option<(Vec<Timed>, f64, Vec<usize>)>| {
        let order = leavers_first(legs, starts, &order);
        if tried.insert(order.clone())
            && let Some((timed, makespan)) = plan_in(mission, legs, starts, &order)
            && best.as_ref().is_none_or(|b| makespan < b.1 - EPS)
        {
            *best = Some((timed, makespan, order));
        }
    };
    for order in orders {
        consider(order, &mut best);
    }
    // Then the agent that finishes last of the best plan goes first, while that helps.
    for _ in 0..REORDERS {
        let Some((timed, makespan, order)) = &best else { break };
        let last = timed.iter().find(|t| t.1 >= makespan - EPS).map(|t| t.2.agent());
        let Some(last) = last.filter(|&a| order.first() != Some(&a)) else { break };
        let mut next = order.clone();
        next.retain(|&a| a != last);
        next.insert(0, last);
        let before = best.as_ref().map(|b| b.1);
        consider(next, &mut best);
        if best.as_ref().map(|b| b.1) == before {
            break;
        }
    }
    let (mut timed, makespan, _) = best?;
    // By start, then end: a zero-length move out of a location comes before the move into it.
    timed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Some((timed.into_iter().map(|(_, _, e)| e).collect(), makespan))
}

/// `order` changed as little as needed for an agent that starts where another has a stop to come
/// before it: an agent not yet planned holds its start for ever.
fn leavers_first(legs: &[Vec<Leg>], starts: &[usize], order: &[usize]) -> Vec<usize> {
    let waits_for = |a: usize, b: usize| a != b && !legs[b].is_empty() && legs[a].iter().any(|l| l.to == starts[b]);
    let mut left: Vec<usize> = order.to_vec();
    let mut out = Vec::with_capacity(order.len());
    while !left.is_empty() {
        // The first agent in order that waits for no agent left; in a cycle, the first.
        let i = (0..left.len()).find(|&i| !left.iter().any(|&b| waits_for(left[i], b))).unwrap_or(0);
        out.push(left.remove(i));
    }
    out
}

fn plan_in(mission: &Mission, legs: &[Vec<Leg>], starts: &[usize], order: &[usize]) -> Option<(Vec<Timed>, f64)> {
    let mut holds: Vec<Vec<Hold>> = vec![Vec::new(); mission.locations.len()];
    for (a, &s) in starts.iter().enumerate() {
        holds[s].push(Hold { from: 0.0, to: f64::INFINITY, agent: a, start: true });
    }
    let mut events = Vec::new();
    let mut makespan: f64 = 0.0;
    let mut planned = vec![false; starts.len()];
    // How many of the agents planned so far stay on each location once done.
    let mut parked = vec![0u32; mission.locations.len()];
    for (a, &s) in starts.iter().enumerate() {
        parked[s] += u32::from(legs[a].is_empty());
    }
    let capacity = &mission.capacities;
    for &a in order.iter().filter(|&&a| !legs[a].is_empty()) {
        planned[a] = true;
        // Where the agent stays once done must leave every agent still to plan a way to its stops.
        let rest: Vec<usize> = (0..starts.len()).filter(|&b| !planned[b] && !legs[b].is_empty()).collect();
        let open = |l: usize| {
            let mut blocked: Vec<bool> = parked.iter().zip(capacity).map(|(&p, &c)| p >= c).collect();
            blocked[l] = parked[l] + 1 >= capacity[l];
            rest.iter().all(|&b| {
                let reach = crate::mission::graph::reach(blocked.len(), starts[b], None, |here| {
                    mission.neighbours(here).iter().map(|&(n, _)| n).filter(|&n| !blocked[n]).collect::<Vec<_>>()
                });
                legs[b].iter().all(|leg| reach[leg.to])
            })
        };
        let (timed, own) = plan_agent(mission, &legs[a], starts[a], a, &holds, &open)?;
        if let Some((l, _)) = own.last() {
            parked[*l] += 1;
        }
        holds[starts[a]].retain(|h| h.agent != a);
        for (location, hold) in own {
            holds[location].push(hold);
        }
        makespan = timed.iter().map(|t| t.1).fold(makespan, f64::max);
        events.extend(timed);
    }
    Some((events, makespan))
}

/// The free intervals of a location of `capacity` for `agent`: the times the others' holds leave
/// room, in order. With `at_start` (the agent's own start, from time 0) the holds of the others that
/// start there too are no obstacle: they share it until each leaves.
fn free(holds: &[Hold], agent: usize, at_start: bool, capacity: u32) -> Vec<(f64, f64)> {
    // (time, change in holders), a hold's end before another's start at one time.
    let mut changes: Vec<(f64, i32)> = holds
        .iter()
        .filter(|h| h.agent != agent && !(at_start && h.start))
        .flat_map(|h| [(h.from, 1), (h.to, -1)])
        .filter(|c| c.0.is_finite())
        .collect();
    changes.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let capacity = i64::from(capacity);
    let mut out = Vec::new();
    let (mut holders, mut from) = (0i64, Some(0.0));
    for (t, change) in changes {
        holders += i64::from(change);
        match from {
            Some(f) if holders >= capacity => {
                if t > f + EPS {
                    out.push((f, t));
                }
                from = None;
            }
            None if holders < capacity => from = Some(t),
            _ => {}
        }
    }
    if let Some(f) = from {
        out.push((f, f64::INFINITY));
    }
    out
}

/// One agent's timed events and the holds they make, or None where a leg cannot be reached.
fn plan_agent(
    mission: &Mission,
    legs: &[Leg],
    start: usize,
    agent: usize,
    holds: &[Vec<Hold>],
    open: &dyn Fn(usize) -> bool,
) -> Option<Timeline> {
    let id = &mission.agents[agent].id;
    let mut search = Search { mission, agent, holds, intervals: HashMap::new() };
    // Where the agent is: location, the interval it holds there, since when it holds it, and when it
    // is done there so far.
    let first = free(&holds[start], agent, true, mission.capacities[start]);
    let (mut here, mut interval, mut entered, mut now) = (start, *first.first()?, 0.0, 0.0);
    if interval.0 > EPS {
        return None;
    }
    let mut timed: Vec<Timed> = Vec::new();
    let mut own: Vec<(usize, Hold)> = Vec::new();
    // Each leg, then a place to stay for ever once done (where it is, unless others pass later).
    for k in 0..=legs.len() {
        let (to, work) = match legs.get(k) {
            Some(leg) => {
                (Some(leg.to), leg.tasks.iter().map(|&t| mission.attempt_time(id, &mission.tasks[t].id)).sum())
            }
            None => (None, 0.0),
        };
        let fits = |l: usize, arrive: f64, (_, e): (f64, f64)| match to {
            Some(to) => l == to && (arrive + work < e - EPS || e.is_infinite()),
            None => e.is_infinite() && open(l),
        };
        let moves = if fits(here, now, interval) {
            Vec::new()
        } else {
            // Where every place to stay would cut another agent off from a stop, it stays where it
            // can: those planned after it may still find their way (or this order fails).
            let anywhere = |_: usize, _: f64, (_, e): (f64, f64)| e.is_infinite();
            match search.earliest(here, interval, now, to, &fits) {
                Some(moves) => moves,
                None if to.is_none() && anywhere(here, now, interval) => Vec::new(),
                None if to.is_none() => search.earliest(here, interval, now, None, &anywhere)?,
                None => return None,
            }
        };
        for &(from, next, depart, arrive) in &moves {
            timed.push((depart, arrive, Event::Move { agent, from, to: next }));
            own.push((from, Hold { from: entered, to: arrive, agent, start: from == start && entered == 0.0 }));
            (here, entered, now) = (next, depart, arrive);
        }
        if !moves.is_empty() {
            interval = *search.free_at(here).iter().find(|i| i.0 <= entered + EPS && entered < i.1)?;
        }
        for &t in legs.get(k).map_or(&[][..], |l| &l.tasks) {
            let d = mission.attempt_time(id, &mission.tasks[t].id);
            timed.push((now, now + d, Event::Do { agent, task: t }));
            now += d;
        }
    }
    own.push((here, Hold { from: entered, to: f64::INFINITY, agent, start: here == start && entered == 0.0 }));
    Some((timed, own))
}

/// One agent's search in time around the others' holds.
struct Search<'a> {
    mission: &'a Mission,
    agent: usize,
    holds: &'a [Vec<Hold>],
    intervals: HashMap<usize, Vec<(f64, f64)>>,
}

impl Search<'_> {
    fn free_at(&mut self, l: usize) -> Vec<(f64, f64)> {
        let (holds, agent, capacity) = (self.holds, self.agent, self.mission.capacities[l]);
        self.intervals.entry(l).or_insert_with(|| free(&holds[l], agent, false, capacity)).clone()
    }

    /// Dijkstra over (location, free interval) by arrival time from `here` (held in `interval`, done
    /// there at `now`): the moves (from, to, depart, arrive) of the earliest arrival that `fits`,
    /// towards `target` where there is one.
    fn earliest(
        &mut self,
        here: usize,
        interval: (f64, f64),
        now: f64,
        target: Option<usize>,
        fits: &dyn Fn(usize, f64, (f64, f64)) -> bool,
    ) -> Option<Vec<(usize, usize, f64, f64)>> {
        let mission = self.mission;
        let agent = &mission.agents[self.agent];
        let step = |path: usize| agent.speed.map_or(1.0, |s| mission.paths[path].distance / s);
        // Locations from which the target cannot be reached are never entered.
        let guide = target.map(|to| times_from(mission, &agent.id, to));
        if guide.as_ref().is_some_and(|g| g[here].is_infinite()) {
            return None;
        }
        let key = |l: usize, i: (f64, f64)| (l, i.0.to_bits());
        let mut best: HashMap<State, f64> = HashMap::new();
        // The state each was reached from, with the move's departure and arrival.
        let mut parent: HashMap<State, (State, f64, f64)> = HashMap::new();
        let origin = key(here, interval);
        best.insert(origin, now);
        let mut queue = BinaryHeap::from([Reverse((now.to_bits(), here, interval.0.to_bits(), interval.1.to_bits()))]);
        let mut goal = None;
        while let Some(Reverse((bits, l, s, e))) = queue.pop() {
            let (t, iv) = (f64::from_bits(bits), (f64::from_bits(s), f64::from_bits(e)));
            if best.get(&key(l, iv)).is_some_and(|&b| b < t) {
                continue;
            }
            if key(l, iv) != origin && fits(l, t, iv) {
                goal = Some(key(l, iv));
                break;
            }
            for &(next, path) in mission.neighbours(l) {
                if guide.as_ref().is_some_and(|g| g[next].is_infinite()) {
                    continue;
                }
                let d = step(path);
                for j in self.free_at(next) {
                    let depart = f64::max(t, j.0);
                    // Out of this interval in time, into that one before it closes.
                    if depart + d > iv.1 + EPS {
                        break;
                    }
                    if depart + d >= j.1 - EPS {
                        continue;
                    }
                    let arrive = depart + d;
                    let to = key(next, j);
                    if best.get(&to).is_none_or(|&b| arrive < b - EPS) {
                        best.insert(to, arrive);
                        parent.insert(to, (key(l, iv), depart, arrive));
                        queue.push(Reverse((arrive.to_bits(), next, j.0.to_bits(), j.1.to_bits())));
                    }
                }
            }
        }
        let mut at = goal?;
        let mut moves = Vec::new();
        while at != origin {
            let (from, depart, arrive) = parent[&at];
            moves.push((from.0, at.0, depart, arrive));
            at = from;
        }
        moves.reverse();
        Some(moves)
    }
}
