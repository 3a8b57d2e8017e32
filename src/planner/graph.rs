//! The mission's locations and paths as a graph with integer travel (each distance scaled exactly, as
//! the classical encoding does), and its shortest paths: the distances of the routing problem and the
//! moves that realise a route.

use crate::error::Result;
use crate::spec::Mission;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

#[derive(Debug, Clone)]
pub struct Graph {
    pub locations: Vec<String>,
    index: HashMap<String, usize>,
    /// (neighbour, integer cost) of each location.
    adjacent: Vec<Vec<(usize, u64)>>,
    /// Distances times this are the integer costs.
    pub scale: u64,
}

/// Shortest paths from one location: (cost, penalty) least in that order, and each one's predecessor.
pub struct Tree {
    best: Vec<Option<(u64, u64)>>,
    previous: Vec<Option<usize>>,
}

impl Tree {
    pub fn cost(&self, to: usize) -> Option<u64> {
        self.best[to].map(|(c, _)| c)
    }

    /// The locations after the source on the way to `to` (empty for the source itself).
    pub fn path(&self, to: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut here = to;
        while let Some(before) = self.previous[here] {
            path.push(here);
            here = before;
        }
        path.reverse();
        path
    }
}

impl Graph {
    /// The mission's graph, or the reason its distances have no exact integer form.
    pub fn new(mission: &Mission) -> Result<Graph> {
        let (scale, costs) = crate::pddl::classical::integer_costs(mission)?;
        let index: HashMap<String, usize> = mission.locations.iter().enumerate().map(|(i, l)| (l.clone(), i)).collect();
        let mut adjacent = vec![Vec::new(); mission.locations.len()];
        for (p, &c) in mission.paths.iter().zip(&costs) {
            let (a, b) = (index[&p.from], index[&p.to]);
            adjacent[a].push((b, c));
            adjacent[b].push((a, c));
        }
        Ok(Graph { locations: mission.locations.clone(), index, adjacent, scale })
    }

    pub fn index(&self, location: &str) -> Option<usize> {
        self.index.get(location).copied()
    }

    pub fn neighbours(&self, location: usize) -> impl Iterator<Item = usize> + '_ {
        self.adjacent[location].iter().map(|&(n, _)| n)
    }

    pub fn cost(&self, from: usize, to: usize) -> Option<u64> {
        self.adjacent[from].iter().find(|&&(n, _)| n == to).map(|&(_, c)| c)
    }

    /// Dijkstra from `source`; among paths of equal cost, the one whose entered locations add the least
    /// `penalty` (a way around the locations other agents stand on or need).
    pub fn shortest_from(&self, source: usize, penalty: impl Fn(usize) -> u64) -> Tree {
        let n = self.locations.len();
        let mut best: Vec<Option<(u64, u64)>> = vec![None; n];
        let mut previous = vec![None; n];
        best[source] = Some((0, 0));
        let mut queue = BinaryHeap::from([Reverse(((0u64, 0u64), source))]);
        while let Some(Reverse((key, here))) = queue.pop() {
            if best[here].is_some_and(|b| b < key) {
                continue;
            }
            for &(next, cost) in &self.adjacent[here] {
                let through = (key.0 + cost, key.1 + penalty(next));
                if best[next].is_none_or(|b| through < b) {
                    best[next] = Some(through);
                    previous[next] = Some(here);
                    queue.push(Reverse((through, next)));
                }
            }
        }
        Tree { best, previous }
    }
}
