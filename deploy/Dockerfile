# The trgail image: the local base (deploy/images.sh makes it with debootstrap + docker import)
# and the host-built binary. Built by deploy/images.sh with the classic builder from a context
# holding only the stripped binary; nothing is pulled and nothing compiles here.
ARG BASE=trgail-base:latest
FROM ${BASE}
COPY trgail /usr/local/bin/trgail
WORKDIR /runs
ENTRYPOINT ["trgail"]
