#!/usr/bin/env bash
# One command that runs the whole test suite: the release build, the ASan+UBSan build, the build
# without CGAL, the installed package and its examples, then short fuzzer runs.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
ctest --preset release -j "$jobs"
ctest --preset asan -j "$jobs"
# The licence fence: everything but the CGAL engine configures, builds and passes its tests with
# MESHBITS_WITH_CGAL=OFF and CGAL hidden from find_package (the fracture pipeline on the plane test
# engine among them).
MESHBITS_JOBS=$jobs scripts/test_without_cgal.sh build/nocgal
# The package as a consumer sees it: the examples built against an installed prefix, through
# pkg-config and through add_subdirectory, and a core-only consumer that needs no heavy dependency.
JOBS=$jobs scripts/test_package.sh build/release
# The WebAssembly module and its JS API in Node (bit-exact against the CLI and the native library),
# the three.js helpers and the demo in headless Chromium (docs/web.md).
scripts/test_web.sh
# Short libFuzzer runs of every decoder and reader (crashes, over-reads, UB, round-trip
# violations): 12 s each, from the seeds meshbits_fuzz_seeds writes from data/ and the saved
# reproducers of fixed crashes in fuzz/regressions/<target>/ (run first, so a regression fails at
# once). A crash leaves its input in build/fuzz/artifacts/.
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
build/fuzz/meshbits_fuzz_seeds data "$corpus/seeds"
mkdir -p build/fuzz/artifacts
for target in fuzz_payload fuzz_ao_record fuzz_gltf fuzz_obj fuzz_recipe_json fuzz_fracture_record; do
  dirs=("$corpus/$target")
  mkdir -p "$corpus/$target"
  [ -d "$corpus/seeds/$target" ] && dirs+=("$corpus/seeds/$target")
  [ -d "fuzz/regressions/$target" ] && dirs+=("fuzz/regressions/$target")
  if ! "build/fuzz/$target" -max_total_time=12 -max_len=4096 -timeout=10 -print_final_stats=0 \
      -artifact_prefix="build/fuzz/artifacts/$target-" "${dirs[@]}" >"$corpus/$target.log" 2>&1; then
    tail -n 40 "$corpus/$target.log"
    echo "$target: FAILED (input saved in build/fuzz/artifacts/)"
    exit 1
  fi
  tail -n 1 "$corpus/$target.log"
  echo "$target: no crash in 12 s"
done
