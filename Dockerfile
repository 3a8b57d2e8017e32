# orchestrate in a container: the binary, Java 17 for ENHSP, and the pinned Python environment, all
# made by the same scripts/setup.sh that CI (.ci/run -> scripts/test.sh) runs.
#   docker build -t orchestrate .
#   docker run --rm orchestrate run --spec specs/vineyard.json

FROM rust:1-bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3.11 python3.11-venv openjdk-17-jre-headless \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /app
COPY . .
RUN bash scripts/setup.sh

FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3.11 openjdk-17-jre-headless \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /app
# The virtual environment keeps its absolute path, so it lands where setup.sh made it.
COPY --from=build /app/.venv /app/.venv
COPY --from=build /app/target/release/orchestrate /app/target/release/orchestrate
COPY specs /app/specs
COPY templates /app/templates
COPY scripts /app/scripts
ENV ORCHESTRATE_PYTHON=/app/.venv/bin/python
ENTRYPOINT ["/app/target/release/orchestrate"]
CMD ["run", "--spec", "specs/vineyard.json"]
