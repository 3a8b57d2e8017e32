"""S2's relaxed routing model on OR-Tools CP-SAT, for plan.py's engine "cpsat".

The mission without its occupancy rule (C3) is a heterogeneous multi-vehicle routing problem, which
orchestrate builds (src/planner/routing.rs) and this module solves as given:

    {"distance": [[int]],          shortest-path travel between the problem's nodes, scaled to integers
     "tasks": [node],              the node of each task
     "groups": [{"start": node, "agents": k,
                 "tasks": [[task, risk_units], ...],  agents alike (one start, one capability set) and
                                                       the tasks they may do (C4, reachable)
                 "cost": [int] (optional),             with the cost objective, what each of those tasks
                                                       adds to the objective when the group does it
                 "max_work": int, "work": [int]        (optional) a lone agent's limit on the summed
                                                       work of its tasks, and each task's work
                 "time": [[int]], "task_time": [int]   (optional) the time between the group's nodes
                                                       (its start, then its task nodes in increasing
                                                       order) and of each of its tasks, scaled to
                                                       integers and rounded down
                }],
     "makespan": bool (optional),  minimise the latest time a route's last task is done (groups then
                                   carry their times), not the travel
     "deadline": int (optional),   no route's last task is done later (groups carry their times)
     "hint": {"arcs": [[group, from, to]], "tasks": [group]} (optional)  a routing to start from
     "risk_budget": int | null,    the sum of the risk units of the tasks done is at most this
     "forbid": [[[group, from, to], ...], ...],  routings found before, by their arcs: a solution
                                   differs from each in its moves (an arc left out, or a node visited
                                   by a group that did not visit it)
     "work": float | null,         CP-SAT's deterministic time the solve may take (the same answer on
                                   any machine, however loaded); the request's timeout bounds it too
     "leave": [int] | null}        per node, the least cost of a path from it: what stepping aside
                                   costs (null on a large problem: the objective is the travel alone)

The objective adds to the routes' travel the moves that occupancy forces on every plan of them and that
no route counts (an agent that stays on its start where another agent works, routes ending on one node):
still a lower bound on the travel of every plan, and one that steers the routes away from such conflicts.
With the cost objective it adds each task's cost by the group that does it, as given.

Each group is one AddMultipleCircuit over its start (the depot) and the nodes of its tasks: a node is
visited by one of the group's routes or skipped (a self-loop), a route is open (its return to the depot
costs nothing), at most k routes leave the depot (an idle group takes an empty route of its own). Alike agents share one circuit, so the model has no
symmetry among them. Each task is done by exactly one group that visits its node, or stands on it.
"""

import resource
import time


def solve(request):
    """The reply for one routing request (plan.py adds the id)."""
    from ortools.sat.python import cp_model

    problem = request["routing"]
    timeout = request.get("timeout")
    distance = problem["distance"]
    task_node = problem["tasks"]
    model = cp_model.CpModel()
    travel = []
    assigned = []  # the cost objective's terms: what a task adds when a group does it
    makespan = problem.get("makespan", False)
    deadline = problem.get("deadline")
    finish = []  # with times: when each visit's tasks are done, and each start's tasks
    horizon = 0  # no visit is done later
    assign = {}  # (task, group) -> (literal, risk units)
    arcs_of = []  # per group: (from node, to node, literal) of the arcs between distinct nodes
    visits = {}  # (group, node) -> literal "the group visits the node" (its start aside)
    ends = {}  # node -> literals of the routes that end there
    stays = {}  # start node -> literals "some agent of a group starting here never leaves"
    for g, group in enumerate(problem["groups"]):
        start = group["start"]
        nodes = [start] + sorted({task_node[t] for t, _ in group["tasks"]} - {start})
        visited = {}
        circuit = []
        arcs = []
        for i, u in enumerate(nodes):
            if i > 0:
                skip = model.NewBoolVar(f"g{g}_skip{u}")
                circuit.append((i, i, skip))
                visited[u] = skip.Not()
            for j, v in enumerate(nodes):
                if i != j:
                    arc = model.NewBoolVar(f"g{g}_{u}_{v}")
                    circuit.append((i, j, arc))
                    arcs.append((u, v, arc))
                    if j > 0:
                        travel.append(distance[u][v] * arc)
        if len(nodes) > 1:
            # CP-SAT's routes need one route through the depot at least: an idle group takes the empty
            # route through a node of its own (depot -> idle -> depot), free and counted as no agent.
            idle = len(nodes)
            circuit += [(0, idle, model.NewBoolVar(f"g{g}_idle")), (idle, 0, model.NewBoolVar(f"g{g}_back")),
                        (idle, idle, model.NewBoolVar(f"g{g}_busy"))]
            model.AddMultipleCircuit(circuit)
            routes = sum(arc for u, v, arc in arcs if u == start)
            model.Add(routes <= group["agents"])
            stay = model.NewBoolVar(f"g{g}_stays")
            model.Add(routes <= group["agents"] - 1).OnlyEnforceIf(stay)
            model.Add(routes == group["agents"]).OnlyEnforceIf(stay.Not())
        else:
            stay = model.NewConstant(1)
        stays.setdefault(start, []).append(stay)
        visits.update({(g, u): seen for u, seen in visited.items()})
        for u, v, arc in arcs:
            if v == start:
                ends.setdefault(u, []).append(arc)
        arcs_of.append(arcs)
        cost = group.get("cost")
        for k, (t, units) in enumerate(group["tasks"]):
            done = model.NewBoolVar(f"t{t}_g{g}")
            assign[(t, g)] = (done, units)
            if cost is not None and cost[k] > 0:
                assigned.append(cost[k] * done)
            if task_node[t] != start:
                model.AddImplication(done, visited[task_node[t]])
        # A visit serves a task (shortest-path distances obey the triangle inequality, so a visit that
        # serves none never helps).
        for u, seen in visited.items():
            model.AddBoolOr([assign[(t, g)][0] for t, _ in group["tasks"] if task_node[t] == u] + [seen.Not()])
        if group.get("max_work") is not None:
            model.Add(sum(w * assign[(t, g)][0] for (t, _), w in zip(group["tasks"], group["work"]))
                      <= group["max_work"])
        if group.get("time") is not None:
            done, latest = _timed(model, g, group, nodes, arcs, assign, task_node)
            finish += done
            horizon = max(horizon, latest)
    for t in range(len(task_node)):
        model.AddExactlyOne([done for (task, _), (done, _) in assign.items() if task == t])
    if problem.get("risk_budget") is not None:
        model.Add(sum(units * done for done, units in assign.values()) <= problem["risk_budget"])
    # What occupancy costs that the routes alone show, so that the objective stays a lower bound on the
    # travel of any plan of the routes: an agent that never leaves its start steps aside once another
    # group does a task there, and of the routes ending on one node all but one move on after their last
    # task. Each such move is an agent's own, outside every route's travel.
    aside = []
    leave = problem["leave"]
    for node, staying in stays.items() if leave is not None else []:
        visitors = [seen for (h, u), seen in visits.items() if u == node]
        if visitors and leave[node] > 0:
            steps = model.NewBoolVar(f"aside{node}")
            for stay in staying:
                for seen in visitors:
                    model.AddBoolOr([stay.Not(), seen.Not(), steps])
            aside.append(leave[node] * steps)
    for node, enders in ends.items() if leave is not None else []:
        if len(enders) > 1 and leave[node] > 0:
            extra = model.NewIntVar(0, len(enders) - 1, f"ends{node}")
            model.Add(extra >= sum(enders) - 1)
            aside.append(leave[node] * extra)
    objective = sum(travel) + sum(aside) + sum(assigned)
    if finish and (makespan or deadline is not None):
        latest = model.NewIntVar(0, horizon, "makespan")
        model.AddMaxEquality(latest, finish)
        if deadline is not None:
            model.Add(latest <= deadline)
        if makespan:
            objective = latest
    by_arc = {(g, u, v): arc for g, arcs in enumerate(arcs_of) for u, v, arc in arcs}
    for routes in problem.get("forbid") or []:
        # The same arcs and no other visit are the same moves: a node keeps the successor it had. Only
        # that routing is excluded (leaving out an arc alone would exclude its supersets too).
        arcs = {tuple(a) for a in routes}
        seen = {(g, v) for g, _, v in arcs}
        differs = [by_arc[a].Not() for a in arcs if a in by_arc]
        differs += [literal for key, literal in visits.items() if key not in seen]
        model.AddBoolOr(differs)
    model.Minimize(objective)
    hint = problem.get("hint")
    if hint is not None:
        used = {tuple(a) for a in hint["arcs"]}
        for g, arcs in enumerate(arcs_of):
            for u, v, arc in arcs:
                model.AddHint(arc, (g, u, v) in used)
        for (t, g), (done, _) in assign.items():
            model.AddHint(done, hint["tasks"][t] == g)

    solver = cp_model.CpSolver()
    if timeout is not None:
        solver.parameters.max_time_in_seconds = max(float(timeout), 0.01)
    if problem.get("work") is not None:
        solver.parameters.max_deterministic_time = float(problem["work"])
    # One worker, one seed: the same mission gives the same plan on every machine (CP-SAT's parallel
    # portfolio returns whichever of several optima a worker finds first).
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    # The circuits' full linear relaxation in the LP: its bound proves these optima about ten times
    # sooner (24 tasks x 6 agents apart: 0.23 s against 2.4 s; 100 x 20: 0.28 s against 1.9 s).
    solver.parameters.linearization_level = 2
    t0 = time.perf_counter()
    status = solver.Solve(model)
    seconds = time.perf_counter() - t0
    name = solver.StatusName(status)
    search = f"{solver.NumBranches()} branches, {solver.NumConflicts()} conflicts"
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return {"kind": "routed", "engine": "cpsat", "planner_status": name, "seconds": seconds,
                # CP-SAT runs in this worker: its peak is the worker's own.
                "peak_rss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                "travel": int(round(solver.ObjectiveValue())),
                "bound": int(round(solver.ObjectiveValue() if name == "OPTIMAL" else solver.BestObjectiveBound())),
                "routes": _routes(problem, arcs_of, solver),
                "tasks": [next(g for (task, g), (done, _) in assign.items() if task == t and solver.Value(done))
                          for t in range(len(task_node))],
                "log": f"CP-SAT {name} in {seconds:.3f} s: travel {solver.ObjectiveValue():g}, "
                       f"bound {solver.BestObjectiveBound():g}, {search}"}
    # The engine's account of a solve that found nothing, for planner.log: a proof is checkable there.
    account = f"CP-SAT {name} in {seconds:.3f} s: {search}"
    if status == cp_model.INFEASIBLE:
        return {"kind": "unsolvable", "engine": "cpsat", "planner_status": name, "seconds": seconds,
                "reason": "the relaxed routing model (without C3) has no solution", "log": account}
    if status == cp_model.UNKNOWN:
        return {"kind": "timeout", "engine": "cpsat", "planner_status": name, "seconds": seconds,
                "reason": f"no routing found in {seconds:.1f} s", "log": account}
    return {"kind": "error", "engine": "cpsat", "planner_status": name,
            "reason": f"CP-SAT: {name} {solver.SolutionInfo()}"}


def _timed(model, g, group, nodes, arcs, assign, task_node):
    """The times each of the group's visits is done: after the visit before it on its route, the way
    between and the group's tasks there. The group's tasks on its start, which the routes leave out,
    count as shared among its agents (a plan may share them so; realise.rs gives them to the first):
    the start's own finish is at least their share."""
    time, task_time = group["time"], group["task_time"]
    start = nodes[0]
    work = {u: [] for u in nodes}
    for (t, _), d in zip(group["tasks"], task_time):
        work[task_node[t]].append(d * assign[(t, g)][0])
    # No visit is done later than every way and every task, one after another.
    horizon = sum(max(row) for row in time) + sum(task_time)
    at = {start: model.NewIntVar(0, sum(task_time), f"g{g}_time{start}")}
    model.Add(group["agents"] * at[start] >= sum(work[start]))
    for u in nodes[1:]:
        at[u] = model.NewIntVar(0, horizon, f"g{g}_time{u}")
    place = {u: i for i, u in enumerate(nodes)}
    for u, v, arc in arcs:
        if v != start:
            # A lone agent leaves its start once its tasks there are done; of several alike, the
            # routes may leave at once (another agent may have done them).
            before = at[u] if u != start or group["agents"] == 1 else 0
            model.Add(at[v] >= before + time[place[u]][place[v]] + sum(work[v])).OnlyEnforceIf(arc)
    return list(at.values()), horizon


def _routes(problem, arcs_of, solver):
    """Each group's routes as the nodes visited in order, from the depot (not listed) on."""
    routes = []
    for g, arcs in enumerate(arcs_of):
        start = problem["groups"][g]["start"]
        succ = {}
        firsts = []
        for u, v, arc in arcs:
            if solver.Value(arc):
                if u == start:
                    firsts.append(v)
                elif v != start:
                    succ[u] = v
        for first in sorted(firsts):
            stops = [first]
            while stops[-1] in succ:
                stops.append(succ[stops[-1]])
            routes.append({"group": g, "stops": stops})
    return routes
