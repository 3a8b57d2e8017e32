#!/usr/bin/env bash
# The benchmark table: per-evaluation times of each checker, S4 and end-to-end times, and the exact
# front on generated 10-13-task missions. Prints markdown on stdout. `--quick` skips the generated ones.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(uname -sr); $(date -u +%Y-%m-%d)"
echo
cargo bench --quiet --bench table -- "$@" 2>/dev/null
