#!/usr/bin/env python3
"""Long-lived Storm worker speaking JSON lines.

Reads one JSON request per line on stdin and writes exactly one JSON reply
line per request on stdout (flushed), until EOF.  Nothing else is ever
written to stdout: fd 1 is pointed at stderr at start-up, so Storm's own
native log lines (which go to stdout) land on stderr.

Requests (every reply echoes "id"; failures are {"id":N,"ok":false,"kind":K,"error":msg}
with K machine-readable: "too_large", "missing_dependency", "bad_request" (a malformed request,
an unknown key, constant or label) or "error" (Storm failed); the worker keeps running):

  {"id":1,"op":"version"}
      -> {"id":1,"ok":true,"stormpy":"2.0.0","storm":"2.0.0","storm_long":"...",
          "linear_equation_solver":"TOPOLOGICAL"}
  {"id":2,"op":"load","key":K,"program":PRISM_TEXT,"properties":[P1,P2,...]}
      -> {"id":2,"ok":true,"undefined_constants":[...]}
  {"id":3,"op":"check","key":K,"constants":{"name":value,...}}
      -> {"id":3,"ok":true,"values":[v1,v2,...],"states":S,"transitions":T,"seconds":s}
     values are floats in property order (null when not finite, e.g. an
     expected reward that is infinite; true/false for qualitative properties).
  {"id":4,"op":"pareto","program":PRISM_MDP_TEXT,"property":"multi(...)",
   "max_states":1000000, "constants":{...}?, "precision":1e-4?}
      -> {"id":4,"ok":true,"states":S,"transitions":T,"points":[[p,c],...],
          "over_points":[[...],...],"seconds":s}
     points: Pareto-optimal vertices of Storm's under-approximation (achievable),
     sorted by the first objective; over_points: vertices of the
     over-approximation.  If the model exceeds max_states:
      -> {"id":4,"ok":false,"kind":"too_large","error":"too large: more than N states"}
     If the multi(...) query has a single quantitative objective (others are
     bounds) the reply is {"ok":true,"value":v,...} instead of points.
  {"id":5,"op":"unload","key":K} -> {"id":5,"ok":true}

Run with --selftest to verify closed-form precision (exit 0/1) and with
--bench N to time N checks of the closed-form model.
"""

import json
import math
import os
import re
import sys
import tempfile
import time




from driver_io import protect_stdout  # noqa: E402  (a file beside this one)

_OUT = protect_stdout()

try:
    import stormpy
    import stormpy.info
    from stormpy import developer as _dev
    from stormpy.environments import EquationSolverType
    _IMPORT_ERROR = None
except ImportError as _e:  # reported on every request
    stormpy = None
    _IMPORT_ERROR = str(_e)


class RequestError(Exception):
    """A request the worker refuses; `kind` says why, for orchestrate to act on without reading prose."""

    def __init__(self, message, kind="bad_request"):
        super().__init__(message)
        self.kind = kind


def make_environment():
    """Storm environment with the linear equation solver pinned to TOPOLOGICAL."""
    env = stormpy.Environment()
    env.solver().set_linear_equation_solver_type(EquationSolverType.TOPOLOGICAL)
    if env.solver().get_linear_equation_solver_type() != EquationSolverType.TOPOLOGICAL:
        raise RuntimeError("could not pin the TOPOLOGICAL linear equation solver")
    return env


def _parse_program(text):
    if not isinstance(text, str) or not text.strip():
        raise RequestError("'program' must be a non-empty string")
    fd, path = tempfile.mkstemp(suffix=".prism", prefix="storm_worker_")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return stormpy.parse_prism_program(path)
    finally:
        try:
            os.unlink(path)
        except OSError:
            pass


_REWARD_REF = re.compile(r'\{\s*"([^"]*)"\s*\}')
_LABEL_REF = re.compile(r'"([^"]*)"')


def _check_references(text, program):
    """Fail early on labels / reward models the program does not define
    (Storm would only notice when building the model)."""
    labels = {l.name for l in program.labels} | {"init", "deadlock"}
    rewards = {r.name for r in program.reward_models}
    for name in _REWARD_REF.findall(text):
        if name not in rewards:
            raise RequestError(f"property {text!r}: unknown reward model {name!r}")
    for name in _LABEL_REF.findall(_REWARD_REF.sub("", text)):
        if name not in labels:
            raise RequestError(f"property {text!r}: unknown label {name!r}")


def _undefined_constants(program):
    return [c.name for c in program.constants if not c.defined]


def _constants_arg(constants, undefined):
    if constants is None:
        constants = {}
    if not isinstance(constants, dict):
        raise RequestError("'constants' must be an object")
    missing = [n for n in undefined if n not in constants]
    if missing:
        raise RequestError("undefined constants without a value: " + ", ".join(missing))
    out = {}
    for name, value in constants.items():
        if not isinstance(value, (bool, int, float)):
            raise RequestError(f"constant {name!r}: value must be a number or boolean")
        out[name] = value
    return out


def _instantiate(program, constants, properties):
    if constants:
        return stormpy.instantiate_constants(program, constants, properties)
    return program, list(properties)


def _json_value(result, state):
    if result.is_quantitative():
        v = float(result.get_value(state))
        return v if math.isfinite(v) else None
    return bool(result.get_truth_values_vector().get(state))


class Worker:
    def __init__(self):
        self.env = make_environment() if stormpy is not None else None
        self.loaded = {}

    # -- ops -------------------------------------------------------------
    def op_version(self, req):
        return {"stormpy": getattr(stormpy, "__version__", "?"),
                "storm": stormpy.info.storm_version(),
                "storm_long": stormpy.info.storm_long_version(),
                "linear_equation_solver": self.env.solver().get_linear_equation_solver_type().name}

    def op_load(self, req):
        key = req.get("key")
        if not isinstance(key, str):
            raise RequestError("'key' must be a string")
        props_text = req.get("properties")
        if not isinstance(props_text, list) or not all(isinstance(p, str) for p in props_text):
            raise RequestError("'properties' must be a list of strings")
        program = _parse_program(req.get("program"))
        properties = []
        for text in props_text:
            _check_references(text, program)
            try:
                properties.append(stormpy.parse_property(text, program))
            except Exception as e:
                raise RequestError(f"property {text!r}: {e}")
        undefined = _undefined_constants(program)
        self.loaded[key] = (program, properties, undefined)
        return {"undefined_constants": undefined}

    def op_unload(self, req):
        self.loaded.pop(req.get("key"), None)
        return {}

    def op_check(self, req):
        key = req.get("key")
        if key not in self.loaded:
            raise RequestError(f"unknown key {key!r} (load it first)")
        program, properties, undefined = self.loaded[key]
        constants = _constants_arg(req.get("constants"), undefined)
        t0 = time.perf_counter()
        prog, props = _instantiate(program, constants, properties)
        model = stormpy.build_model(prog, props)
        init = list(model.initial_states)
        if len(init) != 1:
            raise RequestError(f"model has {len(init)} initial states, expected 1")
        values = []
        for prop in props:
            res = stormpy.model_checking(model, prop, only_initial_states=True,
                                         environment=self.env)
            values.append(_json_value(res, init[0]))
        seconds = time.perf_counter() - t0
        return {"values": values, "states": model.nr_states,
                "transitions": model.nr_transitions, "seconds": seconds}

    def op_pareto(self, req):
        max_states = req.get("max_states", 1000000)
        if not isinstance(max_states, int) or isinstance(max_states, bool) or max_states < 1:
            raise RequestError("'max_states' must be a positive integer")
        text = req.get("property")
        if not isinstance(text, str):
            raise RequestError("'property' must be a string")
        t0 = time.perf_counter()
        program = _parse_program(req.get("program"))
        _check_references(text, program)
        prop = stormpy.parse_property(text, program)
        formula = prop.get_raw_formula()
        if not formula.is_multi_objective_formula:
            raise RequestError("'property' must be a multi(...) formula")
        constants = _constants_arg(req.get("constants"), _undefined_constants(program))
        prog, props = _instantiate(program, constants, [prop])
        prop = props[0]
        formula = prop.get_raw_formula()

        # Stop exploring after max_states + 1 states: a complete model with
        # at most max_states states never carries the "unexplored" label.
        options = _dev.BuilderOptions([formula])
        explore = _dev.ExplicitModelBuilderOptions[float]()
        explore.exploration_state_limit = max_states + 1
        model = _dev.build_sparse_model[float](_dev.SymbolicModelDescription(prog),
                                               options, explore)
        if model.nr_states > max_states or model.labeling.contains_label("unexplored"):
            raise RequestError(f"too large: more than {max_states} states", "too_large")
        if model.model_type not in (stormpy.models.ModelType.MDP, stormpy.models.ModelType.MA):
            raise RequestError(f"multi-objective queries need an MDP, got {model.model_type.name}")

        env = self.env
        precision = req.get("precision")
        if precision is not None:
            env = make_environment()
            env.modelchecker().multi().precision = stormpy.Rational(repr(float(precision)))
        res = stormpy.model_checking(model, prop, environment=env)
        out = {"states": model.nr_states, "transitions": model.nr_transitions}
        if res.is_pareto_curve_check_result():
            maximize = [s.optimality_type == stormpy.logic.OptimizationDirection.MAXIMIZE
                        for s in formula.subformulas]
            under = _vertices(res.get_under_approximation())
            over = _vertices(res.get_over_approximation())
            out["points"] = sorted(_pareto_filter(under, maximize))
            out["over_points"] = sorted(over)
        else:
            init = list(model.initial_states)
            out["value"] = _json_value(res, init[0])
        out["seconds"] = time.perf_counter() - t0
        return out

    # -- dispatch ---------------------------------------------------------
    def handle(self, req):
        rid = req.get("id") if isinstance(req, dict) else None
        try:
            if not isinstance(req, dict):
                raise RequestError("request must be a JSON object")
            if _IMPORT_ERROR is not None:
                raise RequestError("missing_dependency: " + _IMPORT_ERROR, "missing_dependency")
            op = req.get("op")
            fn = getattr(self, f"op_{op}", None) if isinstance(op, str) else None
            if fn is None:
                raise RequestError(f"unknown op {op!r}")
            reply = {"id": rid, "ok": True}
            reply.update(fn(req))
            return reply
        except Exception as e:
            refused = isinstance(e, RequestError)
            msg = str(e) if refused else f"{type(e).__name__}: {e}"
            return {"id": rid, "ok": False, "kind": e.kind if refused else "error",
                    "error": msg.strip() or type(e).__name__}


def _vertices(polytope, eps=1e-9):
    """Vertices of a 2-D polytope from its halfspaces.  Storm 2.0's own vertex
    enumeration (polytope.vertices) works in doubles and can drop a vertex
    that lies on two halfspaces up to rounding, losing a point of the front."""
    halfspaces = [([float(x) for x in h.normal_vector], float(h.offset))
                  for h in polytope.halfspaces]
    if any(len(n) != 2 for n, _ in halfspaces):
        return [list(map(float, v)) for v in polytope.vertices]
    points = []
    for i, ((a, b), e) in enumerate(halfspaces):
        for (c, d), f in halfspaces[i + 1:]:
            det = a * d - b * c
            if abs(det) < 1e-12:
                continue
            x, y = (e * d - b * f) / det, (a * f - e * c) / det
            inside = all(n0 * x + n1 * y <= o + eps * max(1.0, abs(o))
                         for (n0, n1), o in halfspaces)
            if inside and not any(abs(x - p) <= eps and abs(y - q) <= eps for p, q in points):
                points.append([x, y])
    return points


def _pareto_filter(points, maximize, eps=1e-12):
    """Drop points dominated by another point (w.r.t. the objective directions)."""
    def better_eq(a, b):
        return all((x >= y - eps) if mx else (x <= y + eps) for x, y, mx in zip(a, b, maximize))

    keep = []
    for i, p in enumerate(points):
        dominated = any(j != i and better_eq(q, p) and not better_eq(p, q)
                        for j, q in enumerate(points))
        if not dominated and not any(better_eq(k, p) and better_eq(p, k) for k in keep):
            keep.append(p)
    return keep


def _write(obj):
    _OUT.write(json.dumps(obj, allow_nan=False) + "\n")
    _OUT.flush()


def serve():
    worker = Worker()
    for line in sys.stdin:
        line = line.strip()
        if not line:
            continue
        try:
            req = json.loads(line)
        except ValueError as e:
            _write({"id": None, "ok": False, "kind": "bad_request", "error": f"bad JSON: {e}"})
            continue
        _write(worker.handle(req))
    return 0


# ---------------------------------------------------------------------------
# Self-test: closed-form models.

_SELFTEST_DTMC = """dtmc
const int w_maxRetry_t1;
const double p_t1 = 0.97;
module w
  s : [0..3] init 0;   // 0 trying t1, 1 t1 done (move pending), 2 success, 3 gave up
  a : [0..w_maxRetry_t1] init 0;
  [try_t1] s=0 & a<w_maxRetry_t1 -> p_t1:(s'=1)&(a'=a+1) + (1-p_t1):(a'=a+1);
  [giveup] s=0 & a=w_maxRetry_t1 -> (s'=3);
  [move]   s=1 -> (s'=2);
  [stay]   s>=2 -> true;
endmodule
rewards "cost"
  [try_t1] true : 1;
  [giveup] true : 1;
  [move]   true : 1;
endrewards
label "success" = s=2;
label "done" = s>=2;
"""

# Cyclic variant: a failed attempt goes back to trying with probability 1/2.
_SELFTEST_CYCLIC = """dtmc
module w
  s : [0..3] init 0;
  [try]  s=0 -> 0.97:(s'=1) + 0.03:(s'=2);
  [back] s=2 -> 0.5:(s'=0) + 0.5:(s'=3);
  [move] s=1 -> (s'=3);
  [stay] s=3 -> true;
endmodule
rewards "cost"
  [try] true : 1;
  [back] true : 1;
  [move] true : 1;
endrewards
label "success" = s=1;
label "done" = s=3;
"""

_SELFTEST_MDP = """mdp
module m
  s : [0..3] init 0;
  [cheap] s=0 -> 0.7:(s'=1) + 0.3:(s'=2);
  [safe]  s=0 -> 0.99:(s'=1) + 0.01:(s'=2);
  [fin]   s=1 -> (s'=3);
  [fail]  s=2 -> (s'=3);
  [stay]  s=3 -> true;
endmodule
rewards "cost"
  [cheap] true : 1;
  [safe]  true : 5;
endrewards
label "success" = s=1;
label "done" = s=3;
"""

_PROPS = ['P=? [ F "success" ]', 'R{"cost"}=? [ F "done" ]']


def _closed_form(n, p=0.97):
    q = 1.0 - p
    prob = 1.0 - q ** n
    cost = sum(q ** i for i in range(n)) + q ** n * 1.0 + prob * 1.0
    return prob, cost


def selftest():
    w = Worker()
    ok = True

    def log(msg):
        print(msg, file=sys.stderr)

    r = w.handle({"id": 0, "op": "version"})
    log(f"version: {r}")
    ok &= r.get("ok") is True and r.get("linear_equation_solver") == "TOPOLOGICAL"

    r = w.handle({"id": 1, "op": "load", "key": "t", "program": _SELFTEST_DTMC,
                  "properties": _PROPS})
    ok &= r.get("ok") is True
    for n in (1, 2, 3, 5):
        r = w.handle({"id": 2, "op": "check", "key": "t", "constants": {"w_maxRetry_t1": n}})
        if not r.get("ok"):
            log(f"check n={n} failed: {r}")
            ok = False
            continue
        exp = _closed_form(n)
        errs = [abs(v - e) for v, e in zip(r["values"], exp)]
        good = all(e <= 1e-12 for e in errs)
        ok &= good
        log(f"n={n}: values={r['values']} expected={list(exp)} errors={errs} "
            f"states={r['states']} -> {'OK' if good else 'FAIL'}")

    r = w.handle({"id": 3, "op": "load", "key": "c", "program": _SELFTEST_CYCLIC,
                  "properties": _PROPS})
    ok &= r.get("ok") is True
    r = w.handle({"id": 4, "op": "check", "key": "c", "constants": {}})
    exp = (0.97 / 0.985, 2.0 / 0.985)
    errs = [abs(v - e) for v, e in zip(r.get("values", []), exp)] if r.get("ok") else [1]
    good = r.get("ok") and all(e <= 1e-12 for e in errs)
    ok &= bool(good)
    log(f"cyclic: {r.get('values')} expected={list(exp)} errors={errs} -> "
        f"{'OK' if good else 'FAIL'}")

    for label, q in (("reachability", 'R{"cost"}min=? [ F "done" ]'),
                     ("cumulative", 'R{"cost"}min=? [ C<=10 ]')):
        prop = f'multi(Pmax=? [ F "success" ], {q})'
        r = w.handle({"id": 5, "op": "pareto", "program": _SELFTEST_MDP,
                      "property": prop, "max_states": 100})
        pts = r.get("points", [])
        good = (r.get("ok") is True and len(pts) == 2
                and all(abs(a - b) <= 1e-6 for a, b in zip(pts[0], [0.7, 1.0]))
                and all(abs(a - b) <= 1e-6 for a, b in zip(pts[1], [0.99, 5.0])))
        ok &= bool(good)
        log(f"pareto ({label}): {r} -> {'OK' if good else 'FAIL'}")

    r = w.handle({"id": 6, "op": "pareto", "program": _SELFTEST_MDP,
                  "property": 'multi(Pmax=? [ F "success" ], R{"cost"}min=? [ F "done" ])',
                  "max_states": 3})
    good = r.get("ok") is False and r.get("kind") == "too_large"
    ok &= good
    log(f"pareto max_states=3: {r} -> {'OK' if good else 'FAIL'}")

    r = w.handle({"id": 7, "op": "check", "key": "t", "constants": {}})
    good = r.get("ok") is False
    ok &= good
    log(f"missing constant: {r} -> {'OK' if good else 'FAIL'}")

    log("SELFTEST " + ("PASSED" if ok else "FAILED"))
    return 0 if ok else 1


def bench(n):
    w = Worker()
    w.handle({"id": 0, "op": "load", "key": "t", "program": _SELFTEST_DTMC,
              "properties": _PROPS})
    w.handle({"id": 0, "op": "check", "key": "t", "constants": {"w_maxRetry_t1": 3}})
    inner = 0.0
    t0 = time.perf_counter()
    for i in range(n):
        r = w.handle({"id": i, "op": "check", "key": "t",
                      "constants": {"w_maxRetry_t1": 1 + i % 5}})
        inner += r["seconds"]
    total = time.perf_counter() - t0
    print(f"{n} checks: mean {total / n * 1e6:.1f} us per request "
          f"(mean reported 'seconds' {inner / n * 1e6:.1f} us)", file=sys.stderr)
    return 0


def main(argv):
    if "--selftest" in argv:
        if _IMPORT_ERROR is not None:
            print("missing_dependency: " + _IMPORT_ERROR, file=sys.stderr)
            return 1
        return selftest()
    if "--bench" in argv:
        i = argv.index("--bench")
        n = int(argv[i + 1]) if i + 1 < len(argv) else 1000
        return bench(n)
    return serve()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
