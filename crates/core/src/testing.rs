//! What the core's tests and the application's share: the repository's shipped specs and fixtures
//! (tests may read files; the core itself never does, clippy.toml, hence the one allowance here), a
//! clock that ticks by looks, a planner that answers from a script, and a tiny mission with a plan and
//! a Pareto set whose values are known in closed form. Compiled for tests and behind the `testing`
//! feature only.
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

use crate::checker::native::NativeChecker;
use crate::engines::Local;
use crate::error::Result;
use crate::mission::Mission;
use crate::pddl::Pddl;
use crate::plan::{Action, Plan, Step};
use crate::planner::routing::RoutingProblem;
use crate::planner::{Engine, Routed, Solution, Solver};
use std::path::PathBuf;
use std::time::Duration;

/// The repository's root, from this crate's folder.
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A file of the repository, as text.
pub fn read(relative: &str) -> String {
    let path = root().join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A JSON file of the repository.
pub fn json<T: serde::de::DeserializeOwned>(relative: &str) -> T {
    serde_json::from_str(&read(relative)).unwrap_or_else(|e| panic!("{relative}: {e}"))
}

/// A mission file, named after its stem as the command line names it.
pub fn mission_file(relative: &str) -> Mission {
    let name = crate::mission::mission_name(std::path::Path::new(relative));
    Mission::parse(&name, &read(relative)).unwrap_or_else(|e| panic!("{relative}: {e}"))
}

/// A shipped spec (specs/NAME.json).
pub fn spec(name: &str) -> Mission {
    mission_file(&format!("specs/{name}.json"))
}

/// A test fixture (tests/fixtures/NAME.json).
pub fn fixture(name: &str) -> Mission {
    mission_file(&format!("tests/fixtures/{name}.json"))
}

/// A clock that moves `step` on each look: time budgets tested by the count of looks, not the
/// machine's speed.
#[derive(Debug)]
pub struct Ticking {
    step: std::time::Duration,
    looks: std::sync::atomic::AtomicU32,
}

impl crate::clock::Clock for Ticking {
    fn now(&self) -> std::time::Duration {
        self.step * self.looks.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    }
}

/// A shared clock that moves `step` on each look.
pub fn ticking(step: std::time::Duration) -> crate::clock::SharedClock {
    std::sync::Arc::new(Ticking { step, looks: Default::default() })
}

/// A planner that answers each PDDL solve from a script, in order, and counts the solves: what an
/// A3 is tested with. Routing (cpsat) is not scripted: the missions it is used on set a PDDL engine.
#[derive(Debug, Default)]
pub struct ScriptedPlanner {
    answers: std::collections::VecDeque<Result<Plan>>,
    pub asked: usize,
}

impl ScriptedPlanner {
    /// A planner that must not be asked.
    pub fn none() -> ScriptedPlanner {
        ScriptedPlanner::default()
    }

    pub fn answering(answers: impl IntoIterator<Item = Result<Plan>>) -> ScriptedPlanner {
        ScriptedPlanner { answers: answers.into_iter().collect(), asked: 0 }
    }
}

impl Solver for ScriptedPlanner {
    fn solve_pddl(&mut self, _: &Pddl, engine: Engine, _: Duration) -> Result<Solution> {
        self.asked += 1;
        let plan = self.answers.pop_front().unwrap_or_else(|| panic!("solve {} was not scripted", self.asked))?;
        Ok(Solution {
            plan,
            engine,
            proven_optimal: false,
            solve_seconds: 0.0,
            overhead_seconds: 0.0,
            engine_peak_kb: 0,
        })
    }

    fn solve_routing(&mut self, _: &RoutingProblem, _: &Mission, _: Duration) -> Result<Routed> {
        panic!("a scripted planner answers PDDL engines only")
    }

    fn take_log(&mut self) -> String {
        String::new()
    }
}

/// The scripted planner with the native checker, on a clock that stands still.
pub fn engines(planner: ScriptedPlanner) -> Local<ScriptedPlanner, NativeChecker> {
    Local::new(planner, NativeChecker)
}

/// A plan from (agent, step) pairs, numbered in order.
pub fn plan_of(planner: &str, steps: Vec<(&str, Step)>) -> Plan {
    let actions = steps
        .into_iter()
        .enumerate()
        .map(|(index, (agent, step))| Action { index, agent: agent.into(), step })
        .collect();
    Plan { planner: planner.into(), actions }
}

/// A move and a task, as a plan's steps.
pub fn go(from: &str, to: &str) -> Step {
    Step::Move { from: from.into(), to: to.into() }
}

pub fn work(task: &str, location: &str) -> Step {
    Step::Do { task: task.into(), location: location.into() }
}

/// The paper's Example 3 plan for the vineyard (worker2 and r1).
pub fn example3() -> Plan {
    let text = "move(worker2, l1, l4) do(worker2, t1l4, l4) do(worker2, t3l4, l4) move(worker2, l4, l7) \
        do(worker2, t1l7, l7) do(worker2, t3l7, l7) move(r1, l1, l4) move(r1, l4, l5) do(r1, t2l5, l5) \
        move(worker2, l7, l8) move(worker2, l8, l9) move(r1, l5, l8) do(r1, t2l8a, l8) do(r1, t2l8b, l8) \
        do(worker2, t3l9, l9) move(worker2, l9, l6) do(worker2, t1l6b, l6) do(worker2, t1l6a, l6)";
    let actions = text
        .split(") ")
        .map(|a| a.trim_end_matches(')'))
        .enumerate()
        .map(|(index, a)| {
            let (kind, args) = a.split_once('(').unwrap();
            let args: Vec<&str> = args.split(", ").collect();
            let step = match kind {
                "move" => Step::Move { from: args[1].into(), to: args[2].into() },
                _ => Step::Do { task: args[1].into(), location: args[2].into() },
            };
            Action { index, agent: args[0].into(), step }
        })
        .collect();
    Plan { planner: "enhsp-opt".into(), actions }
}

/// A mission of five locations, three agents and two tasks, with a plan and a Pareto set (see [`SPEC`]).
pub mod tiny {
    use super::{go, plan_of, work};
    use crate::adapt::{AdaptConfig, Adaptation};
    use crate::mission::Mission;
    use crate::plan::Plan;
    use crate::planner::{Engine, PlannerConfig};
    use crate::record::ReportedSolution;
    use std::collections::BTreeMap;

    /// a does x (t1) at l1; y (t2) at l2 is c's (PSuccess 0.7) though b (0.9) could do it too.
    pub const SPEC: &str = r#"{
      "locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}, {"id": "l3"}, {"id": "l4"}],
      "paths": [
        {"start_location": "l0", "end_location": "l1", "distance": 1},
        {"start_location": "l1", "end_location": "l2", "distance": 1},
        {"start_location": "l2", "end_location": "l3", "distance": 1},
        {"start_location": "l3", "end_location": "l0", "distance": 1},
        {"start_location": "l2", "end_location": "l4", "distance": 1}
      ],
      "tasks": [
        {"id": "t1", "instances": [{"id": "x", "location": "l1"}]},
        {"id": "t2", "instances": [{"id": "y", "location": "l2"}]}
      ],
      "agents": [
        {"id": "a", "initial_location": "l0", "tasks": [{"type": "t1", "probability_of_success": 0.9, "cost": 2, "number_of_retries": 3}]},
        {"id": "b", "initial_location": "l0", "tasks": [{"type": "t2", "probability_of_success": 0.9, "cost": 1, "number_of_retries": 3}]},
        {"id": "c", "initial_location": "l3", "tasks": [{"type": "t2", "probability_of_success": 0.7, "cost": 1, "number_of_retries": 3}]}
      ],
      "constraints": {"mission_probability_of_success": 0.5, "min_assignment_probability": 0.5}
    }"#;

    pub fn plan() -> Plan {
        plan_of(
            "hand",
            vec![("a", go("l0", "l1")), ("a", work("x", "l1")), ("c", go("l3", "l2")), ("c", work("y", "l2"))],
        )
    }

    pub fn solution(x: u32, y: u32) -> ReportedSolution {
        let max_attempts = BTreeMap::from([
            ("a".to_string(), BTreeMap::from([("x".to_string(), x)])),
            ("c".to_string(), BTreeMap::from([("y".to_string(), y)])),
        ]);
        ReportedSolution {
            probability_of_success: 0.0,
            expected_cost: 0.0,
            feasible: true,
            merged: None,
            max_attempts,
            makespan: None,
        }
    }

    /// PS: (x, y) = (1, 1) P .63, (2, 1) P .693, (1, 3) P .8757, (3, 3) P .972.
    pub fn set() -> Vec<ReportedSolution> {
        vec![solution(1, 1), solution(2, 1), solution(1, 3), solution(3, 3)]
    }

    pub fn mission() -> Mission {
        Mission::parse("tiny", SPEC).unwrap()
    }

    /// The knowledge with solution `deployed` of [`set`] deployed; A3, if `replan`, plans with ENHSP (a
    /// PDDL engine, which a [`ScriptedPlanner`] answers).
    pub fn adaptation(deployed: usize, replan: bool) -> Adaptation {
        let planner = PlannerConfig { engine: Engine::Enhsp, ..PlannerConfig::default() };
        Adaptation::new(mission(), plan(), set(), deployed, AdaptConfig { replan, planner, ..AdaptConfig::default() })
            .unwrap()
    }
}
