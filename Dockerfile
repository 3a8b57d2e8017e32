# orchestrate in a container: the binary, Java 17 for ENHSP, and the pinned Python environment (made by
# the same scripts/setup.sh that the tests run), as a non-root user, with no compiler in the image.
#
#   docker build -t orchestrate .                 # default: compiles the binary in a Rust stage
#   docker run --rm orchestrate                   # = orchestrate run --spec specs/vineyard.json
#   docker run --rm -e ORCHESTRATE_IMAGE_DIGEST=$(docker image inspect -f '{{.Id}}' orchestrate) \
#       orchestrate reproduce --quick             # the paper's evaluation, quick, stamped with the image
#
# The prebuilt target takes target/release/orchestrate from the build context instead (built first by
# scripts/setup.sh on a bookworm-compatible glibc); CI (scripts/docker-ci.sh) builds it with buildah:
#   docker build --target prebuilt -t orchestrate .
# The base images are build arguments, so a local mirror or a locally made base can stand in.

ARG BASE_IMAGE=debian:bookworm-slim
ARG RUST_IMAGE=rust:1-bookworm

# --- runtime: everything but the binary --------------------------------------------------------------
FROM ${BASE_IMAGE} AS runtime
# The metadata comes first, while the file system is small (each step is cheaper for buildah's vfs).
# The binary embeds the Python drivers and the templates; it finds the interpreter here.
ENV ORCHESTRATE_PYTHON=/opt/orchestrate/.venv/bin/python
ENTRYPOINT ["/usr/local/bin/orchestrate"]
CMD ["run", "--spec", "specs/vineyard.json"]
WORKDIR /app
# The user that runs orchestrate, owner of /app (the default output folder is /app/out/<spec stem>);
# build with --build-arg UID=$(id -u) --build-arg GID=$(id -g) to match the owner of a mounted folder.
ARG UID=1000
ARG GID=1000
# libatomic1: a runtime library that the stormpy wheel links against (not a compiler).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        python3.11 python3.11-venv openjdk-17-jre-headless ca-certificates libatomic1 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb \
 && groupadd --gid "${GID}" orchestrate \
 && useradd --uid "${UID}" --gid "${GID}" --create-home --shell /bin/sh orchestrate \
 && chown orchestrate:orchestrate /app \
 && rm -rf /tmp/hsperfdata_*
# The pinned venv, made by setup.sh (SETUP_SKIP_CARGO=1: no Rust here), owned by root.
# PIP_CERT (optional, build time only): a CA bundle that pip is to trust, for a network whose proxy
# re-signs TLS; CI mounts the host's bundle on /mnt (buildah bud -v). Nothing of it stays in the image.
ARG PIP_CERT
COPY scripts/setup.sh scripts/requirements.txt /opt/orchestrate/scripts/
RUN if [ -n "${PIP_CERT:-}" ]; then export PIP_CERT; else unset PIP_CERT; fi \
 && PIP_NO_CACHE_DIR=1 SETUP_SKIP_CARGO=1 bash /opt/orchestrate/scripts/setup.sh \
 && rm -rf /tmp/hsperfdata_*
COPY specs /app/specs
USER orchestrate

# --- prebuilt: the binary from the build context (CI) ----------------------------------------------
FROM runtime AS prebuilt
COPY target/release/orchestrate /usr/local/bin/orchestrate

# --- build: compile from source (only for the default target) --------------------------------------
FROM ${RUST_IMAGE} AS build
WORKDIR /src
# The commit the binary names (`orchestrate reproduce` stamps its results with it): the build context
# holds no .git, so give it: --build-arg ORCHESTRATE_COMMIT=$(git rev-parse HEAD).
ARG ORCHESTRATE_COMMIT
COPY . .
RUN cargo build --release --locked \
 && install -m 0755 target/release/orchestrate /orchestrate

# --- default target: the runtime with the binary compiled above --------------------------------------
FROM runtime AS source
COPY --from=build /orchestrate /usr/local/bin/orchestrate
