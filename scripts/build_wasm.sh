#!/usr/bin/env bash
# Builds the WebAssembly module web/dist/meshbits.{mjs,wasm} from the C API, the header-only core
# and the fracture record / cutter builders with Debian's Emscripten (docs/web.md "WebAssembly").
# Incremental (make, dependency files): a rebuild after one change recompiles that file only.
#   scripts/build_wasm.sh [--clean]    objects in build/wasm/, the module in web/dist/
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

command -v emcc >/dev/null || { echo "build_wasm: emcc not found (apt-get install emscripten)" >&2; exit 2; }
# Emscripten 3.1.6's JS optimizer (acorn) comes from Debian's node-acorn.
export NODE_PATH=${NODE_PATH:+$NODE_PATH:}/usr/share/nodejs
# Its cache (the system libraries it builds on first use) must be writable: Debian's is under
# /usr/share/emscripten/cache; a user without write access there gets one under build/.
if [ -z "${EM_CACHE:-}" ] && ! [ -w /usr/share/emscripten/cache ]; then export EM_CACHE=$root/build/emcache; fi

if [ "${1:-}" = "--clean" ]; then rm -rf build/wasm web/dist/meshbits.mjs web/dist/meshbits.wasm; fi
# Every function the C API declares is exported (the JS API calls them, web/meshbits.mjs).
exports=$(sed -n 's/^MB_API [^(]*[ *]\(mb_[a-z0-9_]*\)(.*/_\1/p' include/meshbits/meshbits.h | paste -sd,)
start=$SECONDS
make --no-print-directory -s -f web/src/wasm.mk -j "${JOBS:-2}" ROOT="$root" OBJ="$root/build/wasm" \
  DIST="$root/web/dist" EMCC=emcc EMXX=em++ EXPORTS="$exports"
echo "build_wasm: web/dist/meshbits.wasm ($(stat -c %s web/dist/meshbits.wasm) bytes) in $((SECONDS - start)) s"
