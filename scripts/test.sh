#!/usr/bin/env bash
# The whole test suite: the environment (idempotent), every Rust test against the real ENHSP and Storm,
# the quick reproduction of the paper's tables and the Docker image's check. CI runs exactly this
# (.ci/run); docs/testing.md says what runs where.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
# The report test renders report.html in headless Chromium, the editor's drives it with chromedriver;
# install them where apt can (CI runs as root). Without them those tests fail (ORCHESTRATE_SKIP_BROWSER=1
# makes them skip, saying so): CI does not set it, so a CI machine that cannot get chromium fails
# instead of passing a check it did not make.
if ! { command -v chromium && command -v chromedriver; } >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "test: installing chromium and chromium-driver for the browser tests" >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver) >/dev/null 2>&1 ||
        echo "test: chromium could not be installed; the browser test will fail (ORCHESTRATE_SKIP_BROWSER=1 skips it)" >&2
fi
# The core has no effects: clippy refuses the standard library's by name (crates/core/clippy.toml).
cargo clippy --release --quiet -p orchestrate-core --all-targets -- -D clippy::disallowed_methods -D clippy::disallowed_types
# Every test binary built first: the build may replace target/release/orchestrate, which the image's
# check copies into the image.
cargo test --release --workspace --no-run
# The image's check builds and runs the image while the tests run (it mostly waits on apt and
# buildah), at most 30 minutes; its output is shown at the end, and its failure fails the suite. In a
# process group of its own, so that a failing step below ends it with all its processes (and shows
# what it had printed).
docker_log=$(mktemp)
setsid timeout 1800 bash scripts/docker-ci.sh >"$docker_log" 2>&1 &
docker_pid=$!
trap 'kill -- -"$docker_pid" 2>/dev/null && tail -n 20 "$docker_log" >&2; rm -f "$docker_log"' EXIT
# Every test of every crate, the heavy ones too (#[ignore = "heavy: ..."], which a plain `cargo test`
# leaves out). cargo-nextest, where the machine has it, runs the tests of all binaries side by side
# (cargo test runs one binary after another, each waiting on its slowest test); the crates have no
# doctests, which nextest would not run.
if cargo nextest --version >/dev/null 2>&1; then
    cargo nextest run --release --workspace --run-ignored all --no-fail-fast
else
    cargo test --release --workspace -- --include-ignored
fi
bash scripts/reproduce.sh --quick
docker_rc=0
wait "$docker_pid" || docker_rc=$?
cat "$docker_log" >&2
exit "$docker_rc"
