"""Executes an exported behaviour tree with BehaviorTree.CPP v4 (behaviortreepy) many times, for
tests/runtime/behaviortree.rs. One JSON request on stdin:

    {"xml": PATH, "runs": N, "seed": S,
     "start": {agent: location}, "distance": [[from, to, d], ...],
     "capability": {agent: {task: [probability_of_success, cost]}},
     "bounds": {agent: {task: n}}}

The bindings' Python nodes take no ports, so each node of ours (Move, DoTask, GiveUp, WaitUntilLeft)
has its attributes replaced by name="k", k indexing the attributes read here; the tree is otherwise
the exported one. DoTask succeeds with the agent's PSuccess (a seeded generator) and costs CostT, Move
costs the path's distance, GiveUp costs CostT and fails (as the model's give-up step), and the agent
leaves the mission's locations; WaitUntilLeft
runs until the plan's action it names is done or that action's agent has stopped, WaitUntilRoom until
`needed` of its actions are. A location holds `capacity` agents (1 where the request gives none). The reply, on
stdout: the runs, the successes (the tree's SUCCESS), the sum of costs and of their squares, the
parsed attributes, and what a correct tree never does: a task attempted past its bound, an action of
an agent after its GiveUp, a move into a location that holds its capacity of other agents.
"""

import json
import random
import sys
import xml.etree.ElementTree as ET

import behaviortreepy as bt

OURS = ("Move", "DoTask", "GiveUp", "WaitUntilLeft", "WaitUntilRoom")
S = bt.NodeStatus


def main():
    request = json.load(sys.stdin)
    root = ET.parse(request["xml"]).getroot()
    nodes = []
    for element in root.iter():
        if element.tag in OURS and element.attrib:
            nodes.append({"tag": element.tag, **element.attrib})
            element.attrib.clear()
            element.set("name", str(len(nodes) - 1))
    for model in root.findall("TreeNodesModel"):
        root.remove(model)
    text = ET.tostring(root, encoding="unicode")

    distance = {}
    for a, b, d in request["distance"]:
        distance[(a, b)] = distance[(b, a)] = d
    capability = request["capability"]
    capacity = request.get("capacity", {})
    # The agent of each of the plan's actions, for WaitUntilRoom's moves out.
    by_action = {int(x["action"]): x["agent"] for x in nodes if x["tag"] in ("Move", "DoTask")}
    bounds = request["bounds"]
    rng = random.Random(request["seed"])
    state = {}

    def node(n):
        return nodes[int(n.name())]

    def act(agent):
        if agent in state["stopped"]:
            state["violations"]["after_give_up"] += 1

    def move(n):
        x = node(n)
        act(x["agent"])
        here = state["at"]
        holding = sum(at == x["to"] for other, at in here.items() if other != x["agent"])
        if holding >= capacity.get(x["to"], 1):
            state["violations"]["entered_occupied"] += 1
        here[x["agent"]] = x["to"]
        state["cost"] += distance[(x["from"], x["to"])]
        state["done"].add(int(x["action"]))
        return S.SUCCESS

    def do_task(n):
        x = node(n)
        act(x["agent"])
        key = (x["agent"], x["task"])
        state["attempts"][key] = state["attempts"].get(key, 0) + 1
        if state["attempts"][key] > bounds[x["agent"]][x["task"]]:
            state["violations"]["over_attempts"] += 1
        p, c = capability[x["agent"]][x["task"]]
        state["cost"] += c
        if rng.random() < p:
            state["done"].add(int(x["action"]))
            return S.SUCCESS
        return S.FAILURE

    def give_up(n):
        x = node(n)
        act(x["agent"])
        state["cost"] += capability[x["agent"]][x["task"]][1]
        state["stopped"].add(x["agent"])
        # A stopped agent leaves the mission's locations: it blocks nobody's way.
        state["at"].pop(x["agent"], None)
        return S.FAILURE

    def wait(n):
        x = node(n)
        if int(x["action"]) in state["done"] or x["occupant"] in state["stopped"]:
            return S.SUCCESS
        return S.RUNNING

    def room(n):
        x = node(n)
        actions = [int(a) for a in x["actions"].split(";")]
        done = sum(a in state["done"] or by_action[a] in state["stopped"] for a in actions)
        return S.SUCCESS if done >= int(x["needed"]) else S.RUNNING

    factory = bt.BehaviorTreeFactory()
    factory.register_simple_action("Move", move)
    factory.register_simple_action("DoTask", do_task)
    factory.register_simple_action("GiveUp", give_up)
    factory.register_simple_stateful_action("WaitUntilLeft", wait, wait, lambda n: None)
    factory.register_simple_stateful_action("WaitUntilRoom", room, room, lambda n: None)
    tree = factory.create_tree_from_text(text)

    successes, total, squares = 0, 0.0, 0.0
    violations = {"over_attempts": 0, "after_give_up": 0, "entered_occupied": 0}
    for _ in range(request["runs"]):
        state.update(cost=0.0, attempts={}, stopped=set(), done=set(), at=dict(request["start"]),
                     violations=violations)
        status = tree.tick_exactly_once()
        ticks = 1
        while status == S.RUNNING:
            status = tree.tick_exactly_once()
            ticks += 1
            if ticks > 100000:
                raise SystemExit("the tree keeps running: a wait that never ends")
        successes += status == S.SUCCESS
        total += state["cost"]
        squares += state["cost"] ** 2
    json.dump({"runs": request["runs"], "successes": successes, "cost_sum": total, "cost_squares": squares,
               "violations": violations, "nodes": nodes}, sys.stdout)


if __name__ == "__main__":
    main()
