#!/usr/bin/env bash
# Installs what trgail needs on Debian 12 (idempotent; skips what is present).
#   bash deploy/setup.sh        build/run dependencies: a C compiler, libmujoco-dev 2.2.2,
#                               libzstd-dev and pkg-config
#   bash deploy/setup.sh test   the same, plus Gymnasium's pusher.xml (from the gymnasium
#                               wheel on PyPI) for the model-compatibility test, iproute2 and
#                               debootstrap for the multi-host and compose tests (those also
#                               need a running Docker Engine with compose, checked here)
set -euo pipefail
mode="${1:-run}"
root="$(cd "$(dirname "$0")/.." && pwd)"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
[ -f /usr/include/mujoco/mujoco.h ] || missing+=(libmujoco-dev)
command -v cc >/dev/null 2>&1 || missing+=(build-essential)
# The MCAP log's zstd, linked statically from Debian's library (found by pkg-config).
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
[ -f /usr/include/zstd.h ] || missing+=(libzstd-dev)
if [ "$mode" = test ] && ! command -v ip >/dev/null 2>&1; then
  missing+=(iproute2)  # network namespaces for the multi-host test
fi
if [ "$mode" = test ] && ! command -v debootstrap >/dev/null 2>&1; then
  missing+=(debootstrap)  # the compose test's base image (deploy/images.sh)
fi
if [ "$mode" = test ] && ! python3 -m pip --version >/dev/null 2>&1; then
  missing+=(python3-pip)
fi
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ "$mode" = test ] && ! python3 -c 'import numpy' >/dev/null 2>&1; then
  echo "setup: installing numpy (the export test loads .npz files with it)" >&2
  python3 -m pip install --quiet numpy
fi

if [ "$mode" = test ]; then
  dest="$root/target/third-party/gymnasium"
  if [ ! -f "$dest/pusher.xml" ]; then
    echo "setup: fetching Gymnasium's pusher.xml for the compatibility test" >&2
    tmp="$(mktemp -d)"
    python3 -m pip download --quiet --no-deps --dest "$tmp" gymnasium
    mkdir -p "$dest"
    python3 - "$tmp" "$dest" <<'PY'
import glob, sys, zipfile
wheel = glob.glob(sys.argv[1] + "/gymnasium-*.whl")[0]
with zipfile.ZipFile(wheel) as z:
    data = z.read("gymnasium/envs/mujoco/assets/pusher.xml")
open(sys.argv[2] + "/pusher.xml", "wb").write(data)
print("setup: Gymnasium pusher.xml from", wheel.rsplit("/", 1)[-1], file=sys.stderr)
PY
    rm -rf "$tmp"
  fi
fi

if [ "$mode" = test ]; then
  if ! docker info >/dev/null 2>&1; then
    echo "setup: warning: no Docker Engine answers (docker info): tests/compose.rs will fail" >&2
  elif ! command -v docker-compose >/dev/null 2>&1 && ! docker compose version >/dev/null 2>&1; then
    echo "setup: warning: neither docker-compose nor docker compose found: tests/compose.rs will fail" >&2
  fi
fi
