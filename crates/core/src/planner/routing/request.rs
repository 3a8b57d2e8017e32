//! The routing problem as scripts/routing.py reads it, and its routes as the engine answers them: the
//! wire between orchestrate and CP-SAT, and what draft.rs searches over.

use serde::{Deserialize, Serialize};

/// What the engine is asked for, as routing.py reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Request {
    pub distance: Vec<Vec<u64>>,
    pub tasks: Vec<usize>,
    pub groups: Vec<GroupRequest>,
    pub risk_budget: Option<u64>,
    /// Routes found before, as (group, from node, to node) arcs: a new solution differs in one.
    pub forbid: Vec<Vec<(usize, usize, usize)>>,
    /// The work a solve may do, in CP-SAT's deterministic seconds (about a second each): a solve
    /// stopped by it gives the same routes on any machine, however loaded. None: until the time-out.
    pub work: Option<f64>,
    /// Per node, the least cost of a path from it: what an agent standing there pays to step aside.
    /// Absent on a large problem, whose objective is then the routes' travel alone.
    pub leave: Option<Vec<u64>>,
    /// Minimise the latest time a route's last task is done (the groups carry their times).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub makespan: bool,
    /// No route's last task may be done later, in the problem's units of time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deadline: Option<u64>,
    /// A routing to start the search from: its arcs, and each task's group.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hint: Option<Hint>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hint {
    pub arcs: Vec<(usize, usize, usize)>,
    pub tasks: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupRequest {
    pub start: usize,
    pub agents: usize,
    /// (task, its units of risk for this group's agents).
    pub tasks: Vec<(usize, u64)>,
    /// With the cost objective, what each of `tasks` adds to the objective when this group does it,
    /// in the problem's units (rounded down).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<Vec<u64>>,
    /// An agent whose work is limited is a group of its own: its limit, and the work of each of
    /// `tasks`, in [`WORK_UNITS`] (the limit rounded up, the work down: the problem admits every
    /// allocation within the limits, and S2 keeps only plans that meet them exactly).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_work: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work: Option<Vec<u64>>,
    /// With times (the makespan objective, a deadline): the time between the group's [`nodes`]
    /// and of each of `tasks`, in the problem's units of time (rounded down).
    ///
    /// [`nodes`]: GroupRequest::nodes
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<Vec<Vec<u64>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub task_time: Option<Vec<u64>>,
}

/// Units of work per unit of cost.
pub const WORK_UNITS: f64 = 1e6;

impl GroupRequest {
    /// The nodes of the group's circuit as routing.py numbers them: its start, then the nodes of its
    /// tasks (`task_node` of each task) in increasing order.
    pub fn nodes(&self, task_node: &[usize]) -> Vec<usize> {
        let mut nodes: Vec<usize> =
            self.tasks.iter().map(|&(t, _)| task_node[t]).filter(|&n| n != self.start).collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes.insert(0, self.start);
        nodes
    }

    /// What the group doing task `t` (an index into `tasks`) adds to the objective.
    pub fn cost_of(&self, k: usize) -> u64 {
        self.cost.as_ref().map_or(0, |c| c[k])
    }
}

/// One route of the engine's reply: the nodes a group's agent visits after its start.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RouteReply {
    pub group: usize,
    pub stops: Vec<usize>,
}
