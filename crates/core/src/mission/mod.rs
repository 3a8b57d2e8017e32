//! S0: the mission spec as the paper publishes it, and its validation into a [`Mission`].
//!
//! The published format repeats the key "_comment", pads ids with spaces and carries informative-only
//! fields (coordinates, descriptions, durations, agent types); all of that is accepted. Every rule
//! violation names its place in the input, e.g. `agents[2].tasks[0].probability_of_success`.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use symbols::quoted;

pub mod graph;
pub mod objective;
pub mod psucc;
pub mod symbols;
pub mod timing;
pub mod unknown;

pub use objective::Objective;
pub use unknown::UnknownField;

/// A mission spec: the JSON format the paper publishes. Ids are any text but empty, control
/// characters or over 1024 bytes (padding is trimmed). A key starting with `_` (`_comment`) is a
/// comment, anywhere; any other unknown key is ignored with a warning naming the nearest known one
/// (an error with `--strict`).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(title = "orchestrate mission spec")]
pub struct Spec {
    /// The places of the mission.
    pub locations: Vec<LocationSpec>,
    /// The roadmap: each path may be travelled both ways.
    pub paths: Vec<PathSpec>,
    /// The task types, each with the task instances to do.
    pub tasks: Vec<TaskTypeSpec>,
    /// The humans and robots, each with what it can do.
    pub agents: Vec<AgentSpec>,
    /// The mission's requirements.
    pub constraints: ConstraintsSpec,
    /// What S2 minimises: `travel` (the paper's, the default) or `cost` (travel plus each task's
    /// expected cost by the agent that does it). `--objective` overrides it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<Objective>,
}

/// A location.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LocationSpec {
    /// The location's id, which paths, task instances and agents name.
    pub id: String,
    /// Informative only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Informative only (distances come from `paths`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coordinates: Option<Coordinates>,
    /// How many agents may stand on the location at once (default 1: the paper's rule C3). Agents
    /// that start on one location may exceed it until they leave.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capacity: Option<u32>,
}

/// Where a location lies on a map; informative only.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct Coordinates {
    pub x: f64,
    pub y: f64,
}

/// A path between two locations, travelled both ways.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PathSpec {
    /// One end (a location id).
    pub start_location: String,
    /// The other end (a location id).
    pub end_location: String,
    /// The cost of a move along the path, in the unit of the agents' task costs (>= 0).
    pub distance: f64,
    /// Informative only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_description: Option<String>,
}

/// A task type and its instances.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TaskTypeSpec {
    /// The type's id, which agents' capabilities name.
    pub id: String,
    /// Informative only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// How long one attempt at a task of this type takes (>= 0), for every agent whose capability
    /// gives none; absent: one time unit, the paper's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// The tasks to do: each instance is done once, by one agent, at its location.
    pub instances: Vec<TaskInstanceSpec>,
}

/// A task to do.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TaskInstanceSpec {
    /// The task's id, unique among all instances.
    pub id: String,
    /// Where it is done (a location id).
    pub location: String,
    /// A task that can wait: `adapt --degrade` may drop it, fewest first, where p_succ cannot be
    /// reached with every task (default false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub optional: bool,
}

/// A human worker or a robot.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AgentSpec {
    /// The agent's id.
    pub id: String,
    /// "human" or "robot"; informative only.
    #[serde(rename = "type", default)]
    pub kind: String,
    /// Where the agent starts (a location id). Agents may share a start; elsewhere at most one agent
    /// stands on a location.
    pub initial_location: String,
    /// What the agent can do, per task type.
    pub tasks: Vec<CapabilitySpec>,
    /// The most work the agent may be given: the summed expected cost of its tasks at their largest
    /// bounds (a worker's fatigue, a robot's battery), in the unit of `cost`. Planned by cpsat.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_work: Option<f64>,
    /// The distance the agent covers per time unit (> 0): a move takes its path's distance over it.
    /// Absent: every move takes one time unit, the paper's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

/// One agent's capability for one task type.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CapabilitySpec {
    /// The task type (a task type id).
    #[serde(rename = "type")]
    pub task_type: String,
    /// The chance that one attempt succeeds, in [0, 1].
    pub probability_of_success: f64,
    /// The cost of one attempt (>= 0); a give-up after the last failed attempt costs it once more.
    pub cost: f64,
    /// The most attempts the agent may make at one task of this type (the paper's "retries"; >= 1).
    #[serde(deserialize_with = "whole_number")]
    #[schemars(with = "u32")]
    pub number_of_retries: u32,
    /// How long one attempt takes (>= 0); absent: the task type's duration, else one time unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

/// A whole number, written as JSON writes it: `2` and `2.0` are the same number.
fn whole_number<'de, D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<u32, D::Error> {
    let x = f64::deserialize(deserializer)?;
    if x.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&x) {
        Ok(x as u32)
    } else {
        Err(serde::de::Error::custom(format!("{x} is not a whole number from 0 to {}", u32::MAX)))
    }
}

/// The mission's requirements.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ConstraintsSpec {
    /// p_succ: the least probability that every task is done, in (0, 1].
    pub mission_probability_of_success: f64,
    /// gamma: an agent may be allocated a task only if its probability_of_success for it is at least
    /// this, in (0, 1].
    pub min_assignment_probability: f64,
    /// The time by which the last agent must be done when every first attempt succeeds (the nominal
    /// makespan, in the schedule's time units). Planned by cpsat.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline: Option<f64>,
    /// The time by which the last agent must be done even when every task takes every attempt its
    /// bound allows (the worst-case makespan): S2 plans it as a nominal deadline (cpsat), S4 keeps
    /// only bounds that meet it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_case_deadline: Option<f64>,
}

/// A validated mission: ids trimmed and resolved, every rule of S0 checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mission {
    pub name: String,
    pub locations: Vec<String>,
    /// How many agents each location holds at once, in the order of `locations`.
    #[serde(skip_serializing_if = "all_one")]
    pub capacities: Vec<u32>,
    pub paths: Vec<Edge>,
    pub tasks: Vec<Task>,
    pub agents: Vec<Agent>,
    pub requirements: Requirements,
    /// PSuccess of one agent for one task instance that differs from its task type's (change C4 at run
    /// time); empty for a mission read from a spec.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<ProbabilityOverride>,
    /// Lookups by id, built with the mission: every question S0 and later stages ask of it is answered
    /// in constant time, so nothing grows with the square of the mission.
    #[serde(skip)]
    index: Index,
}

/// The mission's ids by place, and its roadmap as adjacency lists.
#[derive(Debug, Clone, Default)]
struct Index {
    locations: HashMap<String, usize>,
    tasks: HashMap<String, usize>,
    agents: HashMap<String, usize>,
    /// (neighbour, path) of each location.
    adjacent: Vec<Vec<(usize, usize)>>,
}

/// The index is a function of the mission's other fields.
impl PartialEq for Index {
    fn eq(&self, _: &Index) -> bool {
        true
    }
}

impl Index {
    fn new(locations: &[String], paths: &[Edge], tasks: &[Task], agents: &[Agent]) -> Index {
        let by_id = |ids: Vec<&String>| ids.into_iter().enumerate().map(|(i, id)| (id.clone(), i)).collect();
        let locations: HashMap<String, usize> = by_id(locations.iter().collect());
        let mut adjacent = vec![Vec::new(); locations.len()];
        for (i, p) in paths.iter().enumerate() {
            let (a, b) = (locations[&p.from], locations[&p.to]);
            adjacent[a].push((b, i));
            adjacent[b].push((a, i));
        }
        Index {
            tasks: by_id(tasks.iter().map(|t| &t.id).collect()),
            agents: by_id(agents.iter().map(|a| &a.id).collect()),
            locations,
            adjacent,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbabilityOverride {
    pub agent: String,
    pub task: String,
    pub probability_of_success: f64,
}

/// A bidirectional path of the spec, an edge of the mission's roadmap; a move along it costs `distance`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Edge {
    pub from: String,
    pub to: String,
    pub distance: f64,
}

/// A task instance (the paper's t in T), of a task type, at a location.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Task {
    pub id: String,
    pub task_type: String,
    pub location: String,
    /// May be dropped by a degraded adaptation ([`TaskInstanceSpec::optional`]).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub optional: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agent {
    pub id: String,
    pub kind: String,
    pub location: String,
    pub capabilities: Vec<Capability>,
    /// The most expected cost of its tasks at their largest bounds ([`Mission::work`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_work: Option<f64>,
    /// Distance per time unit (absent: a move takes one unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

/// PSuccess, CostT and Retry of one agent for one task type. `max_attempts` is the spec's
/// number_of_retries read as the largest number of attempts (docs/ARCHITECTURE.md: attempts, not retries).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Capability {
    pub task_type: String,
    pub probability_of_success: f64,
    pub cost: f64,
    pub max_attempts: u32,
    /// How long one attempt takes (the capability's, else its task type's; absent: one time unit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

/// p_succ (C6) and gamma (C4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Requirements {
    pub mission_probability_of_success: f64,
    pub min_assignment_probability: f64,
    #[serde(default, skip_serializing_if = "Objective::is_travel")]
    pub objective: Objective,
    /// The latest nominal makespan a plan may have.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline: Option<f64>,
    /// The latest worst-case makespan (every attempt the bounds allow) a deployed plan may have.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_case_deadline: Option<f64>,
}

impl Requirements {
    /// The latest nominal makespan a plan may have: the deadline, and the worst-case one (no bounds
    /// finish sooner than one attempt each).
    pub fn nominal_deadline(&self) -> Option<f64> {
        match (self.deadline, self.worst_case_deadline) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Whether a plan of this nominal makespan meets the deadlines (up to floating point's rounding).
    pub fn meets_deadline(&self, makespan: f64) -> bool {
        self.nominal_deadline().is_none_or(|d| within(makespan, d))
    }

    /// Whether a worst-case makespan meets the worst-case deadline.
    pub fn meets_worst_case_deadline(&self, makespan: f64) -> bool {
        self.worst_case_deadline.is_none_or(|d| within(makespan, d))
    }
}

/// `time <= deadline`, up to the rounding of sums of durations.
fn within(time: f64, deadline: f64) -> bool {
    time <= deadline * (1.0 + 1e-12) + 1e-9
}

impl Mission {
    /// A mission of validated parts (ids resolved, every location of a path, task or agent listed).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: String,
        locations: Vec<String>,
        capacities: Vec<u32>,
        paths: Vec<Edge>,
        tasks: Vec<Task>,
        agents: Vec<Agent>,
        requirements: Requirements,
        overrides: Vec<ProbabilityOverride>,
    ) -> Mission {
        let index = Index::new(&locations, &paths, &tasks, &agents);
        debug_assert_eq!(capacities.len(), locations.len(), "a capacity per location");
        Mission { name, locations, capacities, paths, tasks, agents, requirements, overrides, index }
    }

    /// Whether some location holds more than one agent at once (else the paper's C3 alone).
    pub fn has_capacities(&self) -> bool {
        !all_one(&self.capacities)
    }

    pub fn parse(name: &str, text: &str) -> Result<Mission> {
        Mission::read(name, text).map(|(mission, _)| mission)
    }

    /// As [`Mission::parse`], with the keys of the spec its format does not know (which S0 ignores).
    pub fn read(name: &str, text: &str) -> Result<(Mission, Vec<UnknownField>)> {
        let (spec, unknown) = Spec::read(text)?;
        Ok((Mission::from_spec(name, &spec)?, unknown))
    }

    pub fn from_spec(name: &str, spec: &Spec) -> Result<Mission> {
        validate(name, spec)
    }

    pub fn agent(&self, id: &str) -> Option<&Agent> {
        self.index.agents.get(id).map(|&i| &self.agents[i])
    }

    pub fn task(&self, id: &str) -> Option<&Task> {
        self.index.tasks.get(id).map(|&i| &self.tasks[i])
    }

    /// The mission without some of its tasks (and their probability overrides).
    pub fn without_tasks(&self, dropped: &[String]) -> Mission {
        let kept = |task: &str| !dropped.iter().any(|d| d == task);
        Mission::new(
            self.name.clone(),
            self.locations.clone(),
            self.capacities.clone(),
            self.paths.clone(),
            self.tasks.iter().filter(|t| kept(&t.id)).cloned().collect(),
            self.agents.clone(),
            self.requirements,
            self.overrides.iter().filter(|o| kept(&o.task)).cloned().collect(),
        )
    }

    /// The place of a location in `locations`.
    pub fn location(&self, id: &str) -> Option<usize> {
        self.index.locations.get(id).copied()
    }

    /// The agent's capability for a task instance (from its task type, with any override), if any.
    pub fn capability(&self, agent: &str, task: &str) -> Option<Capability> {
        let t = self.task(task)?;
        let mut c = self.agent(agent)?.capabilities.iter().find(|c| c.task_type == t.task_type)?.clone();
        if let Some(o) = self.overrides.iter().find(|o| o.agent == agent && o.task == task) {
            c.probability_of_success = o.probability_of_success;
        }
        Some(c)
    }

    /// How long `agent` takes to move between two neighbouring locations: the path's distance over
    /// its speed, else one time unit.
    pub fn move_time(&self, agent: &str, from: &str, to: &str) -> f64 {
        match self.agent(agent).and_then(|a| a.speed) {
            Some(speed) => self.distance(from, to).unwrap_or(0.0) / speed,
            None => 1.0,
        }
    }

    /// How long one attempt of `agent` at `task` takes (one time unit where the spec gives none).
    pub fn attempt_time(&self, agent: &str, task: &str) -> f64 {
        self.capability(agent, task).and_then(|c| c.duration).unwrap_or(1.0)
    }

    /// Whether some move or attempt takes other than one time unit.
    pub fn is_timed(&self) -> bool {
        self.agents.iter().any(|a| a.speed.is_some() || a.capabilities.iter().any(|c| c.duration.is_some()))
    }

    /// The distance of the path between two locations, in either direction.
    pub fn distance(&self, from: &str, to: &str) -> Option<f64> {
        let (a, b) = (self.location(from)?, self.location(to)?);
        self.index.adjacent[a].iter().find(|&&(n, _)| n == b).map(|&(_, p)| self.paths[p].distance)
    }

    /// The neighbours of a location (by place in `locations`), each with its path's place in `paths`.
    pub fn neighbours(&self, location: usize) -> &[(usize, usize)] {
        &self.index.adjacent[location]
    }

    /// Every location reachable from `start` along the paths (by place in `locations`).
    pub fn reachable(&self, start: usize) -> Vec<bool> {
        graph::reach(self.locations.len(), start, None, |here| self.index.adjacent[here].iter().map(|&(next, _)| next))
    }

    /// The work of `agent` doing `task`: the expected cost of its attempts and give-up at its largest
    /// bound (what the cost objective adds, and what `max_work` limits).
    pub fn work(&self, agent: &str, task: &str) -> Option<f64> {
        Objective::Cost.assignment(self, agent, task)
    }

    /// The first agent whose `max_work` the allocation exceeds: (agent, its work, its limit).
    pub fn over_work<'a>(
        &'a self,
        allocation: impl IntoIterator<Item = (&'a str, &'a str)>,
    ) -> Option<(&'a str, f64, f64)> {
        let mut work: HashMap<&str, f64> = HashMap::new();
        for (a, t) in allocation {
            *work.entry(a).or_default() += self.work(a, t).unwrap_or(0.0);
        }
        self.agents.iter().find_map(|a| {
            let (limit, done) = (a.max_work?, work.get(a.id.as_str()).copied().unwrap_or(0.0));
            (done > limit).then_some((a.id.as_str(), done, limit))
        })
    }

    /// Whether some agent's work is limited (`max_work`).
    pub fn limits_work(&self) -> bool {
        self.agents.iter().any(|a| a.max_work.is_some())
    }

    /// Whether the agent may be allocated the task under the mission's gamma (C4).
    pub fn can_allocate(&self, agent: &str, task: &str) -> bool {
        self.capability(agent, task)
            .is_some_and(|c| c.probability_of_success >= self.requirements.min_assignment_probability)
    }

    /// Writes the mission back in the spec format, so that a derived mission (A3) can be planned again.
    pub fn to_spec(&self) -> Spec {
        let mut types: BTreeMap<&str, Vec<TaskInstanceSpec>> = BTreeMap::new();
        for a in &self.agents {
            for c in &a.capabilities {
                types.entry(&c.task_type).or_default();
            }
        }
        for t in &self.tasks {
            types.entry(&t.task_type).or_default().push(TaskInstanceSpec {
                id: t.id.clone(),
                location: t.location.clone(),
                optional: t.optional,
            });
        }
        Spec {
            locations: self
                .locations
                .iter()
                .zip(&self.capacities)
                .map(|(id, &c)| LocationSpec {
                    id: id.clone(),
                    description: None,
                    coordinates: None,
                    capacity: (c != 1).then_some(c),
                })
                .collect(),
            paths: self
                .paths
                .iter()
                .map(|p| PathSpec {
                    start_location: p.from.clone(),
                    end_location: p.to.clone(),
                    distance: p.distance,
                    path_description: None,
                })
                .collect(),
            tasks: types
                .into_iter()
                .map(|(id, instances)| TaskTypeSpec {
                    id: id.to_string(),
                    description: None,
                    duration: None,
                    instances,
                })
                .collect(),
            agents: self
                .agents
                .iter()
                .map(|a| AgentSpec {
                    id: a.id.clone(),
                    kind: a.kind.clone(),
                    initial_location: a.location.clone(),
                    tasks: a
                        .capabilities
                        .iter()
                        .map(|c| CapabilitySpec {
                            task_type: c.task_type.clone(),
                            probability_of_success: c.probability_of_success,
                            cost: c.cost,
                            number_of_retries: c.max_attempts,
                            duration: c.duration,
                        })
                        .collect(),
                    max_work: a.max_work,
                    speed: a.speed,
                })
                .collect(),
            constraints: ConstraintsSpec {
                mission_probability_of_success: self.requirements.mission_probability_of_success,
                min_assignment_probability: self.requirements.min_assignment_probability,
                deadline: self.requirements.deadline,
                worst_case_deadline: self.requirements.worst_case_deadline,
            },
            objective: (!self.requirements.objective.is_travel()).then_some(self.requirements.objective),
        }
    }
}

fn all_one(capacities: &[u32]) -> bool {
    capacities.iter().all(|&c| c == 1)
}

/// A mission is named after its spec file's stem, as the paper's are.
pub fn mission_name(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "mission".to_string())
}

/// The places of the spec that hold records; serde would also read a record from an array of its
/// fields in order, which no user means.
fn check_records(value: &serde_json::Value) -> Result<()> {
    use serde_json::Value;
    fn record(place: &str, v: &Value) -> Result<()> {
        match v {
            Value::Object(_) => Ok(()),
            Value::Array(_) => Err(Error::invalid(place, "expected an object, found an array")),
            _ => Ok(()), // serde names other wrong types itself
        }
    }
    fn each(v: &Value, key: &str, place: &str, inner: &dyn Fn(&str, &Value) -> Result<()>) -> Result<()> {
        if let Some(Value::Array(items)) = v.get(key) {
            for (i, item) in items.iter().enumerate() {
                let here = format!("{place}{key}[{i}]");
                record(&here, item)?;
                inner(&here, item)?;
            }
        }
        Ok(())
    }
    let none = |_: &str, _: &Value| Ok(());
    record("spec", value)?;
    if let Some(c) = value.get("constraints") {
        record("constraints", c)?;
    }
    each(value, "locations", "", &|place, l| match l.get("coordinates") {
        Some(c) => record(&format!("{place}.coordinates"), c),
        None => Ok(()),
    })?;
    each(value, "paths", "", &none)?;
    each(value, "tasks", "", &|place, t| each(t, "instances", &format!("{place}."), &none))?;
    each(value, "agents", "", &|place, a| each(a, "tasks", &format!("{place}."), &none))
}

impl Spec {
    /// Parses the JSON text; a syntax error names its line and column, a type error its path.
    /// Unknown keys are ignored (see [`Spec::read`]).
    pub fn parse(text: &str) -> Result<Spec> {
        Spec::read(text).map(|(spec, _)| spec)
    }

    /// As [`Spec::parse`], with the keys the format does not know, in the order they appear.
    pub fn read(text: &str) -> Result<(Spec, Vec<UnknownField>)> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            Error::invalid(format!("line {} column {}", e.line(), e.column()), format!("malformed JSON: {e}"))
        })?;
        check_records(&value)?;
        // The syntax is known to be sound here: what is left are wrong types and missing fields.
        let mut ignored = Vec::new();
        let mut json = serde_json::Deserializer::from_str(text);
        let mut track = |path: serde_ignored::Path<'_>| ignored.push(unknown::steps(&path));
        let tracked = serde_ignored::Deserializer::new(&mut json, &mut track);
        let mut spec: Spec = serde_path_to_error::deserialize(tracked).map_err(|e| {
            let place = e.path().to_string();
            let place = if place == "." { "spec".to_string() } else { place };
            Error::invalid(place, strip_position(&e.inner().to_string()))
        })?;
        spec.trim_ids();
        let schema = if ignored.is_empty() { serde_json::Value::Null } else { unknown::schema() };
        Ok((spec, ignored.into_iter().filter_map(|steps| unknown::unknown(&schema, steps)).collect()))
    }

    fn trim_ids(&mut self) {
        let trim = |s: &mut String| *s = s.trim().to_string();
        self.locations.iter_mut().for_each(|l| trim(&mut l.id));
        for p in &mut self.paths {
            trim(&mut p.start_location);
            trim(&mut p.end_location);
        }
        for t in &mut self.tasks {
            trim(&mut t.id);
            for i in &mut t.instances {
                trim(&mut i.id);
                trim(&mut i.location);
            }
        }
        for a in &mut self.agents {
            trim(&mut a.id);
            trim(&mut a.initial_location);
            a.tasks.iter_mut().for_each(|c| trim(&mut c.task_type));
        }
    }
}

/// serde_json appends " at line L column C" to data errors; the path already says where.
/// Rust's type names are said as a user reads the spec: "expected f64" is "expected a number".
pub(crate) fn strip_position(message: &str) -> String {
    let message = match message.rfind(" at line ") {
        Some(i) => &message[..i],
        None => message,
    };
    message
        .replace("expected f64", "expected a number")
        .replace("expected u32", "expected a whole number from 0 to 4294967295")
        .replace("expected struct Event", "expected an event (a JSON object)")
}

/// The longest id a spec may hold: every output names ids, so one id of megabytes would make gigabytes.
pub const MAX_ID_BYTES: usize = 1024;

/// Checks that ids are unique and representable, returning the place of the first offender. Any text
/// is an id (the models use their own [`symbols`]) but an empty one, or one with a control character,
/// which no output could show as it is.
fn check_unique<'a>(ids: impl Iterator<Item = (String, &'a str)>) -> Result<()> {
    let mut seen = HashMap::new();
    for (place, id) in ids {
        check_text(&place, id)?;
        if id.is_empty() {
            return Err(Error::invalid(place, "the id is empty"));
        }
        if id.len() > MAX_ID_BYTES {
            return Err(Error::invalid(place, format!("the id is {} bytes long, more than {MAX_ID_BYTES}", id.len())));
        }
        if let Some(first) = seen.insert(id, place.clone()) {
            return Err(Error::invalid(place, format!("duplicate id {} (first at {first})", quoted(id))));
        }
    }
    Ok(())
}

/// Refuses text with a control character (a newline would end a line of a model, a comment or a
/// message) or a Unicode noncharacter (U+FFFE and U+FFFF are no XML characters: the behaviour tree
/// would be ill-formed), naming it escaped.
pub(crate) fn check_text(place: &str, text: &str) -> Result<()> {
    let noncharacter = |c: char| matches!(u32::from(c), 0xFDD0..=0xFDEF) || u32::from(c) & 0xFFFE == 0xFFFE;
    match text.chars().find(|&c| c.is_control() || noncharacter(c)) {
        Some(c) if c.is_control() => Err(Error::invalid(
            place,
            format!("{} holds the control character {c:?}, which no output could show as it is", quoted(text)),
        )),
        Some(c) => Err(Error::invalid(
            place,
            format!(
                "{} holds the Unicode noncharacter U+{:04X}, which XML and other outputs cannot hold",
                quoted(text),
                u32::from(c)
            ),
        )),
        None => Ok(()),
    }
}

/// A probability in [0, 1] (`closed_at_zero`) or a requirement in (0, 1], with the place named.
pub(crate) fn check_fraction(place: String, value: f64, closed_at_zero: bool) -> Result<()> {
    let ok = value.is_finite() && value <= 1.0 && (value > 0.0 || (closed_at_zero && value == 0.0));
    if ok {
        Ok(())
    } else if closed_at_zero {
        Err(Error::invalid(place, format!("{value} is not in [0, 1]")))
    } else {
        Err(Error::invalid(place, format!("{value} is not in (0, 1]")))
    }
}

fn check_non_negative(place: String, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(place, format!("{value} is negative or not finite")))
    }
}

fn validate(name: &str, spec: &Spec) -> Result<Mission> {
    check_unique(spec.locations.iter().enumerate().map(|(i, l)| (format!("locations[{i}].id"), l.id.as_str())))?;
    check_unique(spec.tasks.iter().enumerate().map(|(i, t)| (format!("tasks[{i}].id"), t.id.as_str())))?;
    check_unique(spec.tasks.iter().enumerate().flat_map(|(i, t)| {
        t.instances.iter().enumerate().map(move |(j, x)| (format!("tasks[{i}].instances[{j}].id"), x.id.as_str()))
    }))?;
    check_unique(spec.agents.iter().enumerate().map(|(i, a)| (format!("agents[{i}].id"), a.id.as_str())))?;

    let locations: BTreeSet<&str> = spec.locations.iter().map(|l| l.id.as_str()).collect();
    let known_location = |place: String, id: &str| -> Result<()> {
        if locations.contains(id) {
            Ok(())
        } else {
            Err(Error::invalid(place, format!("unknown location {}", quoted(id))))
        }
    };

    let (mut paths, mut path_places) = (Vec::new(), Vec::new());
    // Each pair of locations once, whichever way round: the path kept for it.
    let mut between: HashMap<(&str, &str), usize> = HashMap::new();
    for (i, p) in spec.paths.iter().enumerate() {
        known_location(format!("paths[{i}].start_location"), &p.start_location)?;
        known_location(format!("paths[{i}].end_location"), &p.end_location)?;
        check_non_negative(format!("paths[{i}].distance"), p.distance)?;
        if p.start_location == p.end_location {
            return Err(Error::invalid(format!("paths[{i}]"), "a path must join two different locations"));
        }
        // Paths are bidirectional: a second one between the same two locations is a copy (dropped) or
        // a contradiction (refused), never a choice left to the planner.
        let (a, b) = (p.start_location.as_str(), p.end_location.as_str());
        match between.get(&(a.min(b), a.max(b))) {
            Some(&k) if paths.get(k).is_some_and(|q: &Edge| q.distance == p.distance) => {}
            Some(&k) => {
                return Err(Error::invalid(
                    format!("paths[{i}]"),
                    format!(
                        "a second path between {} and {} with distance {} (paths[{}] has distance {}); keep one",
                        quoted(&p.start_location),
                        quoted(&p.end_location),
                        p.distance,
                        path_places[k],
                        paths[k].distance
                    ),
                ));
            }
            None => {
                between.insert((a.min(b), a.max(b)), paths.len());
                paths.push(Edge { from: p.start_location.clone(), to: p.end_location.clone(), distance: p.distance });
                path_places.push(i);
            }
        }
    }

    let mut tasks = Vec::new();
    for (i, t) in spec.tasks.iter().enumerate() {
        for (j, x) in t.instances.iter().enumerate() {
            known_location(format!("tasks[{i}].instances[{j}].location"), &x.location)?;
            tasks.push(Task {
                id: x.id.clone(),
                task_type: t.id.clone(),
                location: x.location.clone(),
                optional: x.optional,
            });
        }
    }
    if tasks.is_empty() {
        return Err(Error::invalid("tasks", "the mission has no task instance"));
    }

    let constraints = &spec.constraints;
    check_fraction(
        "constraints.mission_probability_of_success".into(),
        constraints.mission_probability_of_success,
        false,
    )?;
    check_fraction("constraints.min_assignment_probability".into(), constraints.min_assignment_probability, false)?;
    if let Some(d) = constraints.deadline {
        check_non_negative("constraints.deadline".into(), d)?;
    }
    if let Some(d) = constraints.worst_case_deadline {
        check_non_negative("constraints.worst_case_deadline".into(), d)?;
    }

    if spec.agents.is_empty() {
        return Err(Error::invalid("agents", "the mission has no agent"));
    }
    let task_types: BTreeSet<&str> = spec.tasks.iter().map(|t| t.id.as_str()).collect();
    let mut type_duration = HashMap::new();
    for (i, t) in spec.tasks.iter().enumerate() {
        if let Some(d) = t.duration {
            check_non_negative(format!("tasks[{i}].duration"), d)?;
        }
        type_duration.insert(t.id.as_str(), t.duration);
    }
    let mut agents = Vec::new();
    for (i, a) in spec.agents.iter().enumerate() {
        known_location(format!("agents[{i}].initial_location"), &a.initial_location)?;
        check_unique(
            a.tasks.iter().enumerate().map(|(j, c)| (format!("agents[{i}].tasks[{j}].type"), c.task_type.as_str())),
        )?;
        let mut capabilities = Vec::new();
        for (j, c) in a.tasks.iter().enumerate() {
            let place = format!("agents[{i}].tasks[{j}]");
            if !task_types.contains(c.task_type.as_str()) {
                return Err(Error::invalid(
                    format!("{place}.type"),
                    format!("{} names no task type", quoted(&c.task_type)),
                ));
            }
            check_fraction(format!("{place}.probability_of_success"), c.probability_of_success, true)?;
            check_non_negative(format!("{place}.cost"), c.cost)?;
            if c.number_of_retries < 1 {
                return Err(Error::invalid(
                    format!("{place}.number_of_retries"),
                    "0 is less than 1 (it bounds the attempts)",
                ));
            }
            if let Some(d) = c.duration {
                check_non_negative(format!("{place}.duration"), d)?;
            }
            capabilities.push(Capability {
                task_type: c.task_type.clone(),
                probability_of_success: c.probability_of_success,
                cost: c.cost,
                max_attempts: c.number_of_retries,
                duration: c.duration.or(type_duration[c.task_type.as_str()]),
            });
        }
        if let Some(w) = a.max_work {
            check_non_negative(format!("agents[{i}].max_work"), w)?;
        }
        if let Some(s) = a.speed
            && !(s.is_finite() && s > 0.0)
        {
            return Err(Error::invalid(format!("agents[{i}].speed"), format!("{s} is not a positive number")));
        }
        agents.push(Agent {
            id: a.id.clone(),
            kind: a.kind.clone(),
            location: a.initial_location.clone(),
            capabilities,
            max_work: a.max_work,
            speed: a.speed,
        });
    }

    let mut capacities = Vec::with_capacity(spec.locations.len());
    for (i, l) in spec.locations.iter().enumerate() {
        match l.capacity {
            Some(0) => {
                return Err(Error::invalid(
                    format!("locations[{i}].capacity"),
                    "0: a location must hold at least one agent (omit it for the paper's one)",
                ));
            }
            c => capacities.push(c.unwrap_or(1)),
        }
    }
    let mission = Mission::new(
        name.to_string(),
        spec.locations.iter().map(|l| l.id.clone()).collect(),
        capacities,
        paths,
        tasks,
        agents,
        Requirements {
            mission_probability_of_success: constraints.mission_probability_of_success,
            min_assignment_probability: constraints.min_assignment_probability,
            objective: spec.objective.unwrap_or_default(),
            deadline: constraints.deadline,
            worst_case_deadline: constraints.worst_case_deadline,
        },
        Vec::new(),
    );
    check_allocatable(spec, &mission)?;
    check_cost_scale(spec)?;
    Ok(mission)
}

/// The largest expected cost any plan could have must stay far inside double precision, or sums of
/// costs turn to infinity in the checkers. Bounded by every capability used on every instance of its
/// type at most attempts plus the give-up step, and every path walked by every agent once per location.
fn check_cost_scale(spec: &Spec) -> Result<()> {
    const LIMIT: f64 = 1e300;
    let instances =
        |task_type: &str| spec.tasks.iter().filter(|t| t.id == task_type).map(|t| t.instances.len()).sum::<usize>();
    let walks = (spec.agents.len() * spec.locations.len().max(1)) as f64;
    let terms = spec
        .agents
        .iter()
        .enumerate()
        .flat_map(|(i, a)| {
            a.tasks.iter().enumerate().map(move |(j, c)| {
                let n = (f64::from(c.number_of_retries) + 1.0) * instances(&c.task_type) as f64;
                (format!("agents[{i}].tasks[{j}].cost"), c.cost, c.cost * n)
            })
        })
        .chain(
            spec.paths
                .iter()
                .enumerate()
                .map(|(i, p)| (format!("paths[{i}].distance"), p.distance, p.distance * walks)),
        );
    let (mut total, mut largest) = (0.0, None::<(String, f64, f64)>);
    for (place, value, term) in terms {
        total += term;
        if largest.as_ref().is_none_or(|l| term > l.2) {
            largest = Some((place, value, term));
        }
    }
    match largest {
        Some((place, value, _)) if total.is_nan() || total > LIMIT => Err(Error::invalid(
            place,
            format!(
                "{value} is too large: the mission's costs could add up to {total:e}, beyond {LIMIT:e} where \
                 sums of expected costs lose every digit or overflow double precision"
            ),
        )),
        _ => Ok(()),
    }
}

/// Every task instance needs an agent with PSuccess >= gamma that can reach its location.
fn check_allocatable(spec: &Spec, mission: &Mission) -> Result<()> {
    let reach = Reach::new(mission);
    let gamma = mission.requirements.min_assignment_probability;
    for (i, t) in spec.tasks.iter().enumerate() {
        for (j, x) in t.instances.iter().enumerate() {
            let capable: Vec<&Agent> = mission.agents.iter().filter(|a| mission.can_allocate(&a.id, &x.id)).collect();
            let place = format!("tasks[{i}].instances[{j}]");
            if capable.is_empty() {
                return Err(Error::invalid(
                    place,
                    format!(
                        "no agent can do {} (type {}) with probability_of_success >= {gamma}",
                        quoted(&x.id),
                        quoted(&t.id)
                    ),
                ));
            }
            if !capable.iter().any(|a| reach.reaches(&a.id, &x.location)) {
                let names: Vec<String> = capable.iter().map(|a| quoted(&a.id)).collect();
                return Err(Error::invalid(
                    format!("{place}.location"),
                    format!(
                        "{} is unreachable from every agent able to do {} ({})",
                        quoted(&x.location),
                        quoted(&x.id),
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Where each agent can go from its start (C1), computed once per mission and start.
pub struct Reach<'a> {
    mission: &'a Mission,
    /// Per agent (by place), the locations reachable from its start.
    from_start: Vec<std::rc::Rc<Vec<bool>>>,
}

impl<'a> Reach<'a> {
    pub fn new(mission: &'a Mission) -> Reach<'a> {
        let mut by_start: HashMap<usize, std::rc::Rc<Vec<bool>>> = HashMap::new();
        let from_start = mission
            .agents
            .iter()
            .map(|a| {
                let start = mission.location(&a.location).expect("an agent's start is a location");
                by_start.entry(start).or_insert_with(|| std::rc::Rc::new(mission.reachable(start))).clone()
            })
            .collect();
        Reach { mission, from_start }
    }

    /// The agent can get to the location.
    pub fn reaches(&self, agent: &str, location: &str) -> bool {
        let agent = self.mission.index.agents.get(agent);
        match (agent, self.mission.location(location)) {
            (Some(&a), Some(l)) => self.from_start[a][l],
            _ => false,
        }
    }

    /// The agent may be given the task: PSuccess >= gamma (C4), and the task's location reachable (C1).
    pub fn may_do(&self, agent: &str, task: &str) -> bool {
        self.mission.can_allocate(agent, task)
            && self.mission.task(task).is_some_and(|t| self.reaches(agent, &t.location))
    }
}

#[cfg(test)]
mod tests;
