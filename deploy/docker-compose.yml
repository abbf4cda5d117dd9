# trgail under docker compose: every role in its own container, talking through a zenoh
# router. No registry is needed: build the images on this machine first, then bring it up:
#
#   bash deploy/images.sh
#   docker-compose -f deploy/docker-compose.yml up        (or: docker compose -f ... up)
#
# The run trains deploy/compose.toml's config; its files (config.toml, metrics.csv,
# checkpoints/, disc/, summary.json, curve.svg, log.mcap) land in ./runs/compose on the host.
# Environment: TRGAIL_STEPS (step budget, default 1000000), TRGAIL_RUNS (host folder for the
# run, default ../runs from this file), TRGAIL_PORT (the router's port on the host, 7447).
# More actors: --scale actor=N (each takes its container's hostname as its id).
# `docker-compose logs -f learner` follows the training. A role that crashes (the router
# too) is restarted (restart: on-failure) and rejoins: the learner and discriminator resume
# from their latest checkpoints (--resume auto). When the learner finishes, every role exits 0
# and `up` returns.
# Endpoints come from the environment (TRGAIL_LISTEN, TRGAIL_CONNECT; TRGAIL_TLS and TRGAIL_ACL
# in secure/docker-compose.yml, which adds mutual TLS and access control on top of this file).

x-role: &role
  image: trgail:latest
  init: true
  restart: on-failure
  environment:
    RUST_LOG: ${RUST_LOG:-info,zenoh=warn}
    TRGAIL_CONNECT: tcp/router:7447
  depends_on:
    router:
      condition: service_healthy
  volumes:
    - ${TRGAIL_RUNS:-../runs}:/runs
    - ./compose.toml:/etc/trgail/run.toml:ro

services:
  router:
    image: trgail:latest
    init: true
    # A crashed router comes back on the same name and port; clients retry it and re-declare
    # what they had (tests/compose.rs kills it mid-run).
    restart: on-failure
    command: ["router", "--run", "compose", "--until-run-ends"]
    environment:
      TRGAIL_LISTEN: tcp/0.0.0.0:7447
    ports: ["${TRGAIL_PORT:-7447}:7447"]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/7447"]
      interval: 1s
      timeout: 2s
      retries: 60

  learner:
    <<: *role
    command: ["learner", "--config", "/etc/trgail/run.toml", "--steps", "${TRGAIL_STEPS:-1000000}",
              "--zenoh-mode", "client", "--run", "compose",
              "--run-dir", "/runs/compose", "--resume", "auto"]

  discriminator:
    <<: *role
    command: ["discriminator", "--config", "/etc/trgail/run.toml", "--steps", "${TRGAIL_STEPS:-1000000}",
              "--zenoh-mode", "client", "--run", "compose",
              "--run-dir", "/runs/compose", "--resume", "auto"]

  expert-stream:
    <<: *role
    command: ["expert-stream", "--config", "/etc/trgail/run.toml",
              "--zenoh-mode", "client", "--run", "compose"]

  recorder:
    <<: *role
    command: ["record", "--out", "/runs/compose/log.mcap", "--learner-timeout", "10",
              "--zenoh-mode", "client", "--run", "compose"]

  actor:
    <<: *role
    deploy: { replicas: 2 }
    entrypoint: ["sh", "-c", "exec trgail actor --config /etc/trgail/run.toml --fragments-per-version 1 --zenoh-mode client --run compose --id actor-$$(hostname)"]
