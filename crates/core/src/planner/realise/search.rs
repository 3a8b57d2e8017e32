//! The exhaustive search (see the module above): A* over joint states, a state being every agent's
//! location and next leg. A move takes one agent along one path into a location below its capacity; tasks
//! are done on arrival (a plan gains nothing by waiting with them). The heuristic, each agent's travel
//! along shortest ways through the stops it has left, never overestimates and never drops by more
//! than a move costs, so the first plan taken from the queue travels least, and when the search stops
//! early every plan still travels at least the least estimate left in the queue.

use super::{Leg, Limits};
use crate::mission::graph::{Distances, UNREACHABLE};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::rc::Rc;

pub(super) enum Result {
    /// A plan of least travel (in units) within the bound: the moves, as (agent, to).
    Found { moves: Vec<(usize, usize)>, travel: u64 },
    /// No plan travels at most the bound.
    Exhausted,
    /// Stopped at the bound of states or time: every plan travels at least `open`.
    GaveUp { open: u64 },
}

pub(super) struct Outcome {
    pub result: Result,
    pub states: usize,
}

/// How a state was reached.
struct Node {
    parent: u32,
    agent: u16,
    to: u16,
    g: u64,
}

/// The root's parent.
const ROOT: u32 = u32::MAX;

/// Plans of at most `below` units of travel, within `limits`.
pub(super) fn run(
    legs: &[Vec<Leg>],
    starts: &[usize],
    distances: &mut Distances,
    below: u64,
    limits: &Limits,
) -> Outcome {
    let graph = distances.graph();
    let n = starts.len();
    if graph.len() > usize::from(u16::MAX) || legs.iter().any(|l| l.len() >= usize::from(u16::MAX)) || n == 0 {
        return Outcome { result: Result::GaveUp { open: 0 }, states: 0 };
    }
    // remaining[a][i]: agent a's travel through its legs from leg i on, standing at leg i-1's stop.
    let mut remaining: Vec<Vec<u64>> = Vec::with_capacity(n);
    for own in legs {
        let mut rest = vec![0u64; own.len() + 1];
        for i in (1..own.len()).rev() {
            let d = distances.between(own[i - 1].to, own[i].to);
            rest[i] = if d == UNREACHABLE { u64::MAX } else { rest[i + 1].saturating_add(d.0) };
        }
        remaining.push(rest);
    }
    let mut to: HashMap<usize, Vec<u64>> = HashMap::new();
    for leg in legs.iter().flatten() {
        to.entry(leg.to).or_insert_with(|| distances.to(leg.to).iter().map(|l| l.0).collect());
    }
    // An agent's estimate at `at` with `leg` next.
    let estimate = |a: usize, at: usize, leg: usize| -> u64 {
        match legs[a].get(leg) {
            None => 0,
            Some(l) => to[&l.to][at].saturating_add(remaining[a][leg + 1]),
        }
    };
    let advance = |a: usize, at: usize, mut leg: usize| {
        while legs[a].get(leg).is_some_and(|l| l.to == at) {
            leg += 1;
        }
        leg
    };

    let root: Rc<[u16]> =
        starts.iter().map(|&s| s as u16).chain((0..n).map(|a| advance(a, starts[a], 0) as u16)).collect();
    let h0 = (0..n).map(|a| estimate(a, starts[a], usize::from(root[n + a]))).fold(0u64, u64::saturating_add);
    if h0 > below {
        return Outcome { result: Result::Exhausted, states: 1 };
    }
    let mut nodes = vec![Node { parent: ROOT, agent: 0, to: 0, g: 0 }];
    let mut keys = vec![root.clone()];
    let mut index: HashMap<Rc<[u16]>, u32> = HashMap::from([(root, 0)]);
    let mut queue = BinaryHeap::from([Reverse((h0, Reverse(0u64), 0u32))]);
    let mut pops = 0usize;
    while let Some(Reverse((f, Reverse(g), i))) = queue.pop() {
        if nodes[i as usize].g < g {
            continue;
        }
        pops += 1;
        if pops.is_multiple_of(256) && limits.deadline.passed() {
            return Outcome { result: Result::GaveUp { open: f }, states: nodes.len() };
        }
        let state = keys[i as usize].clone();
        if (0..n).all(|a| usize::from(state[n + a]) >= legs[a].len()) {
            let mut moves = Vec::new();
            let mut at = i;
            while nodes[at as usize].parent != ROOT {
                let node = &nodes[at as usize];
                moves.push((usize::from(node.agent), usize::from(node.to)));
                at = node.parent;
            }
            moves.reverse();
            return Outcome { result: Result::Found { moves, travel: g }, states: nodes.len() };
        }
        let h = f - g;
        for a in 0..n {
            let (here, leg) = (usize::from(state[a]), usize::from(state[n + a]));
            let before = estimate(a, here, leg);
            for &(next, cost) in graph.edges(here) {
                let there = state[..n].iter().filter(|&&l| usize::from(l) == next).count();
                if there >= graph.capacity[next] as usize {
                    continue;
                }
                let leg_next = advance(a, next, leg);
                let g_next = g.saturating_add(cost);
                let h_next = (h - before).saturating_add(estimate(a, next, leg_next));
                let f_next = g_next.saturating_add(h_next);
                if f_next > below {
                    continue;
                }
                let mut key = state.to_vec();
                key[a] = next as u16;
                key[n + a] = leg_next as u16;
                let key: Rc<[u16]> = key.into();
                let j = match index.get(&key) {
                    Some(&j) if nodes[j as usize].g <= g_next => continue,
                    Some(&j) => {
                        nodes[j as usize] = Node { parent: i, agent: a as u16, to: next as u16, g: g_next };
                        j
                    }
                    None => {
                        if nodes.len() >= limits.states {
                            return Outcome { result: Result::GaveUp { open: f }, states: nodes.len() };
                        }
                        nodes.push(Node { parent: i, agent: a as u16, to: next as u16, g: g_next });
                        keys.push(key.clone());
                        index.insert(key, (nodes.len() - 1) as u32);
                        (nodes.len() - 1) as u32
                    }
                };
                queue.push(Reverse((f_next, Reverse(g_next), j)));
            }
        }
    }
    Outcome { result: Result::Exhausted, states: nodes.len() }
}
