#!/usr/bin/env bash
# The benchmark tables, printed as markdown on stdout: per-evaluation times of each checker, S4 and
# end-to-end times, the exact front on generated 10-13-task missions (benches/table.rs), then the
# planners per engine and A3's latency (benches/planners.rs). `--quick` prints the first table's quick
# part only; `--planners` the planners' table only; `--adapt` the time of long adaptation sessions only;
# `--fleet` the fleet missions end to end (S2's plan, its gap and proof, S4, the epsilon front);
# `--decentralised` the latency of decentralised decisions on a 30 x 6 fleet.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -sr); $(date -u +%Y-%m-%d)"
echo
if [ "${1:-}" = "--adapt" ]; then
  # A session of N events (alternating p_succ changes, each decided "none") on the Example 3 run: the
  # time grows with N, not with N^2 (each decision appends its own bytes to adaptation.json).
  cargo build --release --quiet
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  mkdir "$work/input" && cp specs/vineyard.json "$work/input/spec.json" && cp tests/fixtures/example3-plan.json "$work/input/plan.json"
  ./target/release/orchestrate synthesize --run "$work/input" --out "$work/run" --checker native >/dev/null 2>&1
  echo "| events | adapt s |"
  echo "|---:|---:|"
  for n in 2500 5000 10000; do
    python3 -c "import json,sys; json.dump([{'time': t, 'change': 'mission_probability', 'value': 0.9 + 0.01 * (t % 2)} for t in range($n)], sys.stdout)" > "$work/events.json"
    rm -f "$work/run/adaptation.json"
    start=$(date +%s.%N)
    ./target/release/orchestrate adapt --run "$work/run" --events "$work/events.json" >/dev/null 2>&1
    echo "| $n | $(python3 -c "print(f'{$(date +%s.%N) - $start:.2f}')") |"
  done
  # The RQ2 events, five sessions: each decision's latency (adaptation.json), median and range; the
  # planner worker starts with the session, so A3's is its S0-S4 alone.
  echo
  echo "| RQ2 decision | latency ms, median (min-max) of 5 |"
  echo "|---|---:|"
  for i in 1 2 3 4 5; do
    rm -f "$work/run/adaptation.json"
    ./target/release/orchestrate adapt --run "$work/run" --events specs/vineyard-rq2-events.json >/dev/null 2>&1
    cp "$work/run/adaptation.json" "$work/rq2-$i.json"
  done
  python3 - "$work" <<'PY'
import json, statistics, sys
logs = [json.load(open(f"{sys.argv[1]}/rq2-{i}.json"))["decisions"] for i in range(1, 6)]
for k, d in enumerate(logs[0]):
    ms = sorted(log[k]["latency_ms"] for log in logs)
    print(f"| {d['time']:g} {d['decision']} | {statistics.median(ms):.1f} ({ms[0]:.1f}-{ms[-1]:.1f}) |")
PY
  exit 0
fi
if [ "${1:-}" = "--fleet" ]; then
  # Each mission generated with --seed 1 and run as a user runs it (the default planner and checker);
  # wall seconds and the largest resident memory of orchestrate and of the engines' worker.
  cargo build --release --quiet
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  bin=./target/release/orchestrate
  echo "| mission | S2 s | travel | lower bound | gap | proven | S4 s | feasible | run s | peak MB (ours / engines) |"
  echo "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|"
  while read -r tasks agents grid flags; do
    name="$tasks x $agents ${grid} ${flags:-(agents at l1)}"
    # shellcheck disable=SC2086
    $bin generate --tasks "$tasks" --agents "$agents" --grid "$grid" --seed 1 $flags --out "$work/g.json" --force
    /usr/bin/time -f "%e %M" -o "$work/time" "$bin" run --spec "$work/g.json" --out "$work/o" --force >/dev/null 2>"$work/err" || true
    python3 - "$name" "$work" <<'PY'
import json, sys
name, work = sys.argv[1], sys.argv[2]
wall, rss = open(f"{work}/time").read().split()[-2:]
try:
    run = json.load(open(f"{work}/o/run.json"))
except OSError:
    print(f"| {name} | failed: {open(f'{work}/err').read().strip().splitlines()[-1]} |")
    sys.exit()
s2 = run["stages"]["S2"]["planner"]
feasible = sum(s["feasible"] for s in json.load(open(f"{work}/o/pareto.json"))["solutions"])
engines = max(s["engine_peak_kb"] for s in s2["solves"]) / 1024
gap = f"{100 * s2['relative_gap']:.1f}%" if s2["relative_gap"] is not None else "-"
print(f"| {name} | {run['stages']['S2']['seconds']:.2f} | {s2['travel']:g} | {s2['lower_bound']:g} | {gap} | "
      f"{'yes' if s2['proven_optimal'] else 'no'} | {run['stages']['S4']['seconds']:.2f} | {feasible} | {wall} | "
      f"{int(rss) / 1024:.0f} / {engines:.0f} |")
PY
  done <<'MISSIONS'
30 6 3x3 --apart --varied
30 6 3x3 --apart
50 10 5x5 --apart --varied
50 10 5x5 --apart
100 20 8x8 --apart --varied
100 20 8x8 --apart
200 40 12x12 --apart --varied
200 40 12x12 --apart
500 50 20x20
MISSIONS
  echo
  echo "| epsilon front | points | seconds |"
  echo "|---|---:|---:|"
  for m in "30 6 3x3" "50 10 5x5" "100 20 8x8"; do
    set -- $m
    $bin generate --tasks "$1" --agents "$2" --grid "$3" --seed 1 --apart --varied --out "$work/g.json" --force
    $bin run --spec "$work/g.json" --out "$work/o" --force --checker native >/dev/null 2>&1 || true
    $bin synthesize --run "$work/o" --out "$work/e" --force --checker native --search epsilon >/dev/null 2>&1 || true
    python3 -c "import json,sys; q=json.load(open('$work/e/run.json'))['quality']['exact_front']; print('| $1 x $2 $3 --apart --varied |', q.split(': ')[1].split(' points in ')[0], '|', q.split(' points in ')[1].split(' s')[0], '|')"
  done
  echo
  # S2's objectives: the deployed plan's nominal makespan, travel and E[cost], and S2's bound on its
  # objective (the native checker: S2 is what differs).
  echo "| mission | objective | makespan (nominal / worst case) | travel | lower bound | gap | E[cost] | S2 s |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|"
  while read -r tasks agents grid flags; do
    # shellcheck disable=SC2086
    $bin generate --tasks "$tasks" --agents "$agents" --grid "$grid" --seed 1 $flags --out "$work/g.json" --force
    for objective in travel cost makespan; do
      $bin run --spec "$work/g.json" --out "$work/o" --force --checker native --objective "$objective" >/dev/null 2>&1 || true
      python3 - "$tasks x $agents $grid ${flags:-(agents at l1)}" "$objective" "$work" <<'PY'
import json, sys
name, objective, work = sys.argv[1:4]
run = json.load(open(f"{work}/o/run.json"))
pareto = json.load(open(f"{work}/o/pareto.json"))
s2 = run["stages"]["S2"]["planner"]
m = run["makespan"]
gap = f"{s2['relative_gap']:.2f}" if s2["relative_gap"] is not None else "-"
cost = pareto["solutions"][pareto["deployed"]]["expected_cost"]
print(f"| {name} | {objective} | {m['nominal']:g} / {m['worst_case']:g} | {s2['travel']:g} | {s2['lower_bound']:g} | "
      f"{gap} | {cost:.2f} | {run['stages']['S2']['seconds']:.1f} |")
PY
    done
  done <<'MISSIONS'
50 10 5x5
40 8 3x3
40 8 6x6 --apart
30 6 4x4 --apart
MISSIONS
  exit 0
fi
if [ "${1:-}" = "--decentralised" ]; then
  cargo bench --quiet --bench planners -- --decentralised 2>/dev/null
  exit 0
fi
if [ "${1:-}" != "--planners" ]; then
  cargo bench --quiet --bench table -- "$@" 2>/dev/null
fi
if [ "${1:-}" != "--quick" ]; then
  cargo bench --quiet --bench planners 2>/dev/null
fi
