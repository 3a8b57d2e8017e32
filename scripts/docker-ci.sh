#!/usr/bin/env bash
# CI's Docker check: build the image's runtime (Dockerfile, --target prebuilt: the binary that
# scripts/setup.sh built) with buildah, then inside it run the vineyard (exit 0, pareto.json parseable)
# and one bad spec (an out-of-range probability: exit 2), and the quick reproduction's RQ2 (stamped with
# the commit and the image). scripts/test.sh runs it beside the tests, once they are built.
#
#   bash scripts/docker-ci.sh            # reuses the cached base image and build layers
#   bash scripts/docker-ci.sh --clean    # removes this script's images and storage, then exits
#
# No container registry is needed: the base image (debian:bookworm-slim's stand-in) is made from
# Debian's packages with debootstrap the first time and kept as localhost/debian:bookworm-slim.
# Everything lives under $DOCKER_CI_DIR (default /var/lib/orchestrate-ci): vfs storage, runroot and
# scratch space; nothing outside it is written except by apt (installing buildah/debootstrap).
# Where buildah cannot run (not root, no apt to install it), it prints a SKIPPED line and exits 0.
# Any failure of the build or of the runs exits non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."

START=$SECONDS
DIR="${DOCKER_CI_DIR:-/var/lib/orchestrate-ci}"
BASE="${DOCKER_CI_BASE:-localhost/debian:bookworm-slim}"
IMAGE="localhost/orchestrate:ci"
MIRROR="${DOCKER_CI_MIRROR:-http://deb.debian.org/debian}"
BIN="target/release/orchestrate"

log() { printf 'docker-ci: %s\n' "$*" >&2; }
die() { printf 'docker-ci: FAILED: %s\n' "$*" >&2; exit 1; }
skip() {
    printf '\ndocker-ci: ==================================================================\n' >&2
    printf 'docker-ci: SKIPPED: the Docker image was NOT built or checked: %s\n' "$*" >&2
    printf 'docker-ci: ==================================================================\n\n' >&2
    exit 0
}
elapsed() { printf '%ds' $((SECONDS - START)); }

# --- can buildah run here? ---------------------------------------------------------------------------
[ "$(id -u)" = 0 ] || skip "needs root (buildah --isolation chroot with vfs storage); run as root to check the image"
missing=()
command -v buildah >/dev/null 2>&1 || missing+=(buildah)
command -v debootstrap >/dev/null 2>&1 || missing+=(debootstrap)
if [ ${#missing[@]} -gt 0 ]; then
    command -v apt-get >/dev/null 2>&1 || skip "${missing[*]} missing and no apt-get to install them"
    log "installing ${missing[*]} with apt"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"; } >"${TMPDIR:-/tmp}/docker-ci-apt.log" 2>&1; then
        tail -n 20 "${TMPDIR:-/tmp}/docker-ci-apt.log" >&2
        skip "apt-get could not install ${missing[*]} (log above)"
    fi
fi

mkdir -p "$DIR/storage" "$DIR/run" "$DIR/tmp"
B=(buildah --root "$DIR/storage" --runroot "$DIR/run" --storage-driver vfs)
export TMPDIR="$DIR/tmp"    # buildah's own scratch files (and the bud context copy) stay under $DIR

if [ "${1:-}" = "--clean" ]; then
    "${B[@]}" rm --all >/dev/null 2>&1 || true
    "${B[@]}" rmi --all --force >/dev/null 2>&1 || true
    log "removed this script's containers and images under $DIR/storage"
    exit 0
fi

"${B[@]}" info >/dev/null 2>"$DIR/tmp/info.err" || { cat "$DIR/tmp/info.err" >&2; skip "buildah cannot run here (buildah info failed, above)"; }
log "buildah $(buildah --version | awk '{print $3}'), vfs storage in $DIR/storage"

[ -x "$BIN" ] || die "$BIN not found: scripts/setup.sh builds it (the prebuilt target copies it into the image)"

# Working containers and scratch folders this run makes, removed on exit whatever happens.
CONTAINERS=()
SCRATCH=()
cleanup() {
    local c d
    for c in "${CONTAINERS[@]}"; do "${B[@]}" umount "$c" >/dev/null 2>&1 || true; "${B[@]}" rm "$c" >/dev/null 2>&1 || true; done
    for d in "${SCRATCH[@]}"; do rm -rf --one-file-system "$d"; done
}
trap cleanup EXIT

# --- the base image: made once from Debian's packages, then reused -----------------------------------
if "${B[@]}" inspect --type image "$BASE" >/dev/null 2>&1; then
    log "base image $BASE: cached"
else
    t=$SECONDS
    rootfs="$(mktemp -d "$DIR/tmp/rootfs.XXXXXX")"
    SCRATCH+=("$rootfs")
    log "base image $BASE: debootstrap --variant=minbase bookworm from $MIRROR"
    debootstrap --variant=minbase bookworm "$rootfs" "$MIRROR" >"$DIR/tmp/debootstrap.log" 2>&1 ||
        { tail -n 30 "$DIR/tmp/debootstrap.log" >&2; die "debootstrap failed (log above)"; }
    cat >"$rootfs/etc/apt/sources.list" <<EOF
deb $MIRROR bookworm main
deb $MIRROR bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
    rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
    c="$("${B[@]}" from scratch)"
    CONTAINERS+=("$c")
    mnt="$("${B[@]}" mount "$c")"
    cp -a "$rootfs"/. "$mnt"/
    "${B[@]}" umount "$c" >/dev/null
    "${B[@]}" config --cmd /bin/bash --env PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$c"
    "${B[@]}" commit --quiet "$c" "$BASE" >/dev/null
    log "base image $BASE: made in $((SECONDS - t))s"
fi

# --- the image ---------------------------------------------------------------------------------------
t=$SECONDS
log "building $IMAGE (Dockerfile --target prebuilt, BASE_IMAGE=$BASE)"
# pip in the build trusts the host's CA bundle (a proxy that re-signs TLS is in it): a copy in a folder
# mounted over the image's empty /mnt for the RUN steps only (an existing folder, so no mount point is
# left in the image); the Dockerfile's PIP_CERT argument points pip at it.
CA=()
host_ca="${PIP_CERT:-/etc/ssl/certs/ca-certificates.crt}"
if [ -r "$host_ca" ]; then
    cadir="$(mktemp -d "$DIR/tmp/ca.XXXXXX")"
    SCRATCH+=("$cadir")
    cp "$host_ca" "$cadir/ca-certificates.crt"
    chmod 0755 "$cadir"
    CA=(-v "$cadir:/mnt:ro" --build-arg PIP_CERT=/mnt/ca-certificates.crt)
fi
"${B[@]}" bud --isolation chroot --layers --pull=never --target prebuilt "${CA[@]}" \
    --build-arg BASE_IMAGE="$BASE" -t "$IMAGE" -f Dockerfile . >"$DIR/tmp/bud.log" 2>&1 ||
    { tail -n 40 "$DIR/tmp/bud.log" >&2; die "buildah bud failed (log above)"; }
grep -E '^STEP|^COMMIT|Using cache' "$DIR/tmp/bud.log" | sed 's/^/docker-ci:   /' >&2 || true
log "image built in $((SECONDS - t))s"
# The image this tag replaced (another binary) is dangling now; the cached layers are not.
pruned="$("${B[@]}" rmi --prune 2>/dev/null | wc -l || true)"
[ "$pruned" = 0 ] || log "removed $pruned dangling image(s) of earlier runs"
"${B[@]}" images "$IMAGE" >&2

c="$("${B[@]}" from --pull=never "$IMAGE")"
CONTAINERS+=("$c")
R=("${B[@]}" run --isolation chroot "$c" --)

# --- what the image holds ----------------------------------------------------------------------------
user="$("${R[@]}" id -un)"; uid="$("${R[@]}" id -u)"
[ "$uid" != 0 ] || die "the image runs as root"
log "user: $user (uid $uid); workdir $("${R[@]}" pwd)"
mnt="$("${B[@]}" mount "$c")"
compilers="$(find "$mnt"/usr/bin "$mnt"/usr/local/bin "$mnt"/bin \
    \( -name gcc -o -name 'gcc-[0-9]*' -o -name cc -o -name c++ -o -name 'g++*' -o -name 'clang*' \
       -o -name rustc -o -name cargo -o -name 'x86_64-linux-gnu-gcc*' \) 2>/dev/null || true)"
[ -d "$mnt/usr/lib/gcc" ] && compilers+=" $(find "$mnt/usr/lib/gcc" -name cc1 2>/dev/null)"
leftovers="$(cd "$mnt" && ls -A tmp mnt 2>/dev/null | grep -v ':$' | grep . || true)"
"${B[@]}" umount "$c" >/dev/null
[ -z "$leftovers" ] || die "the build left files in the image's /tmp or /mnt: $leftovers"
[ -z "${compilers// /}" ] || die "a compiler is in the image: ${compilers//$mnt/}"
log "no compiler in the image (gcc, cc, c++, clang, rustc, cargo, cc1: none)"
log "$("${R[@]}" java -version 2>&1 | head -n 1); $("${R[@]}" sh -c '"$ORCHESTRATE_PYTHON" --version') at \$ORCHESTRATE_PYTHON=$("${R[@]}" sh -c 'echo $ORCHESTRATE_PYTHON')"

# The image's own command (ENTRYPOINT + CMD), exactly what `docker run IMAGE` runs.
entry="$("${B[@]}" inspect --type image --format '{{range .OCIv1.Config.Entrypoint}}{{.}} {{end}}' "$IMAGE")"
cmd="$("${B[@]}" inspect --type image --format '{{range .OCIv1.Config.Cmd}}{{.}} {{end}}' "$IMAGE")"
read -r -a ENTRY <<<"$entry"
read -r -a CMD <<<"$cmd"
[ "${CMD[*]}" = "run --spec specs/vineyard.json" ] || die "the image's CMD is '${CMD[*]}', not 'run --spec specs/vineyard.json'"

# --- run 1: the vineyard, the default command --------------------------------------------------------
t=$SECONDS
log "run 1: ${ENTRY[*]} ${CMD[*]}   (inside the image, as $user)"
set +e
"${R[@]}" "${ENTRY[@]}" "${CMD[@]}" >"$DIR/tmp/run1.out" 2>"$DIR/tmp/run1.err"
rc=$?
set -e
sed 's/^/docker-ci:   | /' "$DIR/tmp/run1.out" >&2
log "run 1: exit code $rc in $((SECONDS - t))s"
if [ "$rc" != 0 ]; then tail -n 30 "$DIR/tmp/run1.err" >&2; die "the vineyard run inside the image exited $rc, not 0"; fi
"${R[@]}" sh -c 'ls -l out/vineyard' | sed 's/^/docker-ci:   /' >&2
"${R[@]}" /opt/orchestrate/.venv/bin/python -c '
import json
d = json.load(open("out/vineyard/pareto.json"))
assert d["solutions"], "no solutions"
print("pareto.json: %d solutions, deployed %s, checker %s" % (len(d["solutions"]), d["deployed"], d["checker"]))
' >"$DIR/tmp/check1" 2>&1 || { cat "$DIR/tmp/check1" >&2; die "out/vineyard/pareto.json is missing or not valid JSON"; }
log "run 1: $(cat "$DIR/tmp/check1")"

# --- run 2: a bad spec (probability out of range) must exit 2 ----------------------------------------
bad="$DIR/tmp/bad-probability.json"
SCRATCH+=("$bad")
python3 - specs/vineyard.json "$bad" <<'PYEOF'
import json, sys
d = json.load(open(sys.argv[1]))
d["agents"][1]["tasks"][0]["probability_of_success"] = 1.3
json.dump(d, open(sys.argv[2], "w"), indent=2)
PYEOF
"${B[@]}" copy --quiet --chown "$uid" "$c" "$bad" /app/bad-probability.json >/dev/null
t=$SECONDS
log "run 2: ${ENTRY[*]} run --spec bad-probability.json   (agents[1].tasks[0].probability_of_success = 1.3)"
set +e
"${R[@]}" "${ENTRY[@]}" run --spec bad-probability.json >"$DIR/tmp/run2.out" 2>"$DIR/tmp/run2.err"
rc=$?
set -e
sed 's/^/docker-ci:   | /' "$DIR/tmp/run2.out" "$DIR/tmp/run2.err" >&2
log "run 2: exit code $rc in $((SECONDS - t))s"
[ "$rc" = 2 ] || die "the bad spec exited $rc inside the image, not 2"

# --- run 3: the reproduction from the image (its quickest part), stamped with the commit and image ----
digest="$("${B[@]}" images --no-trunc --format '{{.ID}}' "$IMAGE" | head -n 1)"
t=$SECONDS
log "run 3: ${ENTRY[*]} reproduce --quick --only rq2   (ORCHESTRATE_IMAGE_DIGEST=$digest)"
set +e
"${B[@]}" run --isolation chroot --env "ORCHESTRATE_IMAGE_DIGEST=$digest" "$c" -- \
    "${ENTRY[@]}" reproduce --quick --only rq2 >"$DIR/tmp/run3.out" 2>"$DIR/tmp/run3.err"
rc=$?
set -e
log "run 3: exit code $rc in $((SECONDS - t))s"
if [ "$rc" != 0 ]; then tail -n 30 "$DIR/tmp/run3.err" >&2; die "the reproduction inside the image exited $rc, not 0"; fi
"${R[@]}" /opt/orchestrate/.venv/bin/python - "$(git rev-parse HEAD 2>/dev/null || echo unknown)" "$digest" <<'PYEOF' >"$DIR/tmp/check3" 2>&1 || { cat "$DIR/tmp/check3" >&2; die "results-quick/ inside the image is not the stamped reproduction"; }
import json, sys
p = json.load(open("results-quick/provenance.json"))
assert p["commit"] == sys.argv[1], f"provenance names commit {p['commit']}, the tree is at {sys.argv[1]}"
assert p["image"] == sys.argv[2], f"provenance names image {p['image']}, not {sys.argv[2]}"
assert "| A3 |" in open("results-quick/RQ2.md").read(), "RQ2.md has no A3 decision"
print("provenance: commit %s, image %s, %s" % (p["commit"][:12], p["image"][:19], p["versions"]["stormpy"]))
PYEOF
log "run 3: $(cat "$DIR/tmp/check3")"

log "image size: $("${B[@]}" images --format '{{.Size}}' "$IMAGE")"
log "done in $(elapsed)"
echo "docker-ci: 3 passed, 0 failed"
