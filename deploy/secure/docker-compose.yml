# Mutual TLS and access control on top of deploy/docker-compose.yml: the same run, with every
# link encrypted and authenticated and the router enforcing acl.json5 (only the learner may
# publish policy snapshots, only the discriminator discriminator snapshots, ...).
#
#   bash deploy/images.sh
#   docker-compose -f deploy/docker-compose.yml -f deploy/secure/docker-compose.yml up
#
# A one-shot `certs` service makes the CA and the role certificates (`trgail certs`) in
# ${TRGAIL_RUNS}/certs the first time (a complete set there is kept); every role then presents
# its own certificate (TRGAIL_TLS) on tls/ endpoints. The router listens on TLS only.
# Relative paths are from deploy/ (the first file's folder).

x-tls: &tls
  environment:
    TRGAIL_TLS: /certs
    TRGAIL_CONNECT: tls/router:7447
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
      TRGAIL_LISTEN: tls/0.0.0.0:7447
      TRGAIL_ACL: /etc/trgail/acl.json5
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
