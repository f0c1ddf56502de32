#!/usr/bin/env bash
# The JavaScript / WebAssembly tests (docs/web.md): builds web/dist/meshbits.wasm if its sources
# changed (scripts/build_wasm.sh, incremental) and the native reference of the cutter test, then
# runs `node --test` over every *.test.mjs under web/test/ (the Node tests of the JS API and the
# headless-Chromium tests in web/test/browser/). Needs the release build (build/release/meshbits
# makes the test inputs; MESHBITS_CLI overrides it); tests whose inputs are missing skip, saying why.
#   scripts/test_web.sh [node --test options...]
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/build_wasm.sh

# decode_cutters() of the native library, for web/test/cutters.test.mjs.
native=build/wasm-native/cutters_dump
lib=build/release/libmeshbits_fracture.a
if [ -f "$lib" ]; then
  if [ ! -x "$native" ] || [ "$lib" -nt "$native" ] || [ web/test/native/cutters_dump.cpp -nt "$native" ]; then
    mkdir -p build/wasm-native
    g++ -std=c++20 -O2 -fno-tree-slp-vectorize -Wall -Wextra -Wshadow -Wconversion -Werror -Iinclude -Itests \
      web/test/native/cutters_dump.cpp "$lib" -ltbb -o "$native"
  fi
else
  echo "test_web: $lib not built: the cutter comparison skips" >&2
fi

# Node 20 would run every .mjs of a folder named test (helpers, the static server): name the files.
mapfile -t tests < <(find web/test -name '*.test.mjs' -not -path '*/node_modules/*' | sort)
# A test still running after 10 minutes fails naming itself (the slowest takes ~3 s; a hang must
# not wait for CI's own limit).
start=$SECONDS
node --test --test-timeout=600000 "$@" "${tests[@]}"
echo "test_web: ${#tests[@]} test files passed in $((SECONDS - start)) s"
