//! The mission without its occupancy rule (C3) as a routing problem, for the `cpsat` engine
//! (scripts/routing.py): each agent an open route from its start over the locations of the tasks it may
//! do (C4, reachable), co-located tasks sharing one visit, each task done once, travel the shortest-path
//! distances scaled to integers. Agents alike (one start, the same capability for every task) form one
//! group that shares a circuit, so the solver never tells identical agents apart.
//!
//! Every plan of the mission is a solution of this problem with at least its travel, so the problem's
//! optimum bounds the least travel from below; realise.rs turns its routes into a plan.

mod draft;
mod request;

use crate::error::{Error, Result};
use crate::mission::graph::{Graph, Scaling};
use crate::mission::psucc::RiskBudget;
use crate::mission::{Mission, Objective, Reach};
use crate::pddl::classical::{Rounding, Units};
use draft::Draft;
pub use request::{GroupRequest, Hint, Request, RouteReply, WORK_UNITS};
use std::collections::{BTreeMap, HashMap};

/// The most nodes (starts and task locations) whose distance matrix is sent to the solver.
const MAX_NODES: usize = 2000;

/// The most arcs (over every group's circuit) of a problem whose objective counts step-asides: past
/// it they slow CP-SAT's first solutions tenfold (100 tasks x 20 agents apart: none in 20 s, where the
/// travel alone gives one within 1% of the optimum).
const ASIDE_ARCS: usize = 20_000;

/// The cost of a pair of nodes that no agent can travel between (C1 keeps such visits out).
const UNREACHABLE_UNITS: u64 = 1 << 50;

/// The units of risk of the cpsat engine's budget: a relative rounding of 10^-9 of the budget per task.
pub const FINE_UNITS: u32 = 1_000_000_000;

/// The routing problem of one mission, with what maps its numbers back to the mission's ids.
#[derive(Debug, Clone)]
pub struct RoutingProblem {
    pub request: Request,
    /// The location of each node.
    pub(crate) nodes: Vec<String>,
    /// The agents of each group, in the mission's order.
    pub(crate) groups: Vec<Vec<String>>,
    /// How distances became the problem's whole units.
    pub scaling: Scaling,
    /// What the problem's objective is.
    pub objective: Objective,
}

/// The engine's solution in the mission's ids.
#[derive(Debug, Clone, PartialEq)]
pub struct Routes {
    /// Per agent that moves or does a task, in the mission's agent order.
    pub routes: Vec<Route>,
    /// The objective of the routes (their travel, and with the cost objective what their assignments
    /// add), in the problem's units.
    pub units: u64,
    /// The engine's proven lower bound on the problem's objective, in its units.
    pub bound_units: u64,
    /// The objective and the bound in the mission's distance.
    pub travel: f64,
    pub bound: f64,
    /// The engine proved `travel` least (bound = travel).
    pub optimal: bool,
    /// The arcs used, to ask for a different solution.
    pub arcs: Vec<(usize, usize, usize)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub agent: String,
    /// Tasks done where the agent starts, before it leaves.
    pub at_start: Vec<String>,
    /// The locations visited in order, each with the tasks done there.
    pub stops: Vec<(String, Vec<String>)>,
}

impl Routes {
    /// (agent, task) of every task the routes do.
    pub fn tasks(&self) -> impl Iterator<Item = (&str, &str)> {
        self.routes.iter().flat_map(|r| {
            let stops = r.stops.iter().flat_map(|(_, tasks)| tasks);
            r.at_start.iter().chain(stops).map(|t| (r.agent.as_str(), t.as_str()))
        })
    }
}

impl RoutingProblem {
    /// The problem of `mission`, with p_succ's budget in `units` where given (None: cost-only).
    pub fn new(mission: &Mission, graph: &Graph, units: Option<Units>) -> Result<RoutingProblem> {
        let reach = Reach::new(mission);
        let budget = RiskBudget::new(mission);
        // Agents alike: the same start, and the same capability (PSuccess, attempts; with the cost
        // objective its cost too) for every task. (start, each task's (PSuccess bits, attempts, cost
        // bits) where the agent may do it) -> the agents.
        let objective = mission.requirements.objective;
        // An agent whose work is limited is alone in its group (the limit is each agent's own); with
        // times, agents alike move at one speed and take as long per task.
        let timed = objective == Objective::Makespan || mission.requirements.nominal_deadline().is_some();
        type Kind = (String, Option<String>, Option<u64>, Vec<Option<(u64, u32, u64, u64)>>);
        let mut by_kind: BTreeMap<Kind, Vec<String>> = BTreeMap::new();
        for a in &mission.agents {
            let capabilities = mission
                .tasks
                .iter()
                .map(|t| {
                    reach.may_do(&a.id, &t.id).then(|| mission.capability(&a.id, &t.id)).flatten().map(|c| {
                        let cost = if objective.adds_cost() { c.cost.to_bits() } else { 0 };
                        let duration = if timed { mission.attempt_time(&a.id, &t.id).to_bits() } else { 0 };
                        (c.probability_of_success.to_bits(), c.max_attempts, cost, duration)
                    })
                })
                .collect();
            let alone = a.max_work.map(|_| a.id.clone());
            let speed = a.speed.filter(|_| timed).map(f64::to_bits);
            by_kind.entry((a.location.clone(), alone, speed, capabilities)).or_default().push(a.id.clone());
        }
        let mut groups: Vec<Vec<String>> = by_kind.into_values().collect();
        let order = |g: &Vec<String>| mission.agents.iter().position(|a| a.id == g[0]);
        groups.sort_by_key(order);

        let mut nodes: Vec<String> = Vec::new();
        let mut numbered: HashMap<String, usize> = HashMap::new();
        let mut node = |location: &str| {
            *numbered.entry(location.to_string()).or_insert_with(|| {
                nodes.push(location.to_string());
                nodes.len() - 1
            })
        };
        let tasks: Vec<usize> = mission.tasks.iter().map(|t| node(&t.location)).collect();
        let mut group_requests = Vec::with_capacity(groups.len());
        for members in &groups {
            let agent = mission.agent(&members[0]).expect("a mission's agent");
            let start = node(&agent.location);
            let tasks: Vec<(usize, u64)> = mission
                .tasks
                .iter()
                .enumerate()
                .filter(|(_, t)| reach.may_do(&agent.id, &t.id))
                .filter_map(|(i, t)| match units {
                    None => Some((i, 0)),
                    Some(u) => u.of(&budget, mission, &agent.id, &t.id).map(|n| (i, u64::from(n))),
                })
                .collect();
            let cost = objective.adds_cost().then(|| {
                let of = |t: usize| objective.assignment(mission, &agent.id, &mission.tasks[t].id).unwrap_or(0.0);
                tasks.iter().map(|&(t, _)| graph.scaling.cost(of(t))).collect()
            });
            let max_work = agent.max_work.map(|w| (w * WORK_UNITS).ceil() as u64);
            let work = max_work.map(|_| {
                let of = |t: usize| mission.work(&agent.id, &mission.tasks[t].id).unwrap_or(0.0);
                tasks.iter().map(|&(t, _)| (of(t) * WORK_UNITS).floor() as u64).collect()
            });
            group_requests.push(GroupRequest {
                start,
                agents: members.len(),
                tasks,
                cost,
                max_work,
                work,
                time: None,
                task_time: None,
            });
        }
        let clock = crate::mission::timing::units(mission);
        if timed {
            for (members, group) in groups.iter().zip(&mut group_requests) {
                let agent = &members[0];
                let ids: Vec<usize> = group
                    .nodes(&tasks)
                    .iter()
                    .map(|&n| mission.location(&nodes[n]).expect("a mission's location"))
                    .collect();
                let units = |t: f64| clock.cost(t);
                group.time = Some(
                    ids.iter()
                        .map(|&from| {
                            let time = crate::mission::timing::times_from(mission, agent, from);
                            ids.iter().map(|&to| units(time[to])).collect()
                        })
                        .collect(),
                );
                group.task_time = Some(
                    group
                        .tasks
                        .iter()
                        .map(|&(t, _)| units(mission.attempt_time(agent, &mission.tasks[t].id)))
                        .collect(),
                );
            }
        }
        if nodes.len() > MAX_NODES {
            return Err(Error::Planner(format!(
                "the routing problem has {} locations of starts and tasks, more than the {MAX_NODES} the cpsat \
                 engine takes",
                nodes.len()
            )));
        }
        let ids: Vec<usize> = nodes.iter().map(|n| graph.index(n).expect("a mission's location")).collect();
        let arcs: usize = group_requests
            .iter()
            .map(|g| {
                let mut visited: Vec<usize> = g.tasks.iter().map(|&(t, _)| tasks[t]).collect();
                visited.sort_unstable();
                visited.dedup();
                (visited.len() + 1).pow(2)
            })
            .sum();
        // Step-asides cost travel, which the makespan does not count; a location that holds more than
        // one agent forces none.
        let leave = (arcs <= ASIDE_ARCS && objective != Objective::Makespan).then(|| {
            ids.iter()
                .map(|&n| match graph.capacity[n] {
                    1 => graph.edges(n).iter().map(|&(_, c)| c).min().unwrap_or(0),
                    _ => 0,
                })
                .collect()
        });
        // Unreachable pairs are never asked (C1 leaves them out): a large cost that sums without overflow.
        let distance = ids
            .iter()
            .map(|&from| {
                let cost = graph.costs_from(from);
                ids.iter().map(|&to| cost[to].unwrap_or(UNREACHABLE_UNITS)).collect()
            })
            .collect();
        Ok(RoutingProblem {
            request: Request {
                distance,
                tasks,
                groups: group_requests,
                risk_budget: units.map(|u| u64::from(u.units)),
                forbid: Vec::new(),
                work: None,
                leave,
                makespan: objective == Objective::Makespan,
                // No plan that meets the deadline has a relaxed time above it in units (rounded down).
                deadline: mission.requirements.nominal_deadline().map(|d| clock.cost(d)),
                hint: None,
            },
            nodes,
            groups,
            scaling: if objective == Objective::Makespan { clock } else { graph.scaling },
            objective,
        })
    }

    /// Routes without a solver (draft.rs): greedy, then improved by local search until `deadline`.
    pub fn drafted(&self, mission: &Mission, deadline: &crate::clock::Deadline) -> Result<Routes> {
        if let Some(draft) = Draft::balanced(&self.request) {
            return self.of_draft(mission, &draft);
        }
        let mut draft = Draft::greedy(&self.request)
            .ok_or_else(|| Error::Internal("a task has no group in the routing problem".into()))?;
        draft.improve(&self.request, deadline);
        self.of_draft(mission, &draft)
    }

    /// A solver's routes improved by local search until `deadline`, where that saves travel.
    pub fn improved(
        &self,
        mission: &Mission,
        routes: &Routes,
        deadline: &crate::clock::Deadline,
    ) -> Result<Option<Routes>> {
        // Its moves save travel, not time.
        if self.request.makespan {
            return Ok(None);
        }
        let task = |id: &str| mission.tasks.iter().position(|t| t.id == id);
        let group = |agent: &str| self.groups.iter().position(|members| members.iter().any(|a| a == agent));
        let mut task_groups = vec![usize::MAX; mission.tasks.len()];
        for (agent, t) in routes.tasks() {
            if let (Some(t), Some(g)) = (task(t), group(agent)) {
                task_groups[t] = g;
            }
        }
        if task_groups.contains(&usize::MAX) {
            return Err(Error::Internal("routes that leave a task without its group".into()));
        }
        let mut draft = Draft::from_arcs(&self.request, &routes.arcs, task_groups);
        let before = draft.objective(&self.request);
        draft.improve(&self.request, deadline);
        if draft.objective(&self.request) >= before {
            return Ok(None);
        }
        self.of_draft(mission, &draft).map(Some)
    }

    fn of_draft(&self, mission: &Mission, draft: &Draft) -> Result<Routes> {
        self.routes(mission, &draft.replies(), &draft.task_groups, draft.objective(&self.request), 0, false)
    }

    /// The routes as a hint for the solver: their arcs and each task's group.
    pub fn hint(&self, mission: &Mission, routes: &Routes) -> Hint {
        let group = |agent: &str| self.groups.iter().position(|members| members.iter().any(|a| a == agent));
        let mut tasks = vec![0; mission.tasks.len()];
        let index: HashMap<&str, usize> = mission.tasks.iter().enumerate().map(|(i, t)| (t.id.as_str(), i)).collect();
        for (agent, t) in routes.tasks() {
            if let (Some(&t), Some(g)) = (index.get(t), group(agent)) {
                tasks[t] = g;
            }
        }
        Hint { arcs: routes.arcs.clone(), tasks }
    }

    /// What the routes' assignments add to the objective, in units (0 for travel).
    pub fn assigned_units(&self, mission: &Mission, routes: &Routes) -> u64 {
        if !mission.requirements.objective.adds_cost() {
            return 0;
        }
        // Lookups built once: a routing's tasks are many on a fleet.
        let task: HashMap<&str, usize> = mission.tasks.iter().enumerate().map(|(i, t)| (t.id.as_str(), i)).collect();
        let group: HashMap<&str, usize> = self
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, members)| members.iter().map(move |a| (a.as_str(), g)))
            .collect();
        let cost: HashMap<(usize, usize), u64> = self
            .request
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, r)| r.tasks.iter().enumerate().map(move |(k, &(t, _))| ((t, g), r.cost_of(k))))
            .collect();
        routes.tasks().filter_map(|(agent, t)| cost.get(&(*task.get(t)?, *group.get(agent)?))).sum()
    }

    /// No allocation's assignments add fewer units: each task by the group for which it adds least.
    pub fn least_assigned_units(&self) -> u64 {
        let mut least = vec![u64::MAX; self.request.tasks.len()];
        for group in &self.request.groups {
            for (k, &(t, _)) in group.tasks.iter().enumerate() {
                least[t] = least[t].min(group.cost_of(k));
            }
        }
        least.into_iter().filter(|&c| c != u64::MAX).sum()
    }

    /// The units of the fine budget, rounded as asked.
    pub fn units(rounding: Rounding) -> Units {
        Units { units: FINE_UNITS, rounding }
    }

    /// The engine's routes in the mission's ids; `task_groups` is the group of each task.
    pub fn routes(
        &self,
        mission: &Mission,
        replies: &[RouteReply],
        task_groups: &[usize],
        travel: u64,
        bound: u64,
        optimal: bool,
    ) -> Result<Routes> {
        let bad = |what: String| Error::Planner(format!("the cpsat engine's reply is inconsistent: {what}"));
        if task_groups.len() != mission.tasks.len() {
            return Err(bad(format!("{} tasks allocated of {}", task_groups.len(), mission.tasks.len())));
        }
        let mut routes: Vec<Route> = Vec::new();
        let mut arcs = Vec::new();
        let mut used = vec![0usize; self.groups.len()];
        for r in replies {
            let members = self.groups.get(r.group).ok_or_else(|| bad(format!("group {}", r.group)))?;
            let agent =
                members.get(used[r.group]).ok_or_else(|| bad(format!("too many routes of group {}", r.group)))?;
            used[r.group] += 1;
            let mut from = self.request.groups[r.group].start;
            let mut stops = Vec::new();
            for &n in &r.stops {
                let location = self.nodes.get(n).ok_or_else(|| bad(format!("node {n}")))?;
                arcs.push((r.group, from, n));
                from = n;
                let here: Vec<String> = mission
                    .tasks
                    .iter()
                    .zip(task_groups)
                    .filter(|(t, g)| **g == r.group && &t.location == location)
                    .map(|(t, _)| t.id.clone())
                    .collect();
                stops.push((location.clone(), here));
            }
            // The open route's free way back to the depot is an arc of the solution too.
            arcs.push((r.group, from, self.request.groups[r.group].start));
            routes.push(Route { agent: agent.clone(), at_start: Vec::new(), stops });
        }
        // A task on its group's start is done there, by the group's first agent, before it leaves.
        for (t, &g) in mission.tasks.iter().zip(task_groups) {
            let start = self.request.groups.get(g).ok_or_else(|| bad(format!("group {g}")))?.start;
            if self.nodes[start] != t.location {
                continue;
            }
            let agent = &self.groups[g][0];
            match routes.iter_mut().find(|r| &r.agent == agent) {
                Some(r) => r.at_start.push(t.id.clone()),
                None => routes.push(Route { agent: agent.clone(), at_start: vec![t.id.clone()], stops: Vec::new() }),
            }
        }
        routes.sort_by_key(|r| mission.agents.iter().position(|a| a.id == r.agent));
        Ok(Routes {
            routes,
            units: travel,
            bound_units: bound,
            travel: self.scaling.distance(travel),
            bound: self.scaling.distance(bound),
            optimal,
            arcs,
        })
    }
}
