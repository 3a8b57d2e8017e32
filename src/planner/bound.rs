//! A lower bound on the travel of every plan of a mission, cheap enough to compute always: the gap an
//! anytime plan states when no optimal solve finished.

use crate::spec::Mission;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// The larger of two bounds that hold for every plan (C1-C5):
/// - every task location no agent starts on is entered by some move, moves entering different
///   locations are different moves, and each costs at least the shortest path ending there;
/// - some agent does each task, so some agent travels at least the shortest distance from its start to
///   the task's location, over the agents that may do the task.
pub fn travel_lower_bound(mission: &Mission) -> f64 {
    let starts: Vec<&str> = mission.agents.iter().map(|a| a.location.as_str()).collect();
    let mut task_locations: Vec<&str> = mission.tasks.iter().map(|t| t.location.as_str()).collect();
    task_locations.sort_unstable();
    task_locations.dedup();
    let entering: f64 = task_locations
        .iter()
        .filter(|l| !starts.contains(l))
        .map(|l| {
            mission
                .paths
                .iter()
                .filter(|p| p.from == *l || p.to == *l)
                .map(|p| p.distance)
                .fold(f64::INFINITY, f64::min)
        })
        .filter(|d| d.is_finite())
        .sum();
    let from_start: HashMap<&str, HashMap<&str, f64>> =
        mission.agents.iter().map(|a| (a.id.as_str(), shortest_from(mission, &a.location))).collect();
    let farthest = mission
        .tasks
        .iter()
        .filter_map(|t| {
            mission
                .agents
                .iter()
                .filter(|a| mission.can_allocate(&a.id, &t.id))
                .filter_map(|a| from_start[a.id.as_str()].get(t.location.as_str()).copied())
                .reduce(f64::min)
        })
        .fold(0.0, f64::max);
    entering.max(farthest)
}

/// Dijkstra's shortest distances from `start` along the mission's (bidirectional) paths.
fn shortest_from<'a>(mission: &'a Mission, start: &'a str) -> HashMap<&'a str, f64> {
    let mut best: HashMap<&str, f64> = HashMap::from([(start, 0.0)]);
    // Distances are positive doubles, whose bits order as the numbers do.
    let mut queue = BinaryHeap::from([Reverse((0f64.to_bits(), start))]);
    while let Some(Reverse((bits, here))) = queue.pop() {
        let d = f64::from_bits(bits);
        if best.get(here).is_some_and(|&b| b < d) {
            continue;
        }
        for p in &mission.paths {
            let next = match (p.from == here, p.to == here) {
                (true, _) => p.to.as_str(),
                (_, true) => p.from.as_str(),
                _ => continue,
            };
            let through = d + p.distance;
            if best.get(next).is_none_or(|&b| through < b) {
                best.insert(next, through);
                queue.push(Reverse((through.to_bits(), next)));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(name: &str) -> Mission {
        Mission::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("specs/{name}.json"))).unwrap()
    }

    #[test]
    fn the_vineyard_bound_counts_each_task_location_entered() {
        // Tasks on l4, l6, l7, l9 (and more); every agent starts on l1; unit distances.
        let m = mission("vineyard");
        let mut locations: Vec<&str> = m.tasks.iter().map(|t| t.location.as_str()).collect();
        locations.sort_unstable();
        locations.dedup();
        assert_eq!(travel_lower_bound(&m), locations.len() as f64);
    }

    #[test]
    fn shortest_paths_follow_the_grid() {
        let m = mission("vineyard");
        let d = shortest_from(&m, "l1");
        assert_eq!(d["l1"], 0.0);
        assert_eq!(d["l9"], 4.0);
    }
}
