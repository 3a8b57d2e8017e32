//! A lower bound on the travel of every plan of a mission, cheap enough to compute always: the gap an
//! anytime plan states when no optimal solve finished.

use super::graph::Graph;
use crate::spec::Mission;

/// The larger of two bounds that hold for every plan (C1-C5), in the mission's distance (the graph's
/// units round distances down, so a bound in units is a bound in distance):
/// - every task location no agent starts on is entered by some move, moves entering different
///   locations are different moves, and each costs at least the least path ending there;
/// - some agent does each task, so some agent travels at least the least distance from its start to
///   the task's location, over the agents that may do the task.
pub fn travel_lower_bound(mission: &Mission, graph: &Graph) -> f64 {
    graph.scaling.distance(lower_bound_units(mission, graph))
}

/// The same bound in the graph's units.
pub fn lower_bound_units(mission: &Mission, graph: &Graph) -> u64 {
    let location = |id: &str| graph.index(id).expect("a mission's location");
    let mut starts = vec![false; graph.len()];
    for a in &mission.agents {
        starts[location(&a.location)] = true;
    }
    let mut task_locations: Vec<usize> = mission.tasks.iter().map(|t| location(&t.location)).collect();
    task_locations.sort_unstable();
    task_locations.dedup();
    let entering: u64 = task_locations
        .iter()
        .filter(|&&l| !starts[l])
        .filter_map(|&l| graph.edges(l).iter().map(|&(_, c)| c).min())
        .fold(0, u64::saturating_add);
    let mut from_start: std::collections::HashMap<usize, Vec<Option<u64>>> = Default::default();
    let farthest = mission
        .tasks
        .iter()
        .filter_map(|t| {
            mission
                .agents
                .iter()
                .filter(|a| mission.can_allocate(&a.id, &t.id))
                .filter_map(|a| {
                    let start = location(&a.location);
                    from_start.entry(start).or_insert_with(|| graph.costs_from(start))[location(&t.location)]
                })
                .min()
        })
        .max()
        .unwrap_or(0);
    entering.max(farthest)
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
        assert_eq!(travel_lower_bound(&m, &Graph::new(&m)), locations.len() as f64);
    }
}
