//! The mission's roadmap as a graph with integer travel, with the house's one shortest-path search
//! ([`shortest`]) and one reachability ([`reach`]): the distances of the routing problem, the
//! admissible bounds, the moves that realise a route, and which locations an agent can get to.
//!
//! Distances become whole units by [`Scaling`]: exactly (times a power of ten) where every distance
//! allows it, else rounded down at a resolution relative to the largest distance, so that a least
//! travel in units stays a lower bound on the true one. Shortest paths order by (cost, hops): with
//! paths of distance 0 a step along a shortest path still brings an agent one hop nearer, which is
//! what makes a walk along them end.

use crate::mission::Mission;
use crate::template::number;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Units per distance when distances are rounded: the largest path is this many units, so a rounding
/// costs at most 10^-9 of the largest distance per move.
pub const RESOLUTION: f64 = 1e9;

/// The most decimals an exact scaling takes, and the largest distance in units it allows: beyond
/// either, distances are rounded at [`RESOLUTION`].
const EXACT_DECIMALS: usize = 9;
const EXACT_MAX_UNITS: f64 = 1e12;

/// How the mission's distances become whole units of travel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Units per unit of distance.
    pub units: f64,
    /// Every distance times `units` is whole: travel in units is the travel, exactly. Otherwise each
    /// distance is rounded down, and a plan's travel exceeds its units by less than one unit per move.
    pub exact: bool,
}

/// Why the mission's distances have no exact scaling within limits: the path (its index) that needs
/// more decimals, or that grows past the largest number of units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unfit {
    Decimals { path: usize },
    Units { path: usize, units: f64 },
}

/// The decimals of a distance as it is written (its shortest round-trip form, as the spec holds it).
fn decimals(distance: f64) -> usize {
    number(distance).split_once('.').map_or(0, |(_, f)| f.len())
}

impl Scaling {
    /// The exact scaling (10^k, k the fewest decimals that make every distance whole) where it fits,
    /// else rounding down at [`RESOLUTION`] units for the largest distance. The cost objective adds
    /// expected costs, which are seldom whole at any power of ten: its units are rounded down at the
    /// resolution of the largest distance or assignment.
    pub fn of(mission: &Mission) -> Scaling {
        let largest = mission.paths.iter().map(|p| p.distance).fold(0.0, f64::max);
        let objective = mission.requirements.objective;
        if objective.adds_cost() {
            let assignments = mission
                .agents
                .iter()
                .flat_map(|a| mission.tasks.iter().filter_map(|t| objective.assignment(mission, &a.id, &t.id)));
            let largest = assignments.fold(largest, f64::max);
            if largest > 0.0 {
                return Scaling { units: RESOLUTION / largest, exact: false };
            }
        }
        Scaling::exact(mission, EXACT_DECIMALS, EXACT_MAX_UNITS)
            .unwrap_or(Scaling { units: RESOLUTION / largest, exact: false })
    }

    /// The exact scaling with at most `decimals` decimals and every distance at most `max_units`
    /// units (an engine with integer costs), or the first path that does not fit.
    pub fn exact(mission: &Mission, decimals_at_most: usize, max_units: f64) -> Result<Scaling, Unfit> {
        let mut k = 0;
        for (path, p) in mission.paths.iter().enumerate() {
            let d = decimals(p.distance);
            if d > decimals_at_most {
                return Err(Unfit::Decimals { path });
            }
            k = k.max(d);
        }
        let units = 10f64.powi(k as i32);
        match mission.paths.iter().position(|p| p.distance * units > max_units) {
            Some(path) => Err(Unfit::Units { path, units }),
            None => Ok(Scaling { units, exact: true }),
        }
    }

    /// A distance in whole units: exact, or rounded down.
    pub fn cost(&self, distance: f64) -> u64 {
        let scaled = distance * self.units;
        if self.exact { scaled.round() as u64 } else { scaled.floor() as u64 }
    }

    /// Units back in the mission's distance.
    pub fn distance(&self, units: u64) -> f64 {
        units as f64 / self.units
    }

    /// How far a travel of `moves` moves may be above its units, in the mission's distance: 0 when exact.
    pub fn tolerance(&self, moves: usize) -> f64 {
        if self.exact { 0.0 } else { moves as f64 / self.units }
    }
}

/// A shortest way's length: its cost in units, then its hops.
pub type Length = (u64, u32);

/// The length of no way: unreachable.
pub const UNREACHABLE: Length = (u64::MAX, u32::MAX);

/// Adds a step of `cost` to a length (unreachable stays unreachable).
pub fn extend(length: Length, cost: u64) -> Length {
    if length == UNREACHABLE { UNREACHABLE } else { (length.0.saturating_add(cost), length.1.saturating_add(1)) }
}

#[derive(Debug, Clone)]
pub struct Graph {
    pub locations: Vec<String>,
    index: HashMap<String, usize>,
    /// (neighbour, integer cost) of each location; paths go both ways.
    adjacent: Vec<Vec<(usize, u64)>>,
    pub scaling: Scaling,
    /// How many agents each location holds at once (the mission's).
    pub capacity: Vec<u32>,
}

impl Graph {
    pub fn new(mission: &Mission) -> Graph {
        let scaling = Scaling::of(mission);
        let index: HashMap<String, usize> = mission.locations.iter().enumerate().map(|(i, l)| (l.clone(), i)).collect();
        let mut adjacent = vec![Vec::new(); mission.locations.len()];
        for p in &mission.paths {
            let (a, b, c) = (index[&p.from], index[&p.to], scaling.cost(p.distance));
            adjacent[a].push((b, c));
            adjacent[b].push((a, c));
        }
        Graph { locations: mission.locations.clone(), index, adjacent, scaling, capacity: mission.capacities.clone() }
    }

    pub fn len(&self) -> usize {
        self.locations.len()
    }

    pub fn is_empty(&self) -> bool {
        self.locations.is_empty()
    }

    pub fn index(&self, location: &str) -> Option<usize> {
        self.index.get(location).copied()
    }

    /// (neighbour, cost) of a location.
    pub fn edges(&self, location: usize) -> &[(usize, u64)] {
        &self.adjacent[location]
    }

    pub fn neighbours(&self, location: usize) -> impl Iterator<Item = usize> + '_ {
        self.adjacent[location].iter().map(|&(n, _)| n)
    }

    /// The shortest lengths from `source` to every location (paths go both ways, so also to `source`
    /// from every location).
    pub fn lengths_from(&self, source: usize) -> Vec<Length> {
        let mut labels = vec![(UNREACHABLE, NO_PARENT); self.len()];
        shortest(self, source, &mut labels, |_, _, cost| Some(cost), |_, _, _| false);
        labels.into_iter().map(|(length, _)| length).collect()
    }

    /// The least costs in units from `source` (None: unreachable).
    pub fn costs_from(&self, source: usize) -> Vec<Option<u64>> {
        self.lengths_from(source).into_iter().map(|l| (l != UNREACHABLE).then_some(l.0)).collect()
    }

    /// The locations reachable from `source`, without entering `avoid` where given.
    pub fn reachable(&self, source: usize, avoid: Option<usize>) -> Vec<bool> {
        reach(self.len(), source, avoid, |here| self.neighbours(here))
    }
}

/// The locations reachable from `source` in a graph of `size` locations whose neighbours are
/// `neighbours`, without entering `avoid` where given (`source` itself always is).
pub fn reach<I: IntoIterator<Item = usize>>(
    size: usize,
    source: usize,
    avoid: Option<usize>,
    neighbours: impl Fn(usize) -> I,
) -> Vec<bool> {
    let mut seen = vec![false; size];
    if let Some(a) = avoid {
        seen[a] = true;
    }
    seen[source] = true;
    let mut stack = vec![source];
    while let Some(here) = stack.pop() {
        for n in neighbours(here) {
            if !seen[n] {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    if let Some(a) = avoid.filter(|&a| a != source) {
        seen[a] = false;
    }
    seen
}

/// The parent of a location no search has reached, or of the source.
pub const NO_PARENT: usize = usize::MAX;

/// Where a shortest-path search keeps each location's label: its best length so far and the location
/// it was reached from. Dense for searches that cover the map, sparse for ones that stop near their
/// source on a large map.
pub trait Labels {
    fn label(&self, at: usize) -> (Length, usize);
    fn set(&mut self, at: usize, label: (Length, usize));
}

impl Labels for Vec<(Length, usize)> {
    fn label(&self, at: usize) -> (Length, usize) {
        self[at]
    }

    fn set(&mut self, at: usize, label: (Length, usize)) {
        self[at] = label;
    }
}

impl Labels for HashMap<usize, (Length, usize)> {
    fn label(&self, at: usize) -> (Length, usize) {
        self.get(&at).copied().unwrap_or((UNREACHABLE, NO_PARENT))
    }

    fn set(&mut self, at: usize, label: (Length, usize)) {
        self.insert(at, label);
    }
}

/// The house's shortest-path search: Dijkstra's on (cost, hops) from `source`, which `labels` must
/// hold as unreached. `step(here, next, cost)` is what moving along a path of `cost` costs (None: the
/// move is not taken); `settle(here, length, labels)` is told each location once, in order of length,
/// and stops the search by returning true, which then returns that location.
pub fn shortest<L: Labels>(
    graph: &Graph,
    source: usize,
    labels: &mut L,
    mut step: impl FnMut(usize, usize, u64) -> Option<u64>,
    mut settle: impl FnMut(usize, Length, &L) -> bool,
) -> Option<usize> {
    labels.set(source, ((0, 0), NO_PARENT));
    let mut queue = BinaryHeap::from([Reverse(((0u64, 0u32), source))]);
    while let Some(Reverse((length, here))) = queue.pop() {
        if labels.label(here).0 < length {
            continue;
        }
        if settle(here, length, labels) {
            return Some(here);
        }
        for &(next, cost) in graph.edges(here) {
            let Some(cost) = step(here, next, cost) else { continue };
            let through = extend(length, cost);
            if through < labels.label(next).0 {
                labels.set(next, (through, here));
                queue.push(Reverse((through, next)));
            }
        }
    }
    None
}

/// The way a search found from its source to `end`, source first.
pub fn way_to<L: Labels>(labels: &L, end: usize) -> Vec<usize> {
    let mut way = vec![end];
    loop {
        let parent = labels.label(*way.last().expect("a location")).1;
        if parent == NO_PARENT {
            break;
        }
        way.push(parent);
    }
    way.reverse();
    way
}

/// Shortest lengths to each target asked for, computed once a target.
#[derive(Debug)]
pub struct Distances<'a> {
    graph: &'a Graph,
    to: HashMap<usize, Vec<Length>>,
}

impl<'a> Distances<'a> {
    pub fn new(graph: &'a Graph) -> Distances<'a> {
        Distances { graph, to: HashMap::new() }
    }

    pub fn graph(&self) -> &'a Graph {
        self.graph
    }

    /// The shortest length from every location to `target`.
    pub fn to(&mut self, target: usize) -> &[Length] {
        let graph = self.graph;
        self.to.entry(target).or_insert_with(|| graph.lengths_from(target))
    }

    /// The shortest length between two locations.
    pub fn between(&mut self, from: usize, to: usize) -> Length {
        self.to(to)[from]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(distances: &[f64]) -> Mission {
        let n = distances.len() + 1;
        let spec = serde_json::json!({
            "locations": (0..n).map(|i| serde_json::json!({"id": format!("l{i}")})).collect::<Vec<_>>(),
            "paths": distances.iter().enumerate().map(|(i, d)| serde_json::json!(
                {"start_location": format!("l{i}"), "end_location": format!("l{}", i + 1), "distance": d})).collect::<Vec<_>>(),
            "tasks": [{"id": "k", "instances": [{"id": "t", "location": "l1"}]}],
            "agents": [{"id": "a", "type": "robot", "initial_location": "l0",
                "tasks": [{"type": "k", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 1}]}],
            "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}
        });
        Mission::parse("line", &spec.to_string()).unwrap()
    }

    #[test]
    fn distances_scale_exactly_where_they_can_and_round_down_at_the_resolution_where_not() {
        let exact = Scaling::of(&line(&[1.25, 2.0, 0.5]));
        assert_eq!((exact.units, exact.exact), (100.0, true));
        assert_eq!(exact.cost(1.25), 125);
        // Seven decimals and a whole distance above 10^6 both scale exactly now.
        assert_eq!(Scaling::of(&line(&[12.3456789, 1.0])), Scaling { units: 1e7, exact: true });
        assert_eq!(Scaling::of(&line(&[2_000_000.0, 1.0])), Scaling { units: 1.0, exact: true });
        // A third and a huge distance round down: the largest is RESOLUTION units.
        let third = Scaling::of(&line(&[1.0 / 3.0, 1.0]));
        assert!(!third.exact);
        assert_eq!(third.cost(1.0), 1_000_000_000);
        assert_eq!(third.cost(1.0 / 3.0), 333_333_333);
        let huge = Scaling::of(&line(&[1e200, 1.0]));
        assert_eq!((huge.cost(1e200), huge.cost(1.0), huge.exact), (1_000_000_000, 0, false));
        assert_eq!(huge.tolerance(3), 3.0 / huge.units);
    }

    #[test]
    fn shortest_lengths_count_hops_after_cost_so_zero_distances_still_lead_somewhere() {
        let m = line(&[0.0, 0.0, 1.0]);
        let g = Graph::new(&m);
        let to_l3 = g.lengths_from(3);
        assert_eq!(to_l3, vec![(1, 3), (1, 2), (1, 1), (0, 0)]);
        assert_eq!(g.costs_from(0), vec![Some(0), Some(0), Some(0), Some(1)]);
    }
}
