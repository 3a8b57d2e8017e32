//! Prioritised execution of the routes for any number of agents (see the module above).
//!
//! Rounds: each agent in turn takes one step along a shortest way to its next stop into a free
//! location, if it has one; an agent's last step onto a stop that others still head for waits while
//! any other agent can move. A round where nobody moves is a deadlock: the agent whose whole leg costs
//! the least extra travel makes it, entering held locations by pushing their holders along a chain
//! to the nearest free location (each holder one step further), or going round them. Every step of a
//! round brings an agent nearer its stop by (cost, hops), and every deadlock ends with one more leg
//! done, so the execution ends, in a plan or a deadlock no leg can break.

use super::{Event, Held, Leg, Progress, on_shortest_way};
use crate::mission::Mission;
use crate::mission::graph::{Distances, Graph, Length, NO_PARENT, UNREACHABLE, shortest, way_to};
use std::collections::HashMap;

/// How often a leg is planned again around a location that could not be cleared.
const REPLANS: usize = 4;

/// Where the execution stopped: `agent`, on `from` and heading for `target`, must enter `location`,
/// which `holder` keeps.
pub(super) struct Deadlock {
    agent: usize,
    from: usize,
    target: usize,
    location: usize,
    holder: usize,
}

impl Deadlock {
    pub(super) fn held(&self, mission: &Mission, graph: &Graph) -> Held {
        let only_way = self.target == self.location || !graph.reachable(self.from, Some(self.location))[self.target];
        Held {
            agent: mission.agents[self.agent].id.clone(),
            location: graph.locations[self.location].clone(),
            holder: mission.agents[self.holder].id.clone(),
            target: graph.locations[self.target].clone(),
            only_way,
        }
    }
}

/// The plan's events and travel in units, or where it stopped.
pub(super) fn run(
    legs: &[Vec<Leg>],
    starts: &[usize],
    distances: &mut Distances,
) -> Result<(Vec<Event>, u64), Deadlock> {
    let n = starts.len();
    let mut orders: Vec<Vec<usize>> = vec![(0..n).collect(), (0..n).rev().collect()];
    let mut by_legs: Vec<usize> = (0..n).collect();
    by_legs.sort_by_key(|&a| std::cmp::Reverse(legs[a].len()));
    orders.push(by_legs.clone());
    by_legs.reverse();
    orders.push(by_legs);
    let mut best: Option<Result<(Vec<Event>, u64), Deadlock>> = None;
    for order in orders {
        let r = run_in(legs, starts, distances, order);
        match (&best, &r) {
            (None, _) | (Some(Err(_)), Ok(_)) => best = Some(r),
            (Some(Ok((_, b))), Ok((_, t))) if t < b => best = Some(r),
            _ => {}
        }
    }
    best.expect("an order")
}

fn run_in(
    legs: &[Vec<Leg>],
    starts: &[usize],
    distances: &mut Distances,
    order: Vec<usize>,
) -> Result<(Vec<Event>, u64), Deadlock> {
    let graph = distances.graph();
    let mut wanted = vec![0u32; graph.len()];
    for leg in legs.iter().flatten() {
        wanted[leg.to] += 1;
    }
    let mut fleet = Fleet {
        graph,
        order,
        distances,
        state: State { progress: Progress::new(legs, starts, &graph.capacity), wanted, travel: 0 },
        events: Vec::new(),
    };
    for a in 0..starts.len() {
        fleet.arrive(a);
    }
    loop {
        if fleet.state.progress.all_finished() {
            return Ok((fleet.events, fleet.state.travel));
        }
        if !fleet.round() {
            fleet.resolve()?;
        }
    }
}

/// What a failed leg puts back.
#[derive(Clone)]
struct State<'l> {
    progress: Progress<'l>,
    /// Legs not yet done that head for each location, over all agents.
    wanted: Vec<u32>,
    travel: u64,
}

struct Fleet<'a, 'g, 'l> {
    graph: &'g Graph,
    order: Vec<usize>,
    distances: &'a mut Distances<'g>,
    state: State<'l>,
    events: Vec<Event>,
}

impl Fleet<'_, '_, '_> {
    fn agents(&self) -> usize {
        self.state.progress.at.len()
    }

    /// A move into a free location, and the tasks done where it arrives.
    fn step(&mut self, agent: usize, to: usize) {
        let from = self.state.progress.at[agent];
        let cost = self.graph.edges(from).iter().find(|&&(n, _)| n == to).map_or(0, |&(_, c)| c);
        self.state.travel = self.state.travel.saturating_add(cost);
        let before = self.state.progress.leg[agent];
        self.state.progress.step(agent, to, &mut self.events);
        self.count_done(agent, before);
    }

    fn arrive(&mut self, agent: usize) {
        let before = self.state.progress.leg[agent];
        self.state.progress.arrive(agent, &mut self.events);
        self.count_done(agent, before);
    }

    fn count_done(&mut self, agent: usize, before: usize) {
        for leg in &self.state.progress.legs[agent][before..self.state.progress.leg[agent]] {
            self.state.wanted[leg.to] -= 1;
        }
    }

    /// Whether an agent other than `agent` still heads for `location`.
    fn others_want(&self, agent: usize, location: usize) -> bool {
        let p = &self.state.progress;
        let own = p.legs[agent][p.leg[agent]..].iter().filter(|leg| leg.to == location).count() as u32;
        self.state.wanted[location] > own
    }

    /// One step for each agent that has a free one on a shortest way; last steps onto a stop others
    /// want only when nothing else moves. Whether anybody moved.
    fn round(&mut self) -> bool {
        for careful in [true, false] {
            let mut moved = false;
            for i in 0..self.agents() {
                let a = self.order[i];
                if let Some(next) = self.next_step(a, careful) {
                    self.step(a, next);
                    moved = true;
                }
            }
            if moved {
                return true;
            }
        }
        false
    }

    /// The agent's free step on a shortest way to its next stop, preferring a location no other agent
    /// heads for.
    fn next_step(&mut self, agent: usize, careful: bool) -> Option<usize> {
        let target = self.state.progress.target(agent)?;
        let here = self.state.progress.at[agent];
        let last = self.state.progress.leg[agent] + 1 == self.state.progress.legs[agent].len();
        let to = self.distances.to(target);
        let steps: Vec<usize> = self
            .graph
            .edges(here)
            .iter()
            .filter(|&&(n, c)| on_shortest_way(to, here, n, c) && self.state.progress.free(n))
            .map(|&(n, _)| n)
            .collect();
        steps
            .into_iter()
            .filter(|&n| !(careful && last && n == target && self.others_want(agent, n)))
            .min_by_key(|&n| (self.others_want(agent, n), n))
    }

    /// Every agent waits: the leg that costs the least extra travel is made, pushing or going round.
    fn resolve(&mut self) -> Result<(), Deadlock> {
        let mut estimates = HashMap::new();
        let mut legs: Vec<(u64, usize, Vec<usize>)> = (0..self.agents())
            .filter_map(|a| {
                let target = self.state.progress.target(a)?;
                let (cost, path) = self.leg_plan(a, &[], &mut estimates)?;
                let shortest = self.distances.between(self.state.progress.at[a], target).0;
                Some((cost.saturating_sub(shortest), a, path))
            })
            .collect();
        legs.sort_by_key(|(extra, a, _)| (*extra, *a));
        for (_, agent, path) in legs {
            let (saved, events) = (self.state.clone(), self.events.len());
            if self.make_leg(agent, path) {
                return Ok(());
            }
            self.state = saved;
            self.events.truncate(events);
        }
        Err(self.deadlock())
    }

    /// The agent's way to its next stop where entering a held location costs its push: the cost in
    /// units and the locations, from where it stands; `forbidden` are not entered.
    fn leg_plan(
        &mut self,
        agent: usize,
        forbidden: &[usize],
        estimates: &mut HashMap<(usize, usize), Option<u64>>,
    ) -> Option<(u64, Vec<usize>)> {
        let target = self.state.progress.target(agent)?;
        let from = self.state.progress.at[agent];
        let mut labels = vec![(UNREACHABLE, NO_PARENT); self.graph.len()];
        let nothing_avoided = vec![false; self.graph.len()];
        let step = |here: usize, next: usize, cost: u64| {
            if forbidden.contains(&next) {
                return None;
            }
            let p = &self.state.progress;
            if p.free(next) {
                return Some(cost);
            }
            // Pushes that make room for one.
            let pushes = p.count[next] + 1 - p.capacity[next];
            let estimate = *estimates
                .entry((next, here))
                .or_insert_with(|| self.chain_to_free(next, here, &nothing_avoided).map(|(c, _)| c));
            estimate.map(|c| cost.saturating_add(c.saturating_mul(u64::from(pushes))))
        };
        let end = shortest(self.graph, from, &mut labels, step, |here, _, _| here == target)?;
        Some((labels[end].0.0, way_to(&labels, end)))
    }

    /// Makes the agent's leg along `path`, clearing each held location on it; plans again around one
    /// that cannot be cleared. Whether the leg was made (else the state is part-way and is put back).
    fn make_leg(&mut self, agent: usize, mut path: Vec<usize>) -> bool {
        let leg = self.state.progress.leg[agent];
        let mut forbidden = Vec::new();
        let mut i = 1;
        while self.state.progress.leg[agent] == leg {
            let Some(&next) = path.get(i) else { return false };
            if !self.state.progress.free(next) && !self.clear(next, agent, &path[i + 1..]) {
                if forbidden.len() >= REPLANS {
                    return false;
                }
                forbidden.push(next);
                match self.leg_plan(agent, &forbidden, &mut HashMap::new()) {
                    Some((_, p)) => (path, i) = (p, 1),
                    None => return false,
                }
                continue;
            }
            self.step(agent, next);
            i += 1;
        }
        true
    }

    /// Makes room on `location` for `agent` (who stands next to it) by pushing its holders along chains
    /// to free locations, away from the agent's way ahead and later stops where that costs little.
    /// Whether it has room.
    fn clear(&mut self, location: usize, agent: usize, ahead: &[usize]) -> bool {
        let keep = self.state.progress.at[agent];
        let mut avoid = vec![false; self.graph.len()];
        for &l in ahead {
            avoid[l] = true;
        }
        let p = &self.state.progress;
        for leg in &p.legs[agent][p.leg[agent]..] {
            avoid[leg.to] = true;
        }
        while !self.state.progress.free(location) {
            let Some((_, chain)) = self.chain_to_free(location, keep, &avoid) else { return false };
            self.shift(&chain);
        }
        true
    }

    /// Moves one holder of each full location along `chain` (the full location first, a free one
    /// last): each to where the next holder stood, the last into the free location, walking through
    /// free locations between. The holder nearest the free end moves first, so each enters locations
    /// just left or free.
    fn shift(&mut self, chain: &[usize]) {
        let held: Vec<usize> = (0..chain.len() - 1).filter(|&i| !self.state.progress.free(chain[i])).collect();
        for (j, &i) in held.iter().enumerate().rev() {
            let end = held.get(j + 1).copied().unwrap_or(chain.len() - 1);
            let holder = (0..self.agents()).find(|&b| self.state.progress.at[b] == chain[i]).expect("a holder");
            for &to in &chain[i + 1..=end] {
                self.step(holder, to);
            }
        }
    }

    /// The cheapest chain from `location` to a free location, not through `keep` nor a location that
    /// holds more agents than its capacity: its cost and the locations, `location` first. A free location no agent
    /// heads for and outside `avoid` is preferred while it costs at most twice the nearest free one.
    fn chain_to_free(&self, location: usize, keep: usize, avoid: &[bool]) -> Option<(u64, Vec<usize>)> {
        let p = &self.state.progress;
        // Sparse labels: the search stops near `location`, and runs for each push of a large map.
        let mut labels: HashMap<usize, (Length, usize)> = HashMap::new();
        let mut nearest: Option<(Length, usize)> = None;
        let step = |_: usize, next: usize, cost: u64| {
            (next != keep && next != location && p.count[next] <= p.capacity[next]).then_some(cost)
        };
        shortest(self.graph, location, &mut labels, step, |here, length, _| {
            if nearest.is_some_and(|(n, _)| length.0 > n.0.saturating_mul(2) && length > n) {
                return true;
            }
            if here != location && p.free(here) {
                if self.state.wanted[here] == 0 && !avoid[here] {
                    nearest = Some((length, here));
                    return true;
                }
                nearest.get_or_insert((length, here));
            }
            false
        });
        nearest.map(|(length, end)| (length.0, way_to(&labels, end)))
    }

    /// The first agent's blocked step, for the message.
    fn deadlock(&mut self) -> Deadlock {
        let n = self.agents();
        for a in 0..n {
            let Some(target) = self.state.progress.target(a) else { continue };
            let from = self.state.progress.at[a];
            let to = self.distances.to(target).to_vec();
            for &(next, cost) in self.graph.edges(from) {
                if on_shortest_way(&to, from, next, cost)
                    && !self.state.progress.free(next)
                    && let Some(holder) = (0..n).find(|&b| b != a && self.state.progress.at[b] == next)
                {
                    return Deadlock { agent: a, from, target, location: next, holder };
                }
            }
        }
        let a = (0..n).find(|&a| !self.state.progress.finished(a)).expect("an agent with a leg left");
        let from = self.state.progress.at[a];
        let target = self.state.progress.target(a).expect("a leg left");
        Deadlock { agent: a, from, target, location: target, holder: a }
    }
}
