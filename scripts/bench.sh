#!/usr/bin/env bash
# The benchmark tables, printed as markdown on stdout: per-evaluation times of each checker, S4 and
# end-to-end times, the exact front on generated 10-13-task missions (benches/table.rs), then the
# planners per engine and A3's latency (benches/planners.rs). `--quick` prints the first table's quick
# part only; `--planners` the planners' table only; `--adapt` the time of long adaptation sessions only.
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
  exit 0
fi
if [ "${1:-}" != "--planners" ]; then
  cargo bench --quiet --bench table -- "$@" 2>/dev/null
fi
if [ "${1:-}" != "--quick" ]; then
  cargo bench --quiet --bench planners 2>/dev/null
fi
