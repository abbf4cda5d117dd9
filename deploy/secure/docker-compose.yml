# Mutual TLS and access control on top of deploy/docker-compose.yml: the same run, with every
# link encrypted and authenticated and the router enforcing acl.json5 (only the learner may
# publish policy snapshots, only the discriminator discriminator snapshots, ...).
#
#   bash deploy/images.sh
#   docker-compose -f deploy/docker-compose.yml -f deploy/secure/docker-compose.yml up
#
# A one-shot `certs` service makes the CA and the role certificates (`trgail certs`) in
# ${TRGAIL_RUNS}/certs the first time (a complete set there is kept); every role then presents
# its own certificate (TRGAIL_TLS) on quic/ endpoints (TLS 1.3 over QUIC, UDP). The router
# listens on QUIC only. Not tls/ (TLS over TCP): zenoh 1.10's TLS link uses one rustls
# connection from two tasks at once (eclipse-zenoh/zenoh#2557) and a router under this run's
# traffic aborted with a corrupted allocation size; `trgail` refuses tls/ with --tls.
# Relative paths are from deploy/ (the first file's folder).

x-tls: &tls
  environment:
    TRGAIL_TLS: /certs
    TRGAIL_CONNECT: quic/router:7447
  volumes:
    - ${TRGAIL_RUNS:-../runs}/certs:/certs:ro
  depends_on:
    certs:
      condition: service_completed_successfully

services:
  certs:
    image: trgail:latest
    command: ["certs", "--out", "/certs"]
    volumes:
      - ${TRGAIL_RUNS:-../runs}/certs:/certs

  router:
    environment:
      TRGAIL_TLS: /certs
      TRGAIL_LISTEN: quic/0.0.0.0:7447
      TRGAIL_ACL: /etc/trgail/acl.json5
    ports: ["${TRGAIL_PORT:-7447}:7447/udp"]
    # Healthy once the QUIC listener's UDP socket is bound (port 7447 = 0x1D17 in
    # /proc/net/udp*); a TCP probe has nothing to reach on a QUIC router.
    healthcheck:
      test: ["CMD", "grep", "-qi", ":1D17 ", "/proc/net/udp", "/proc/net/udp6"]
      interval: 1s
      timeout: 2s
      retries: 60
    volumes:
      - ${TRGAIL_RUNS:-../runs}/certs:/certs:ro
      - ./secure/acl.json5:/etc/trgail/acl.json5:ro
    depends_on:
      certs:
        condition: service_completed_successfully

  learner: *tls
  discriminator: *tls
  expert-stream: *tls
  recorder: *tls
  actor: *tls
