#!/usr/bin/env bash
# Set up the Python side of orchestrate (idempotent; fast no-op on re-run).
#
#   scripts/setup.sh            # venv + pinned packages + cargo build --release
#   SETUP_SKIP_CARGO=1 scripts/setup.sh   # skip the Rust build
#
# Needs python3.11 and Java 17+ (ENHSP runs on the JVM).  Creates .venv in the
# repository root and installs scripts/requirements.txt into it only when the
# installed versions do not already match.  All progress goes to stderr.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
REQ="$ROOT/scripts/requirements.txt"
VENV="$ROOT/.venv"
STAMP="$VENV/.orchestrate-requirements.sha256"

log() { printf 'setup: %s\n' "$*" >&2; }
die() { local code="$1"; shift; printf 'setup: ERROR: %s\n' "$*" >&2; exit "$code"; }

# --- prerequisites ---------------------------------------------------------
PY="${SETUP_PYTHON:-python3.11}"
if ! command -v "$PY" >/dev/null 2>&1 || ! "$PY" -c 'import sys; assert sys.version_info[:2] == (3, 11)' >/dev/null 2>&1; then
    die 2 "python3.11 not found (needed for the pinned stormpy/unified-planning wheels); install Python 3.11 and make 'python3.11' available on PATH"
fi
log "python: $(command -v "$PY") ($("$PY" --version 2>&1))"

if ! command -v java >/dev/null 2>&1; then
    die 2 "java not found; ENHSP needs Java 17+: apt-get install openjdk-17-jre-headless"
fi
JAVA_VERSION_LINE="$(java -version 2>&1 | head -n 1 || true)"
JAVA_VERSION="$(printf '%s\n' "$JAVA_VERSION_LINE" | sed -n 's/.*version "\([^"]*\)".*/\1/p')"
JAVA_MAJOR="${JAVA_VERSION%%.*}"
if [ "$JAVA_MAJOR" = "1" ]; then            # old scheme: 1.8.0_x -> 8
    JAVA_MAJOR="$(printf '%s' "$JAVA_VERSION" | cut -d. -f2)"
fi
JAVA_MAJOR="${JAVA_MAJOR%%[!0-9]*}"
if [ -z "$JAVA_MAJOR" ] || [ "$JAVA_MAJOR" -lt 17 ]; then
    die 2 "Java 17+ required, found: ${JAVA_VERSION_LINE:-unknown}; apt-get install openjdk-17-jre-headless"
fi
log "java: $JAVA_VERSION_LINE"

[ -f "$REQ" ] || die 1 "missing $REQ"

# --- virtual environment ---------------------------------------------------
if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c 'import sys; assert sys.version_info[:2] == (3, 11)' >/dev/null 2>&1; then
    log "venv: $VENV (exists)"
else
    if [ -e "$VENV" ]; then
        log "venv: $VENV is not a Python 3.11 venv; recreating it"
        "$PY" -m venv --clear "$VENV"
    else
        log "venv: creating $VENV"
        "$PY" -m venv "$VENV"
    fi
    rm -f "$STAMP"
fi
VPY="$VENV/bin/python"

req_hash() { { cat "$REQ"; "$VPY" -c 'import sys; print(sys.version)'; } | sha256sum | cut -d' ' -f1; }

# True when every "name==version" pin in requirements.txt is installed.
pins_satisfied() {
    "$VPY" - "$REQ" <<'PYEOF'
import re, sys
from importlib import metadata

def norm(name):
    return re.sub(r"[-_.]+", "-", name).lower()

installed = {norm(d.metadata["Name"]): d.version for d in metadata.distributions()}
ok = True
for line in open(sys.argv[1]):
    line = line.split("#", 1)[0].strip()
    if not line:
        continue
    name, _, version = line.partition("==")
    if installed.get(norm(name.strip())) != version.strip():
        ok = False
sys.exit(0 if ok else 1)
PYEOF
}

WANT="$(req_hash)"
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$WANT" ] && pins_satisfied; then
    log "packages: up to date (stamp matches)"
elif pins_satisfied; then
    log "packages: pinned versions already installed"
    printf '%s\n' "$WANT" > "$STAMP"
else
    log "packages: installing $(tr '\n' ' ' < "$REQ")"
    "$VPY" -m pip install --disable-pip-version-check -r "$REQ" >&2
    pins_satisfied || die 1 "pip finished but the pinned versions are not all installed"
    printf '%s\n' "$WANT" > "$STAMP"
fi

# --- Rust binary -----------------------------------------------------------
if [ "${SETUP_SKIP_CARGO:-0}" = "1" ]; then
    log "cargo: skipped (SETUP_SKIP_CARGO=1)"
else
    command -v cargo >/dev/null 2>&1 || die 2 "cargo not found (install Rust, or set SETUP_SKIP_CARGO=1)"
    log "cargo: building release binary"
    (cd "$ROOT" && cargo build --release) >&2
fi

# --- final check -----------------------------------------------------------
log "verifying imports"
"$VPY" -c "import unified_planning, up_enhsp, stormpy" >&2 \
    || die 1 "import check failed in $VENV"
log "done: $VPY"
