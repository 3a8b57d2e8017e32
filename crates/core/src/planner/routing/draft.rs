//! Solutions of the routing relaxation without a solver, fast at any size: a greedy draft (each task to
//! a group whose risk units for it are least, nearer starts first, so the draft meets any budget some
//! allocation meets; each group's visits on one route, nearest next), then local search (a group's
//! whole visit to a location moved to another route of any group that may do its tasks, a segment of
//! a route reversed) while a move saves travel within p_succ's budget. The plan to fall back on while
//! CP-SAT has none, and a better start than CP-SAT's routes where it stopped before its proof. With the
//! cost objective, what a task's group adds counts beside the travel in every choice. With the
//! makespan objective the draft is a list schedule instead (each task, longest first, to the agent
//! that would be done with it soonest), which the travel's local search does not touch.

use super::request::{Request, RouteReply};
use crate::clock::Deadline;
use std::collections::{HashMap, HashSet};

/// A routing of the relaxation: each task's group, and each route as its group and stops (nodes).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Draft {
    pub task_groups: Vec<usize>,
    pub routes: Vec<(usize, Vec<usize>)>,
}

/// A visit's move: what it saves, the route and place it leaves, the group and route (or a new one)
/// and place it joins, and the budget's units used after it.
struct Relocation {
    saving: u64,
    from: usize,
    at: usize,
    group: usize,
    route: Option<usize>,
    insert: usize,
    units: u64,
}

/// What the search needs of the problem, looked up once.
struct Problem<'r> {
    r: &'r Request,
    /// (task, group) -> the task's risk units for the group's agents, and what it adds to the
    /// objective, where they may do it.
    units: HashMap<(usize, usize), (u64, u64)>,
}

impl Problem<'_> {
    fn d(&self, a: usize, b: usize) -> u64 {
        self.r.distance[a][b]
    }

    fn start(&self, g: usize) -> usize {
        self.r.groups[g].start
    }

    /// The travel of a route of group `g`.
    fn travel(&self, g: usize, stops: &[usize]) -> u64 {
        let mut from = self.start(g);
        stops.iter().map(|&n| self.d(std::mem::replace(&mut from, n), n)).sum()
    }
}

/// A group's times: between its nodes, and of each of its tasks.
struct Clock<'r> {
    time: &'r [Vec<u64>],
    task: &'r [u64],
    place: HashMap<usize, usize>,
}

impl<'r> Clock<'r> {
    fn new(group: &'r super::request::GroupRequest, task_node: &[usize]) -> Option<Clock<'r>> {
        let place = group.nodes(task_node).into_iter().enumerate().map(|(i, n)| (n, i)).collect();
        Some(Clock { time: group.time.as_deref()?, task: group.task_time.as_deref()?, place })
    }

    fn between(&self, a: usize, b: usize) -> u64 {
        self.time[self.place[&a]][self.place[&b]]
    }
}

fn add((a, b): (u64, u64), (c, d): (u64, u64)) -> (u64, u64) {
    (a + c, b + d)
}

impl Draft {
    /// The greedy draft, or None where some task has no group (the problem is not a mission's).
    pub fn greedy(r: &Request) -> Option<Draft> {
        let mut task_groups = vec![usize::MAX; r.tasks.len()];
        let mut best = vec![(u64::MAX, u64::MAX); r.tasks.len()];
        for (g, group) in r.groups.iter().enumerate() {
            for (k, &(t, units)) in group.tasks.iter().enumerate() {
                let key = (units, r.distance[group.start][r.tasks[t]] + group.cost_of(k));
                if key < best[t] {
                    (best[t], task_groups[t]) = (key, g);
                }
            }
        }
        if task_groups.contains(&usize::MAX) {
            return None;
        }
        let mut routes = Vec::new();
        for (g, group) in r.groups.iter().enumerate() {
            let mut left: Vec<usize> = (0..r.tasks.len())
                .filter(|&t| task_groups[t] == g)
                .map(|t| r.tasks[t])
                .filter(|&n| n != group.start)
                .collect();
            left.sort_unstable();
            left.dedup();
            let (mut here, mut stops) = (group.start, Vec::new());
            while let Some(i) = (0..left.len()).min_by_key(|&i| (r.distance[here][left[i]], left[i])) {
                here = left.swap_remove(i);
                stops.push(here);
            }
            if !stops.is_empty() {
                routes.push((g, stops));
            }
        }
        Some(Draft { task_groups, routes })
    }

    /// A draft of a solver's routing: its arcs (group, from, to), route by route, each closed by its
    /// free way back to the start, and each task's group.
    pub fn from_arcs(r: &Request, arcs: &[(usize, usize, usize)], task_groups: Vec<usize>) -> Draft {
        let mut routes = Vec::new();
        let mut stops = Vec::new();
        for &(g, _, to) in arcs {
            if to == r.groups[g].start {
                routes.push((g, std::mem::take(&mut stops)));
            } else {
                stops.push(to);
            }
        }
        Draft { task_groups, routes }
    }

    /// A list schedule for the makespan objective: each task, those that take longest to reach and do
    /// first, to the agent (a route of a group that may do it) that would finish it soonest. None
    /// where the problem has no times, or the schedule exceeds p_succ's budget.
    pub fn balanced(r: &Request) -> Option<Draft> {
        let clocks: Vec<Clock> = r.groups.iter().map(|g| Clock::new(g, &r.tasks)).collect::<Option<_>>()?;
        // Each agent: its group, where it is, when it is done there, its stops.
        let mut agents: Vec<(usize, usize, u64, Vec<usize>)> = Vec::new();
        for (g, group) in r.groups.iter().enumerate() {
            agents.extend((0..group.agents).map(|_| (g, group.start, 0, Vec::new())));
        }
        let mut by_task: Vec<Vec<(usize, usize)>> = vec![Vec::new(); r.tasks.len()];
        for (g, group) in r.groups.iter().enumerate() {
            for (k, &(t, _)) in group.tasks.iter().enumerate() {
                by_task[t].push((g, k));
            }
        }
        let reach = |t: usize| {
            by_task[t].iter().map(|&(g, k)| clocks[g].between(r.groups[g].start, r.tasks[t]) + clocks[g].task[k]).min()
        };
        let mut order: Vec<usize> = (0..r.tasks.len()).collect();
        order.sort_by_key(|&t| std::cmp::Reverse(reach(t)));
        let mut task_groups = vec![usize::MAX; r.tasks.len()];
        let mut used = 0;
        for t in order {
            let node = r.tasks[t];
            // A group visits a node once: where one of its agents does, the task joins that visit.
            let mut best: Option<(u64, usize, usize)> = None;
            for &(g, k) in &by_task[t] {
                let clock = &clocks[g];
                // The group's tasks on its start are its first agent's, done before it leaves.
                let visiting = match node == r.groups[g].start {
                    true => agents.iter().position(|a| a.0 == g),
                    false => agents.iter().position(|a| a.0 == g && a.3.contains(&node)),
                };
                let candidates: Vec<usize> = match visiting {
                    Some(i) => vec![i],
                    None => (0..agents.len()).filter(|&i| agents[i].0 == g).collect(),
                };
                for i in candidates {
                    let (_, at, done, stops) = &agents[i];
                    let here = stops.contains(&node) || *at == node || node == r.groups[g].start;
                    let way = if here { 0 } else { clock.between(*at, node) };
                    let finish = done + way + clock.task[k];
                    if best.is_none_or(|b| finish < b.0) {
                        best = Some((finish, i, k));
                    }
                }
            }
            let (finish, i, k) = best?;
            let agent = &mut agents[i];
            if agent.1 != node && !agent.3.contains(&node) && node != r.groups[agent.0].start {
                agent.3.push(node);
                agent.1 = node;
            }
            agent.2 = finish;
            task_groups[t] = agent.0;
            used += r.groups[agent.0].tasks[k].1;
        }
        if used > r.risk_budget.unwrap_or(u64::MAX) {
            return None;
        }
        let routes = agents.into_iter().filter(|a| !a.3.is_empty()).map(|(g, _, _, stops)| (g, stops)).collect();
        Some(Draft { task_groups, routes })
    }

    /// The objective: the routes' travel and what each task's group adds; with times, the latest time
    /// a route's last task is done (waits for occupied locations aside).
    pub fn objective(&self, r: &Request) -> u64 {
        if r.makespan
            && let Some(clocks) = r.groups.iter().map(|g| Clock::new(g, &r.tasks)).collect::<Option<Vec<_>>>()
        {
            return self.makespan(r, &clocks);
        }
        let p = Problem { r, units: HashMap::new() };
        let assigned: u64 = r
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, group)| {
                group
                    .tasks
                    .iter()
                    .enumerate()
                    .filter(move |(_, (t, _))| self.task_groups[*t] == g)
                    .map(move |(k, _)| group.cost_of(k))
            })
            .sum();
        self.routes.iter().map(|(g, stops)| p.travel(*g, stops)).sum::<u64>() + assigned
    }

    /// The latest time a route's last task is done, or a group's tasks on its start (its first
    /// agent's, before it leaves).
    fn makespan(&self, r: &Request, clocks: &[Clock]) -> u64 {
        let mut at_start = vec![0; r.groups.len()];
        let mut work: HashMap<(usize, usize), u64> = HashMap::new();
        for (g, group) in r.groups.iter().enumerate() {
            for (k, &(t, _)) in group.tasks.iter().enumerate() {
                if self.task_groups[t] != g {
                    continue;
                }
                if r.tasks[t] == group.start {
                    at_start[g] += clocks[g].task[k];
                } else {
                    *work.entry((g, r.tasks[t])).or_default() += clocks[g].task[k];
                }
            }
        }
        // The group's first route is its first agent's, which does the tasks on the start first.
        let mut latest = 0;
        for (g, stops) in &self.routes {
            let mut from = r.groups[*g].start;
            let route: u64 = stops
                .iter()
                .map(|&n| {
                    clocks[*g].between(std::mem::replace(&mut from, n), n) + work.get(&(*g, n)).copied().unwrap_or(0)
                })
                .sum();
            latest = latest.max(route + std::mem::take(&mut at_start[*g]));
        }
        at_start.into_iter().fold(latest, u64::max)
    }

    pub fn replies(&self) -> Vec<RouteReply> {
        self.routes
            .iter()
            .filter(|(_, stops)| !stops.is_empty())
            .map(|(g, stops)| RouteReply { group: *g, stops: stops.clone() })
            .collect()
    }

    /// Local search until no move saves travel, or `deadline`.
    pub fn improve(&mut self, r: &Request, deadline: &Deadline) {
        let units = r
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, group)| {
                group.tasks.iter().enumerate().map(move |(k, &(t, u))| ((t, g), (u, group.cost_of(k))))
            })
            .collect();
        let p = Problem { r, units };
        let budget = r.risk_budget.unwrap_or(u64::MAX);
        let mut used: u64 = self.task_groups.iter().enumerate().map(|(t, &g)| p.units[&(t, g)].0).sum();
        while !deadline.passed() {
            let moved = self.move_a_visit(&p, budget, &mut used) || self.reverse_a_segment(&p);
            if !moved {
                break;
            }
        }
        self.routes.retain(|(_, stops)| !stops.is_empty());
    }

    /// Moves one visit (a group's tasks at one node of one of its routes) where it saves the most
    /// travel: into another route of a group that may do all its tasks, or a new route of a group
    /// with an agent to spare. Whether one was moved.
    fn move_a_visit(&mut self, p: &Problem, budget: u64, used: &mut u64) -> bool {
        let visited: HashSet<(usize, usize)> =
            self.routes.iter().flat_map(|(g, stops)| stops.iter().map(move |&n| (*g, n))).collect();
        let mut best: Option<Relocation> = None;
        for (i, (g1, stops)) in self.routes.iter().enumerate() {
            for (k, &u) in stops.iter().enumerate() {
                let prev = if k == 0 { p.start(*g1) } else { stops[k - 1] };
                let tasks: Vec<usize> =
                    (0..self.task_groups.len()).filter(|&t| self.task_groups[t] == *g1 && p.r.tasks[t] == u).collect();
                let (here, assigned_here) = tasks.iter().map(|&t| p.units[&(t, *g1)]).fold((0, 0), add);
                let removed = p.d(prev, u) + stops.get(k + 1).map_or(0, |&next| p.d(u, next))
                    - stops.get(k + 1).map_or(0, |&next| p.d(prev, next))
                    + assigned_here;
                for g2 in 0..p.r.groups.len() {
                    let Some((there, assigned_there)) =
                        tasks.iter().map(|&t| p.units.get(&(t, g2)).copied()).try_fold((0, 0), |s, u| Some(add(s, u?)))
                    else {
                        continue;
                    };
                    let after = *used - here + there;
                    if after > budget {
                        continue;
                    }
                    // Where g2 already is, the visit costs nothing more.
                    let free = g2 != *g1 && (p.start(g2) == u || visited.contains(&(g2, u)));
                    let (cost, route, at) = if free {
                        (0, None, 0)
                    } else {
                        let mut cheapest = None;
                        for (j, (g, other)) in self.routes.iter().enumerate().filter(|(j, (g, _))| *g == g2 && *j != i)
                        {
                            for at in 0..=other.len() {
                                let before = if at == 0 { p.start(*g) } else { other[at - 1] };
                                let added = p.d(before, u) + other.get(at).map_or(0, |&next| p.d(u, next))
                                    - other.get(at).map_or(0, |&next| p.d(before, next));
                                if cheapest.is_none_or(|(c, _, _)| added < c) {
                                    cheapest = Some((added, Some(j), at));
                                }
                            }
                        }
                        let routes = self.routes.iter().filter(|(g, s)| *g == g2 && !s.is_empty()).count();
                        let spare = routes < p.r.groups[g2].agents;
                        if spare && cheapest.is_none_or(|(c, _, _)| p.d(p.start(g2), u) < c) {
                            cheapest = Some((p.d(p.start(g2), u), None, 0));
                        }
                        match cheapest {
                            Some(c) => c,
                            None => continue,
                        }
                    };
                    let cost = cost + assigned_there;
                    if cost < removed && best.as_ref().is_none_or(|b| removed - cost > b.saving) {
                        best = Some(Relocation {
                            saving: removed - cost,
                            from: i,
                            at: k,
                            group: g2,
                            route,
                            insert: at,
                            units: after,
                        });
                    }
                }
            }
        }
        let Some(Relocation { from: i, at: k, group: g2, route, insert: at, units: after, .. }) = best else {
            return false;
        };
        let (g1, u) = (self.routes[i].0, self.routes[i].1[k]);
        self.routes[i].1.remove(k);
        for t in 0..self.task_groups.len() {
            if self.task_groups[t] == g1 && p.r.tasks[t] == u {
                self.task_groups[t] = g2;
            }
        }
        let free = p.start(g2) == u || self.routes.iter().any(|(g, s)| *g == g2 && s.contains(&u));
        if !free {
            match route {
                Some(j) => self.routes[j].1.insert(at, u),
                None => self.routes.push((g2, vec![u])),
            }
        }
        *used = after;
        true
    }

    /// Reverses the segment of a route whose reversal saves the most travel. Whether one was.
    fn reverse_a_segment(&mut self, p: &Problem) -> bool {
        let mut best: Option<(u64, usize, usize, usize)> = None;
        for (i, (g, stops)) in self.routes.iter().enumerate() {
            let before = |a: usize| if a == 0 { p.start(*g) } else { stops[a - 1] };
            for a in 0..stops.len() {
                for b in a + 1..stops.len() {
                    let old = p.d(before(a), stops[a]) + stops.get(b + 1).map_or(0, |&n| p.d(stops[b], n));
                    let new = p.d(before(a), stops[b]) + stops.get(b + 1).map_or(0, |&n| p.d(stops[a], n));
                    if new < old && best.is_none_or(|x| old - new > x.0) {
                        best = Some((old - new, i, a, b));
                    }
                }
            }
        }
        let Some((_, i, a, b)) = best else { return false };
        self.routes[i].1[a..=b].reverse();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{Generation, generate};
    use crate::mission::Mission;
    use crate::mission::graph::Graph;
    use crate::planner::routing::RoutingProblem;

    /// Whether the draft is a solution of the problem: every task to a group that may do it, within the
    /// budget, done where its group starts or on a visit of one of the group's routes, no group with more
    /// routes than agents, no visit that serves no task.
    fn solves(r: &Request, d: &Draft) -> bool {
        let units: HashMap<(usize, usize), u64> =
            r.groups.iter().enumerate().flat_map(|(g, x)| x.tasks.iter().map(move |&(t, u)| ((t, g), u))).collect();
        let used: Option<u64> = d.task_groups.iter().enumerate().map(|(t, &g)| units.get(&(t, g)).copied()).sum();
        let visited: HashSet<(usize, usize)> =
            d.routes.iter().flat_map(|(g, s)| s.iter().map(move |&n| (*g, n))).collect();
        let served = d
            .task_groups
            .iter()
            .enumerate()
            .all(|(t, &g)| r.groups[g].start == r.tasks[t] || visited.contains(&(g, r.tasks[t])));
        let useful = visited.iter().all(|&(g, n)| (0..r.tasks.len()).any(|t| d.task_groups[t] == g && r.tasks[t] == n));
        let agents =
            (0..r.groups.len()).all(|g| d.routes.iter().filter(|(x, _)| *x == g).count() <= r.groups[g].agents);
        used.is_some_and(|u| u <= r.risk_budget.unwrap_or(u64::MAX)) && served && useful && agents
    }

    #[test]
    fn the_local_search_keeps_a_solution_of_the_problem_and_never_travels_more() {
        let mut saved = 0;
        for seed in 0..40u64 {
            let (tasks, agents, grid) =
                [(12, 3, (3, 3)), (30, 6, (5, 5)), (60, 10, (6, 6)), (20, 8, (4, 4))][seed as usize % 4];
            let g = Generation {
                tasks,
                agents,
                seed,
                width: grid.0,
                height: grid.1,
                apart: seed % 3 != 0,
                varied: seed % 2 == 0,
                ..Generation::default()
            };
            let mission = Mission::from_spec("m", &generate(&g).unwrap()).unwrap();
            if crate::mission::psucc::check_reachable(&mission).is_err() {
                continue;
            }
            let graph = Graph::new(&mission);
            for units in [None, Some(RoutingProblem::units(crate::pddl::classical::Rounding::Down))] {
                let problem = RoutingProblem::new(&mission, &graph, units).unwrap();
                let r = &problem.request;
                let greedy = Draft::greedy(r).unwrap();
                assert!(solves(r, &greedy), "seed {seed}: the greedy draft");
                let mut improved = greedy.clone();
                improved.improve(r, &Deadline::after(&crate::clock::still(), std::time::Duration::from_secs(10)));
                assert!(solves(r, &improved), "seed {seed}: {improved:?}");
                assert!(improved.objective(r) <= greedy.objective(r), "seed {seed}");
                saved += greedy.objective(r) - improved.objective(r);
                // A solver's routes read back through their arcs are the same draft.
                let routes = problem.routes(&mission, &improved.replies(), &improved.task_groups, 0, 0, false).unwrap();
                let again = Draft::from_arcs(r, &routes.arcs, improved.task_groups.clone());
                assert_eq!(again.objective(r), improved.objective(r), "seed {seed}");
            }
        }
        assert!(saved > 0, "the local search saved nothing on 80 problems");
    }
}
