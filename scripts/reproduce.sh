#!/usr/bin/env bash
# Reproduces the paper's evaluation into results/RQ1.md, RQ2.md and RQ3.md. `--quick` (CI) runs two
# missions per configuration and two GA runs per model.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >&2
cargo run --quiet --release --example reproduce -- "$@"
