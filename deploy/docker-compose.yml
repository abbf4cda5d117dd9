# Every role in its own container, talking through a zenoh router.
#   docker compose -f deploy/docker-compose.yml up
# Results land in ./runs (mounted). Scale actors with --scale actor=N
# (each needs a distinct --id: the entrypoint uses the container hostname).
name: trgail
services:
  router:
    build: { context: .., dockerfile: deploy/Dockerfile }
    image: trgail:latest
    command: ["router", "--listen", "tcp/0.0.0.0:7447"]
    ports: ["7447:7447"]
  learner:
    image: trgail:latest
    depends_on: [router]
    command: ["learner", "--zenoh-mode", "client", "--connect", "tcp/router:7447", "--run", "compose",
              "--task", "pusher", "--algo", "trgail", "--trajectories", "1", "--steps", "1000000",
              "--steps-per-update", "4096", "--run-dir", "/runs/compose"]
    volumes: ["../runs:/runs"]
  expert-stream:
    image: trgail:latest
    depends_on: [router]
    command: ["expert-stream", "--zenoh-mode", "client", "--connect", "tcp/router:7447", "--run", "compose",
              "--task", "pusher", "--trajectories", "1"]
  discriminator:
    image: trgail:latest
    depends_on: [router]
    command: ["discriminator", "--zenoh-mode", "client", "--connect", "tcp/router:7447", "--run", "compose",
              "--task", "pusher", "--run-dir", "/runs/compose"]
    volumes: ["../runs:/runs"]
  actor:
    image: trgail:latest
    depends_on: [learner]
    deploy: { replicas: 2 }
    entrypoint: ["sh", "-c", "exec trgail actor --zenoh-mode client --connect tcp/router:7447 --run compose --task pusher --envs 8 --id actor-$$(hostname)"]
