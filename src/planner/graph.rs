//! The mission's locations and paths as a graph with integer travel (each distance scaled exactly, as
//! the classical encoding does), and its least costs: the distances of the routing problem and the
//! shortest-path steps that realise a route.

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

    /// Dijkstra's least cost from `source` to each location (None: unreachable).
    pub fn costs_from(&self, source: usize) -> Vec<Option<u64>> {
        let mut best: Vec<Option<u64>> = vec![None; self.locations.len()];
        best[source] = Some(0);
        let mut queue = BinaryHeap::from([Reverse((0u64, source))]);
        while let Some(Reverse((cost, here))) = queue.pop() {
            if best[here].is_some_and(|b| b < cost) {
                continue;
            }
            for &(next, step) in &self.adjacent[here] {
                let through = cost + step;
                if best[next].is_none_or(|b| through < b) {
                    best[next] = Some(through);
                    queue.push(Reverse((through, next)));
                }
            }
        }
        best
    }
}
