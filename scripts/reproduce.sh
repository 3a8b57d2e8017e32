#!/usr/bin/env bash
# The paper's evaluation: `orchestrate reproduce` after setup (which builds the binary). Without flags it
# writes results/ (one to two hours on 2 cores); `--quick` (CI) runs a few missions and runs and writes
# results-quick/ (ignored by git), leaving the committed results alone. Other flags go to the command.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
exec ./target/release/orchestrate reproduce "$@"
