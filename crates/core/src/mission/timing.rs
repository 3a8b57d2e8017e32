//! How long an agent takes to get about: the least time from a location to every other, each move
//! as long as `Mission::move_time` says (a path's distance over the agent's speed, else one unit).

use super::Mission;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The least time `agent` needs from `source` to each location (by place in `locations`; infinite
/// where unreachable).
pub fn times_from(mission: &Mission, agent: &str, source: usize) -> Vec<f64> {
    let speed = mission.agent(agent).and_then(|a| a.speed);
    let step = |path: usize| speed.map_or(1.0, |s| mission.paths[path].distance / s);
    let mut time = vec![f64::INFINITY; mission.locations.len()];
    time[source] = 0.0;
    // Times are non-negative: ordered by their bits, as whole numbers are.
    let mut queue = BinaryHeap::from([Reverse((0u64, source))]);
    while let Some(Reverse((bits, here))) = queue.pop() {
        let t = f64::from_bits(bits);
        if t > time[here] {
            continue;
        }
        for &(next, path) in mission.neighbours(here) {
            let arrive = t + step(path);
            if arrive < time[next] {
                time[next] = arrive;
                queue.push(Reverse((arrive.to_bits(), next)));
            }
        }
    }
    time
}

/// Units of time per time unit where moves or attempts take other than whole units: the longest
/// move or attempt is this many, so a rounding costs at most 10^-6 of it.
pub const RESOLUTION: f64 = 1e6;

/// How the mission's times become whole units: exactly where every move and attempt takes one unit
/// (the paper's), else rounded down at [`RESOLUTION`] of the longest.
pub fn units(mission: &Mission) -> crate::mission::graph::Scaling {
    use crate::mission::graph::Scaling;
    if !mission.is_timed() {
        return Scaling { units: 1.0, exact: true };
    }
    let longest_move = mission
        .agents
        .iter()
        .map(|a| a.speed.map_or(1.0, |s| mission.paths.iter().map(|p| p.distance).fold(0.0, f64::max) / s))
        .fold(0.0, f64::max);
    let longest = mission
        .agents
        .iter()
        .flat_map(|a| a.capabilities.iter().map(|c| c.duration.unwrap_or(1.0)))
        .fold(longest_move, f64::max);
    if longest > 0.0 {
        Scaling { units: RESOLUTION / longest, exact: false }
    } else {
        Scaling { units: 1.0, exact: true }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_follow_the_speed_or_count_moves() {
        // l0 -4- l1 -1- l2, and l0 -10- l2: the fast way by distance is the long way round in moves.
        let spec = r#"{"locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}],
            "paths": [{"start_location": "l0", "end_location": "l1", "distance": 4},
                      {"start_location": "l1", "end_location": "l2", "distance": 1},
                      {"start_location": "l0", "end_location": "l2", "distance": 10}],
            "tasks": [{"id": "t", "instances": [{"id": "x", "location": "l2"}]}],
            "agents": [{"id": "a", "initial_location": "l0", "speed": 2, "tasks": [{"type": "t", "probability_of_success": 1, "cost": 1, "number_of_retries": 1}]},
                       {"id": "b", "initial_location": "l0", "tasks": [{"type": "t", "probability_of_success": 1, "cost": 1, "number_of_retries": 1}]}],
            "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}}"#;
        let m = Mission::parse("m", spec).unwrap();
        assert_eq!(times_from(&m, "a", 0), vec![0.0, 2.0, 2.5]);
        assert_eq!(times_from(&m, "b", 0), vec![0.0, 1.0, 1.0]);
        // The longest move is a's 10 / 2 = 5 (b's take 1): 10^6 / 5 units per time unit.
        assert_eq!(units(&m).units, 200_000.0);
    }
}
