#!/usr/bin/env python3
"""Solve a PDDL domain/problem pair with a named unified-planning engine.

Usage:
    plan.py --domain D.pddl --problem P.pddl --engine NAME [--timeout S]

Prints exactly one JSON object on stdout and exits 0 once it has been
printed.  Everything else (planner logs, library warnings, native output)
goes to stderr.  Shapes:

    {"status": "solved", "engine": NAME, "planner_status": "SOLVED_OPTIMALLY",
     "plan_text": "...", "actions": [{"name": "move", "parameters": [...]}, ...],
     "seconds": 1.23}
    {"status": "unsolvable", "engine": NAME, "planner_status": "UNSOLVABLE_...", "reason": "..."}
    {"status": "error", "reason": "..."}
    {"status": "missing_dependency", "reason": "No module named ..."}
"""

import argparse
import json
import os
import sys
import time

from driver_io import end_tree_with_parent, protect_stdout  # noqa: E402  (a file beside this one)

_OUT = protect_stdout()
end_tree_with_parent(os.path.dirname(os.path.abspath(__file__)))


def emit(obj):
    _OUT.write(json.dumps(obj) + "\n")
    _OUT.flush()
    sys.exit(0)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        emit({"status": "error", "reason": "bad arguments: " + message})


def _log_text(result, limit=4000):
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


def main():
    parser = _Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", required=True)
    parser.add_argument("--problem", required=True)
    parser.add_argument("--engine", required=True)
    parser.add_argument("--timeout", type=float, default=None)
    args = parser.parse_args()

    try:
        import unified_planning  # noqa: F401
        import up_enhsp  # noqa: F401
        from unified_planning.io import PDDLReader
        from unified_planning.shortcuts import OneshotPlanner, get_environment
        from unified_planning.engines import PlanGenerationResultStatus as St
    except ImportError as e:
        emit({"status": "missing_dependency", "reason": str(e)})

    import shutil
    if shutil.which("java") is None:
        emit({"status": "missing_dependency",
              "reason": "java not found (ENHSP needs Java 17+: apt-get install openjdk-17-jre-headless)"})

    _exact_numbers()
    engine = args.engine
    try:
        env = get_environment()
        env.credits_stream = None
        reader = PDDLReader(env)
        problem = reader.parse_problem(args.domain, args.problem)
    except Exception as e:  # parse errors, missing files
        emit({"status": "error", "engine": engine,
              "reason": f"PDDL parse failed: {type(e).__name__}: {e}"})

    try:
        with OneshotPlanner(name=engine) as planner:
            t0 = time.perf_counter()
            result = planner.solve(problem, timeout=args.timeout)
            seconds = time.perf_counter() - t0
    except Exception as e:  # unknown engine, unsupported problem kind, java missing
        reason = f"{type(e).__name__}: {e}"
        try:
            known = list(env.factory.engines)
            if engine not in known:
                reason = (f"unknown engine {engine!r} (installed: "
                          + ", ".join(n for n in known if "enhsp" in n) + ")")
        except Exception:
            pass
        emit({"status": "error", "engine": engine, "reason": reason})

    status = result.status
    if status in (St.SOLVED_SATISFICING, St.SOLVED_OPTIMALLY) and result.plan is not None:
        plan = result.plan
        actions = [{"name": ai.action.name,
                    "parameters": [_param_str(p) for p in ai.actual_parameters]}
                   for ai in plan.actions]
        emit({"status": "solved", "engine": engine, "planner_status": status.name,
              "plan_text": str(plan), "actions": actions, "seconds": seconds})

    log = _log_text(result)
    reason = status.name + (": " + log if log else "")
    # Only a proof (or an exhausted search) is "unsolvable"; a crash or memory-out is an error.
    unsolvable = status in (St.UNSOLVABLE_PROVEN, St.UNSOLVABLE_INCOMPLETELY)
    emit({"status": "unsolvable" if unsolvable else "error", "engine": engine,
          "planner_status": status.name, "reason": reason, "seconds": seconds})


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except BaseException as e:  # last resort: still one JSON object
        emit({"status": "error", "reason": f"{type(e).__name__}: {e}"})
