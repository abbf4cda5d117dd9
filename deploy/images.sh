#!/usr/bin/env bash
# Builds the images deploy/docker-compose.yml runs, with no container registry:
#   1. trgail-base:<hash>  a Debian bookworm minbase root filesystem made by debootstrap with
#      the runtime packages listed in deploy/base-packages, put into the engine by
#      `docker import`. <hash> covers that list and the recipe below, so the base is reused
#      until either changes.
#   2. trgail:latest       the base plus the host-built `trgail` binary (stripped), built with
#      the classic builder (DOCKER_BUILDKIT=0): BuildKit looks every FROM image up in a
#      registry even when it exists locally. Rebuilt only when the binary changed.
# Nothing compiles inside a container; host and image are both bookworm (same glibc).
#
#   bash deploy/images.sh                    builds the binary (cargo build --release) first
#   TRGAIL_BIN=PATH bash deploy/images.sh    uses that binary instead
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
suite=bookworm
work="$root/target/images"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }
log() { echo "images: $*" >&2; }
t0=$(date +%s)

log "$(docker version --format 'docker engine {{.Server.Version}} (API {{.Server.APIVersion}}), client {{.Client.Version}}')"
if command -v docker-compose >/dev/null 2>&1; then log "docker-compose $(docker-compose version --short)"; fi
if docker compose version >/dev/null 2>&1; then log "docker compose $(docker compose version --short)"; fi

# 1. The base image.
packages="$(grep -v '^\s*#' "$root/deploy/base-packages" | xargs)"
recipe="suite=$suite variant=minbase packages=$packages slim=docs,man,locales,apt-lists recipe=1"
hash="$(printf '%s' "$recipe" | sha256sum | cut -c1-12)"
base="trgail-base:$suite-$hash"
if docker image inspect "$base" >/dev/null 2>&1; then
  log "base $base is up to date ($packages)"
else
  command -v debootstrap >/dev/null 2>&1 || {
    log "installing debootstrap"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq debootstrap >/dev/null
  }
  # The mirror this machine's apt sources name (deb822 or one-line format).
  mirror="$(grep -hoE '^URIs: *[^ ]+/debian$' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1 | awk '{print $2}')"
  [ -n "$mirror" ] || mirror="$(grep -hoE "^deb +[^ ]+/debian +$suite( |$)" /etc/apt/sources.list 2>/dev/null | head -1 | awk '{print $2}')"
  [ -n "$mirror" ] || mirror=http://deb.debian.org/debian
  rootfs="$work/rootfs"
  as_root rm -rf "$rootfs"
  mkdir -p "$work"
  log "debootstrap $suite (minbase + ${packages// /,}) from $mirror"
  if ! as_root debootstrap --variant=minbase --include="${packages// /,}" "$suite" "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1; then
    tail -20 "$work/debootstrap.log" >&2
    log "debootstrap failed (full log: $work/debootstrap.log)"
    exit 1
  fi
  as_root rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/* \
    "$rootfs"/usr/share/doc "$rootfs"/usr/share/man "$rootfs"/usr/share/locale
  log "importing $base ($(as_root du -sh "$rootfs" | cut -f1))"
  as_root tar -C "$rootfs" -c . | docker import \
    --change 'ENV LANG=C.UTF-8' \
    --change "LABEL trgail.base.recipe=\"$recipe\"" \
    - "$base" >/dev/null
  as_root rm -rf "$rootfs"
fi
docker tag "$base" trgail-base:latest

# 2. The trgail image.
bin="${TRGAIL_BIN:-}"
if [ -z "$bin" ]; then
  log "cargo build --release --bin trgail"
  (cd "$root" && cargo build --release --bin trgail)
  bin="$root/target/release/trgail"
fi
[ -x "$bin" ] || { log "no executable at $bin"; exit 1; }
sum="$(sha256sum "$bin" | cut -c1-16)"
have="$(docker image inspect -f '{{index .Config.Labels "trgail.binary"}} {{index .Config.Labels "trgail.base"}}' trgail:latest 2>/dev/null || true)"
if [ "$have" = "$sum $base" ]; then
  log "trgail:latest is up to date (binary $sum on $base)"
else
  ctx="$work/context"
  rm -rf "$ctx" && mkdir -p "$ctx"
  strip -o "$ctx/trgail" "$bin"
  cp "$root/deploy/Dockerfile" "$ctx/Dockerfile"
  log "building trgail:latest (binary $(du -h "$ctx/trgail" | cut -f1) stripped from $(du -h "$bin" | cut -f1))"
  DOCKER_BUILDKIT=0 docker build -q \
    --build-arg BASE="$base" --label trgail.binary="$sum" --label trgail.base="$base" \
    -t trgail:latest "$ctx" >/dev/null 2>"$work/build.log" || { cat "$work/build.log" >&2; exit 1; }
  rm -rf "$ctx"
fi
log "trgail:latest $(docker image inspect -f '{{.Size}}' trgail:latest | awk '{printf "%.0f MB", $1/1e6}'), base $(docker image inspect -f '{{.Size}}' "$base" | awk '{printf "%.0f MB", $1/1e6}'), $(( $(date +%s) - t0 )) s"
