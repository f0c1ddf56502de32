#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install every dependency, then build the release and
# the sanitizer (ASan+UBSan) configurations. Run as root (or with sudo available).
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

export DEBIAN_FRONTEND=noninteractive
as_root apt-get update -qq
as_root apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build pkg-config git ccache \
  libgtest-dev libgmock-dev libbenchmark-dev \
  libglm-dev libtinygltf-dev libstb-dev nlohmann-json3-dev libcli11-dev \
  libembree-dev libtbb-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev clang libclang-rt-14-dev \
  libmeshoptimizer-dev libdraco-dev emscripten node-acorn chromium >/dev/null
# Node.js runs the Khronos glTF-Validator in the tests; keep the machine's own Node if it has one.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  as_root apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
# The validator's npm package and the JS packages of web/ (three.js, manifold-3d, puppeteer-core):
# the downloads wait on the network, not the CPU, so they run while the release build compiles.
npm_log=$(mktemp)
trap 'rm -f "$npm_log"' EXIT
( (cd tests/validator && npm ci --no-audit --no-fund --loglevel=error) &&
  (cd web && npm ci --no-audit --no-fund --loglevel=error) ) >"$npm_log" 2>&1 &
npm_pid=$!
# The WebAssembly module web/dist/meshbits.wasm (docs/web.md "WebAssembly").
scripts/build_wasm.sh

jobs=$(nproc)
for preset in release asan fuzz; do
  start=$SECONDS
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  echo "setup: built $preset in $((SECONDS - start)) s"
  if [ "$preset" = release ]; then
    wait "$npm_pid" || { cat "$npm_log"; echo "setup: npm ci failed" >&2; exit 1; }
    cat "$npm_log"
  fi
done
echo "setup: built build/release, build/asan and build/fuzz"
