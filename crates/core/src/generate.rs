//! RQ3-style random missions: the vineyard's grid, task types and agent types, tasks at random
//! locations, workers and robots alternating, every agent starting at l1. Beyond RQ3, for fleets: agents
//! apart, distances drawn from 1..=N, each agent's own PSuccess and attempts, and p_succ.

use crate::error::{Error, Result};
use crate::mission::{
    AgentSpec, CapabilitySpec, ConstraintsSpec, Coordinates, LocationSpec, PathSpec, Spec, TaskInstanceSpec,
    TaskTypeSpec,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Generation {
    pub tasks: usize,
    pub agents: usize,
    pub seed: u64,
    pub width: usize,
    pub height: usize,
    /// Agents on distinct random locations instead of all at l1.
    pub apart: bool,
    /// Each path's distance a random whole number in 1..=max_distance (1: the vineyard's unit grid).
    pub max_distance: u32,
    /// Each agent its own PSuccess per task type (in [0.85, 1], two decimals) and 1-3 attempts.
    pub varied: bool,
    pub p_succ: f64,
}

impl Default for Generation {
    /// RQ3's kind of mission: 12 tasks, 4 agents at l1 on the 3x3 vineyard grid, Table I's agents.
    fn default() -> Generation {
        Generation {
            tasks: 12,
            agents: 4,
            seed: 1,
            width: 3,
            height: 3,
            apart: false,
            max_distance: 1,
            varied: false,
            p_succ: 0.95,
        }
    }
}

/// Table I of the paper: (type, PSuccess, cost, max attempts) for a worker and for a robot.
const WORKER: [(&str, f64, f64, u32); 2] = [("t1", 1.0, 3.0, 5), ("t3", 0.99, 5.0, 5)];
const ROBOT: [(&str, f64, f64, u32); 2] = [("t2", 0.99, 1.0, 10), ("t3", 0.97, 1.0, 10)];

/// The grid of Figure 1: locations numbered column by column (l1..lH in the first column), paths
/// between neighbours, each of distance 1.
fn grid(width: usize, height: usize) -> (Vec<LocationSpec>, Vec<PathSpec>) {
    let id = |x: usize, y: usize| format!("l{}", x * height + y + 1);
    let mut locations = Vec::new();
    let mut paths = Vec::new();
    for x in 0..width {
        for y in 0..height {
            locations.push(LocationSpec {
                id: id(x, y),
                description: None,
                coordinates: Some(Coordinates { x: (x + 1) as f64, y: (y + 1) as f64 }),
                capacity: None,
            });
            let mut join = |to: String| {
                paths.push(PathSpec {
                    start_location: id(x, y),
                    end_location: to,
                    distance: 1.0,
                    path_description: None,
                })
            };
            if y + 1 < height {
                join(id(x, y + 1));
            }
            if x + 1 < width {
                join(id(x + 1, y));
            }
        }
    }
    (locations, paths)
}

pub fn generate(g: &Generation) -> Result<Spec> {
    if g.tasks == 0 || g.agents == 0 || g.width * g.height < 2 {
        return Err(Error::invalid("generate", "needs at least one task, one agent and two locations"));
    }
    if g.agents > g.width * g.height {
        return Err(Error::setting(
            crate::error::Setting::Agents,
            Some(&g.agents.to_string()),
            format!("{} agents do not fit on a {}x{} grid", g.agents, g.width, g.height),
        ));
    }
    if g.max_distance == 0 {
        return Err(Error::setting(crate::error::Setting::MaxDistance, Some("0"), "must be at least 1"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(g.seed);
    let (locations, mut paths) = grid(g.width, g.height);
    let agents: Vec<AgentSpec> = (0..g.agents)
        .map(|i| {
            let (kind, table, number) =
                if i % 2 == 0 { ("worker", &WORKER, i / 2 + 1) } else { ("robot", &ROBOT, i / 2 + 1) };
            let prefix = if kind == "worker" { "worker" } else { "r" };
            AgentSpec {
                id: format!("{prefix}{number}"),
                kind: kind.into(),
                initial_location: "l1".into(),
                tasks: table
                    .iter()
                    .map(|&(t, p, c, n)| CapabilitySpec {
                        task_type: t.into(),
                        probability_of_success: p,
                        cost: c,
                        number_of_retries: n,
                        duration: None,
                    })
                    .collect(),
                max_work: None,
                speed: None,
            }
        })
        .collect();
    // Only types some agent can do (t2 needs a robot).
    let types: Vec<&str> = if g.agents >= 2 { vec!["t1", "t2", "t3"] } else { vec!["t1", "t3"] };
    let mut instances: Vec<Vec<TaskInstanceSpec>> = vec![Vec::new(); 3];
    for i in 0..g.tasks {
        let t = types[rng.random_range(0..types.len())];
        let location = &locations[rng.random_range(0..locations.len())].id;
        let slot = t[1..].parse::<usize>().expect("t1..t3") - 1;
        instances[slot].push(TaskInstanceSpec {
            id: format!("{t}{location}n{i}"),
            location: location.clone(),
            optional: false,
        });
    }
    let tasks = instances
        .into_iter()
        .enumerate()
        .map(|(i, instances)| TaskTypeSpec { id: format!("t{}", i + 1), description: None, duration: None, instances })
        .collect();
    // Drawn after the tasks, so that a seed without these options gives RQ3's mission as before.
    let mut agents = agents;
    if g.apart {
        let starts = rand::seq::index::sample(&mut rng, locations.len(), g.agents);
        for (a, l) in agents.iter_mut().zip(starts) {
            a.initial_location = locations[l].id.clone();
        }
    }
    if g.max_distance > 1 {
        for p in &mut paths {
            p.distance = f64::from(rng.random_range(1..=g.max_distance));
        }
    }
    if g.varied {
        for c in agents.iter_mut().flat_map(|a| &mut a.tasks) {
            c.probability_of_success = f64::from(rng.random_range(85..=100u32)) / 100.0;
            c.number_of_retries = rng.random_range(1..=3);
        }
    }
    Ok(Spec {
        locations,
        paths,
        tasks,
        agents,
        constraints: ConstraintsSpec {
            mission_probability_of_success: g.p_succ,
            min_assignment_probability: 0.5,
            deadline: None,
            worst_case_deadline: None,
        },
        objective: None,
    })
}

/// The first line of a spec that `generate` wrote: a later `generate` may replace such a file.
pub const WRITTEN_BY: &str =
    "  \"_comment\": \"Written by orchestrate generate; a later generate --out may replace this file.\",";

/// The spec's JSON text, marked as `generate`'s (specs ignore "_comment").
pub fn spec_text(spec: &Spec) -> Result<String> {
    let text = crate::record::to_json(spec)?;
    Ok(text.replacen("{\n", &format!("{{\n{WRITTEN_BY}\n"), 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::Mission;

    #[test]
    fn generated_missions_are_valid_and_seeded() {
        for agents in [1, 2, 4, 6] {
            for seed in 0..5 {
                let g = Generation { tasks: 12, agents, seed, ..Generation::default() };
                let spec = generate(&g).unwrap();
                let m = Mission::from_spec("g", &spec).unwrap();
                assert_eq!(m.tasks.len(), 12);
                assert_eq!(m.agents.len(), agents);
                assert!(m.agents.iter().all(|a| a.location == "l1"));
                assert_eq!(
                    serde_json::to_string(&spec).unwrap(),
                    serde_json::to_string(&generate(&g).unwrap()).unwrap()
                );
            }
        }
    }

    #[test]
    fn fleet_options_move_agents_apart_and_vary_distances_and_capabilities() {
        let plain = Generation { tasks: 16, agents: 5, seed: 2, width: 4, height: 4, ..Generation::default() };
        let fleet = Generation { apart: true, max_distance: 3, varied: true, p_succ: 0.9, ..plain };
        let (a, b) = (generate(&plain).unwrap(), generate(&fleet).unwrap());
        // The same tasks: the options draw after them.
        assert_eq!(serde_json::to_string(&a.tasks).unwrap(), serde_json::to_string(&b.tasks).unwrap());
        let m = Mission::from_spec("f", &b).unwrap();
        let starts: std::collections::BTreeSet<&str> = m.agents.iter().map(|a| a.location.as_str()).collect();
        assert_eq!(starts.len(), 5);
        assert!(m.paths.iter().all(|p| (1.0..=3.0).contains(&p.distance) && p.distance.fract() == 0.0));
        assert!(m.paths.iter().any(|p| p.distance > 1.0));
        let caps = m.agents.iter().flat_map(|a| &a.capabilities);
        assert!(
            caps.clone().all(|c| (0.85..=1.0).contains(&c.probability_of_success) && (1..=3).contains(&c.max_attempts))
        );
        assert_eq!(m.requirements.mission_probability_of_success, 0.9);
    }

    #[test]
    fn the_grid_is_the_vineyards() {
        let (locations, paths) = grid(3, 3);
        assert_eq!(locations.len(), 9);
        assert_eq!(paths.len(), 12);
        assert!(paths.iter().any(|p| p.start_location == "l1" && p.end_location == "l4"));
        assert!(paths.iter().any(|p| p.start_location == "l8" && p.end_location == "l9"));
    }
}
