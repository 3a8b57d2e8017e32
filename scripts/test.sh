#!/usr/bin/env bash
# The whole test suite: the environment (idempotent), every Rust test against the real ENHSP and Storm,
# and the quick reproduction of the paper's tables. CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
# The report test renders report.html in headless Chromium; install it where apt can (CI runs as root).
if ! command -v chromium >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "test: installing chromium for the report test" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 ||
        echo "test: chromium could not be installed; the browser check will be skipped" >&2
fi
cargo test --release
if [ -f scripts/reproduce.sh ]; then
    bash scripts/reproduce.sh --quick
fi
bash scripts/docker-ci.sh  # the Docker image built and run inside it (a loud SKIPPED line where buildah cannot run)
