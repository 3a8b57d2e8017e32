#!/usr/bin/env bash
# Reproduces the paper's evaluation into results/RQ1.md, RQ2.md and RQ3.md. `--quick` (CI) runs fewer
# missions and GA runs and writes to target/reproduce-quick/ instead, leaving the committed tables alone.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
cargo run --quiet --release --example reproduce -- "$@"
