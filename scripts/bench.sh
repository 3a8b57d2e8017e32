#!/usr/bin/env bash
# The benchmark tables, printed as markdown on stdout: per-evaluation times of each checker, S4 and
# end-to-end times, the exact front on generated 10-13-task missions (benches/table.rs), then the
# planners per engine and A3's latency (benches/planners.rs). `--quick` prints the first table's quick
# part only; `--planners` the planners' table only.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -sr); $(date -u +%Y-%m-%d)"
echo
if [ "${1:-}" != "--planners" ]; then
  cargo bench --quiet --bench table -- "$@" 2>/dev/null
fi
if [ "${1:-}" != "--quick" ]; then
  cargo bench --quiet --bench planners 2>/dev/null
fi
