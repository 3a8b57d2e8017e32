//! A lower bound on the travel of every plan of a mission, cheap enough to compute always: the gap an
//! anytime plan states when no optimal solve finished.

use crate::mission::Mission;
use crate::mission::graph::Graph;

/// The larger of two bounds that hold for every plan (C1-C5), in the mission's distance (the graph's
/// units round distances down, so a bound in units is a bound in distance):
/// - every task location is entered by as many agents as its tasks need beyond the agents that start
///   there (the fewest agents whose capabilities cover them), each by a move of its own that costs at
///   least the least path ending there;
/// - some agent does each task, so some agent travels at least the least distance from its start to
///   the task's location, over the agents that may do the task.
pub fn travel_lower_bound(mission: &Mission, graph: &Graph) -> f64 {
    graph.scaling.distance(lower_bound_units(mission, graph))
}

/// The same bound in the graph's units.
pub fn lower_bound_units(mission: &Mission, graph: &Graph) -> u64 {
    let location = |id: &str| graph.index(id).expect("a mission's location");
    let reach = crate::mission::Reach::new(mission);
    let mut at: std::collections::BTreeMap<usize, Vec<&str>> = Default::default();
    for t in &mission.tasks {
        at.entry(location(&t.location)).or_default().push(&t.id);
    }
    let entering: u64 = at
        .iter()
        .filter_map(|(&l, tasks)| {
            let here = &graph.locations[l];
            let starters: Vec<&str> =
                mission.agents.iter().filter(|a| &a.location == here).map(|a| a.id.as_str()).collect();
            let left: Vec<&str> =
                tasks.iter().copied().filter(|t| !starters.iter().any(|a| mission.can_allocate(a, t))).collect();
            let profiles: Vec<Vec<bool>> = mission
                .agents
                .iter()
                .filter(|a| &a.location != here)
                .map(|a| left.iter().map(|t| reach.may_do(&a.id, t)).collect())
                .collect();
            let cheapest = graph.edges(l).iter().map(|&(_, c)| c).min()?;
            Some(cheapest.saturating_mul(cover(&profiles, left.len())))
        })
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

/// The fewest profiles (each the tasks one agent may do) whose union is all `n` tasks; 0 for none,
/// and 1 where there are too many distinct profiles to try every set (a bound stays a bound).
fn cover(profiles: &[Vec<bool>], n: usize) -> u64 {
    if n == 0 {
        return 0;
    }
    let mut distinct: Vec<&Vec<bool>> = profiles.iter().filter(|p| p.iter().any(|&x| x)).collect();
    distinct.sort();
    distinct.dedup();
    // A profile within another never helps a cover.
    let maximal: Vec<&Vec<bool>> = distinct
        .iter()
        .copied()
        .filter(|p| !distinct.iter().any(|q| q != p && p.iter().zip(q.iter()).all(|(&a, &b)| !a || b)))
        .collect();
    if maximal.len() > 12 {
        return 1;
    }
    let covers = |set: usize| (0..n).all(|t| (0..maximal.len()).any(|i| set & (1 << i) != 0 && maximal[i][t]));
    (1..=maximal.len() as u32)
        .find(|&k| (0..1usize << maximal.len()).any(|set| set.count_ones() == k && covers(set)))
        .map_or(1, u64::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(name: &str) -> Mission {
        crate::testing::spec(name)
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

    #[test]
    fn a_location_whose_tasks_no_one_agent_can_all_do_is_entered_by_as_many_as_cover_them() {
        // t1 (workers only) and t2 (robots only) on l9: a worker and a robot must each enter it.
        let mut spec = mission("vineyard").to_spec();
        let t2 = spec.tasks.iter_mut().find(|t| t.id == "t2").unwrap();
        t2.instances.push(crate::mission::TaskInstanceSpec {
            id: "t2l9".into(),
            location: "l9".into(),
            optional: false,
        });
        let t1 = spec.tasks.iter_mut().find(|t| t.id == "t1").unwrap();
        t1.instances.push(crate::mission::TaskInstanceSpec {
            id: "t1l9".into(),
            location: "l9".into(),
            optional: false,
        });
        let m = Mission::from_spec("v", &spec).unwrap();
        let before = travel_lower_bound(&mission("vineyard"), &Graph::new(&mission("vineyard")));
        assert_eq!(travel_lower_bound(&m, &Graph::new(&m)), before + 1.0);
        assert_eq!(cover(&[vec![true, false], vec![false, true], vec![true, false]], 2), 2);
        assert_eq!(cover(&[vec![true, true], vec![false, true]], 2), 1);
        assert_eq!(cover(&[], 0), 0);
    }
}
