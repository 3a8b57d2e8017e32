#!/usr/bin/env python3
"""A long-lived planner worker: solves problems with engines pinned by name, one JSON request per line
on stdin, one JSON reply per line on stdout. PDDL engines run through unified-planning; "cpsat" solves
the relaxed routing model of routing.py on OR-Tools. Each package is imported on the first request that
needs it, so a worker that only routes never loads unified-planning.

Requests:
    {"id": 1, "engine": "symk-opt", "timeout": 30.0, "domain": "(define ...)", "problem": "(define ...)"}
    {"id": 2, "engine": "cpsat", "timeout": 30.0, "routing": {...}}   (see routing.py)
    {"id": 3, "engine": "cpsat", "timeout": 30.0, "warm": true}    load the engine's packages now
Replies (each with the request's "id"; "kind" is machine-readable):
    {"kind": "solved", "engine": NAME, "planner_status": "SOLVED_OPTIMALLY",
     "actions": [{"name": "move", "parameters": [...]}, ...], "seconds": 1.23, "peak_rss_kb": 430000, "log": "..."}
    {"kind": "routed", "engine": "cpsat", "planner_status": "OPTIMAL", "travel": 14, "bound": 14,
     "routes": [{"group": 0, "stops": [3, 5]}], "tasks": [group of each task], "seconds": 0.05, "log": "..."}
    {"kind": "unsolvable", "engine": NAME, "planner_status": "UNSOLVABLE_PROVEN", "reason": "...", "log": "..."}
    {"kind": "timeout" | "memout" | "error", "engine": NAME, "planner_status": ..., "reason": "...", "log": "..."}
    {"kind": "ready", "engine": NAME}   (to "warm")
    {"kind": "missing_dependency", "reason": "No module named ..."}

"timeout" is the time the engine may take: it stops itself then and the worker lives on. "seconds" is
the engine's own solve, without this worker's start; "peak_rss_kb" the largest resident memory of the
engine processes this worker has run (JVM, SymK); "reason" is one line, "log" the engine's own log.
Everything else (library warnings, native output) goes to stderr. When orchestrate goes (stdin
closes), the worker ends its whole tree (a running JVM or SymK search too).
"""

import json
import os
import queue
import sys
import time

from driver_io import end_tree_with_parent, protect_stdout  # noqa: E402  (a file beside this one)

_OUT = protect_stdout()
_REQUESTS = queue.Queue()
# The tree's TMPDIR (holding this worker's folder) is orchestrate's own only by its name: never a user's.
_TREE_TMP = os.environ.get("TMPDIR", "")
_TREE_FOLDERS = [_TREE_TMP] if os.path.basename(_TREE_TMP.rstrip("/")).startswith("orchestrate-tree-") else []
end_tree_with_parent([os.path.dirname(os.path.abspath(__file__))] + _TREE_FOLDERS, _REQUESTS)

# The package of each engine orchestrate may ask for, pinned by name (never discovered by problem kind).
ENGINES = {"symk-opt": "up_symk", "enhsp-opt": "up_enhsp", "enhsp": "up_enhsp", "cpsat": "ortools"}


def _log_text(result, limit=200000):
    parts = []
    for msg in getattr(result, "log_messages", None) or []:
        text = (getattr(msg, "message", "") or "").strip()
        if text:
            parts.append(text)
    text = "\n".join(parts)
    if len(text) > limit:
        text = "..." + text[-limit:]
    return text


def _exact_numbers():
    """ENHSP reads no exponent form, but unified-planning's PDDL writer (which writes the problem ENHSP
    reads) prints real constants through float's str: 5e-05, 1e+16. Print them exactly instead, in
    positional form, as our own templates do."""
    from decimal import Decimal, localcontext
    from unified_planning.io.pddl_writer import ConverterToPDDLString

    def walk_real_constant(self, expression, args):
        frac = expression.constant_value()
        with localcontext() as ctx:
            ctx.prec = 1100  # a double's exact decimal expansion has at most 767 significant digits
            return format(Decimal(frac.numerator) / Decimal(frac.denominator), "f")

    ConverterToPDDLString.walk_real_constant = walk_real_constant


def _param_str(p):
    try:
        if p.is_object_exp():
            return p.object().name
    except AttributeError:
        pass
    return str(p)


def _engine_peak_kb():
    """The largest resident set of the processes this worker waited for (the engines, and theirs)."""
    import resource

    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss


def _ready(engine):
    """None if the engine can run here, else the reply that says what is missing."""
    import importlib
    import shutil

    if engine not in ENGINES:
        return {"kind": "error", "engine": engine,
                "reason": f"unknown engine {engine!r} (pinned: {', '.join(ENGINES)})"}
    try:
        importlib.import_module(ENGINES[engine])
    except ImportError as e:
        return {"kind": "missing_dependency", "reason": str(e)}
    if ENGINES[engine] == "up_enhsp" and shutil.which("java") is None:
        return {"kind": "missing_dependency",
                "reason": "java not found (ENHSP needs Java 17+: apt-get install openjdk-17-jre-headless)"}
    return None


def _unified_planning():
    """Loads unified-planning once, on the first PDDL request."""
    global _UP_READY
    if not _UP_READY:
        from unified_planning.shortcuts import get_environment
        get_environment().credits_stream = None
        _exact_numbers()
        _UP_READY = True


_UP_READY = False


def solve(request):
    engine = request.get("engine", "")
    missing = _ready(engine)
    if missing:
        return missing
    if request.get("warm"):
        # What the engine's first solve would import, loaded before an adaptation needs it (A3).
        if engine == "cpsat":
            import ortools.sat.python.cp_model  # noqa: F401
        else:
            _unified_planning()
        return {"kind": "ready", "engine": engine}
    if engine == "cpsat":
        import routing
        return routing.solve(request)
    return solve_pddl(request)


def solve_pddl(request):
    _unified_planning()
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import OneshotPlanner, get_environment
    from unified_planning.engines import PlanGenerationResultStatus as St

    engine = request["engine"]
    try:
        problem = PDDLReader(get_environment()).parse_problem_string(request["domain"], request["problem"])
    except Exception as e:  # parse errors, missing files
        return {"kind": "error", "engine": engine, "reason": f"PDDL parse failed: {type(e).__name__}: {e}"}
    t0 = time.perf_counter()
    try:
        with OneshotPlanner(name=engine) as planner:
            result = planner.solve(problem, timeout=request.get("timeout"))
    except Exception as e:  # unsupported problem kind, an engine that crashed
        return {"kind": "error", "engine": engine, "reason": f"{type(e).__name__}: {e}"}
    seconds = time.perf_counter() - t0
    status = result.status
    if status in (St.SOLVED_SATISFICING, St.SOLVED_OPTIMALLY) and result.plan is not None:
        actions = [{"name": ai.action.name, "parameters": [_param_str(p) for p in ai.actual_parameters]}
                   for ai in result.plan.actions]
        return {"kind": "solved", "engine": engine, "planner_status": status.name, "actions": actions,
                "seconds": seconds, "peak_rss_kb": _engine_peak_kb(), "log": _log_text(result)}
    log = _log_text(result)
    # unified-planning's own statuses, so that orchestrate tells a proof from a crash or a memory-out.
    kind = {St.UNSOLVABLE_PROVEN: "unsolvable", St.UNSOLVABLE_INCOMPLETELY: "unsolvable",
            St.TIMEOUT: "timeout", St.MEMOUT: "memout"}.get(status, "error")
    reason = {"unsolvable": f"{engine} proved the problem unsolvable",
              "timeout": f"{engine} stopped at its time limit"}.get(kind, f"{engine} ended with {status.name}")
    return {"kind": kind, "engine": engine, "planner_status": status.name, "reason": reason, "log": log,
            "seconds": seconds}


def main():
    # Fast Downward's driver (SymK) writes output.sas into the working folder: each worker gets a folder
    # of its own (in its tree's TMPDIR), so that runs side by side never read each other's task.
    import tempfile
    os.chdir(tempfile.mkdtemp(prefix="plan-worker-"))
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # routing.py, beside this file
    while True:
        line = _REQUESTS.get()
        if not line.strip():
            continue
        request = {}
        try:
            request = json.loads(line)
            reply = solve(request)
        except Exception as e:  # last resort: still one JSON reply
            reply = {"kind": "error", "reason": f"{type(e).__name__}: {e}"}
        reply["id"] = request.get("id") if isinstance(request, dict) else None
        _OUT.write(json.dumps(reply) + "\n")
        _OUT.flush()


if __name__ == "__main__":
    main()
