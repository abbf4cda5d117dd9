# trgail: one image for every role (learner, actor, router, ...).
# Build from the repository root:  docker build -f deploy/Dockerfile -t trgail .
FROM rust:1-bookworm AS build
RUN apt-get update -qq && apt-get install -y -qq libmujoco-dev >/dev/null && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cargo build --release --bin trgail

FROM debian:bookworm-slim
RUN apt-get update -qq && apt-get install -y -qq libmujoco2.2.2 ca-certificates >/dev/null && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/trgail /usr/local/bin/trgail
COPY --from=build /src/data /opt/trgail/data
WORKDIR /opt/trgail
ENTRYPOINT ["trgail"]
