#!/usr/bin/env bash
# One command that runs the whole test suite: the release build, the ASan+UBSan build, then side by
# side the build without CGAL, the installed package and its examples, and the web tests, then
# short fuzzer runs.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
# Every step is bounded: a ctest test after 10 minutes (CMakePresets.json), a web test after 10
# (scripts/test_web.sh), each background step below after its own limit, so a hang fails its step
# with its output instead of running into CI's limit. Each step prints when it starts.
stage() { echo "== test: $1 [$SECONDS s]"; }
stage "release build's tests"
ctest --preset release -j "$jobs"
stage "ASan+UBSan build's tests"
ctest --preset asan -j "$jobs"
# The three steps below share no files and leave cores idle (CMake configures, installs, links,
# Node and Chromium waiting on each other): the package test and the web tests run in the
# background beside the build without CGAL; their output follows once all three are done.
# beside NAME LIMIT COMMAND...: runs COMMAND in the background, stopped after LIMIT seconds, its
# output kept for `joined NAME`.
declare -A bg_pid bg_log bg_limit
beside() {
  local name=$1 limit=$2
  shift 2
  bg_log[$name]=$(mktemp)
  bg_limit[$name]=$limit
  timeout -k 30 "$limit" "$@" >"${bg_log[$name]}" 2>&1 &
  bg_pid[$name]=$!
}
# joined NAME: waits for it, prints its output, returns its status.
joined() {
  local status=0
  wait "${bg_pid[$1]}" || status=$?
  stage "output of $1"
  cat "${bg_log[$1]}"
  rm -f "${bg_log[$1]}"
  if [ "$status" -eq 124 ] || [ "$status" -eq 137 ]; then
    echo "test: $1 was still running after ${bg_limit[$1]} s and was stopped (its output so far is above)" >&2
  fi
  return "$status"
}
# The package as a consumer sees it: the examples built against an installed prefix, through
# pkg-config and through add_subdirectory, and a core-only consumer that needs no heavy dependency.
stage "package, web and no-CGAL tests, side by side"
beside package 1200 env JOBS="$jobs" scripts/test_package.sh build/release
# The WebAssembly module and its JS API in Node (bit-exact against the CLI and the native library),
# the three.js helpers and the demo in headless Chromium (docs/web.md).
beside web 1200 scripts/test_web.sh
# The licence fence: everything but the CGAL engine configures, builds and passes its tests with
# MESHBITS_WITH_CGAL=OFF and CGAL hidden from find_package (the fracture pipeline on the plane test
# engine among them).
status=0
MESHBITS_JOBS=$jobs timeout -k 30 1800 scripts/test_without_cgal.sh build/nocgal || status=$?
joined package || status=$((status ? status : $?))
joined web || status=$((status ? status : $?))
if [ "$status" -ne 0 ]; then exit "$status"; fi
# Short libFuzzer runs of every decoder and reader (crashes, over-reads, UB, round-trip
# violations): 12 s of one core each, from the seeds meshbits_fuzz_seeds writes from data/ and the
# saved reproducers of fixed crashes in fuzz/regressions/<target>/ (run first, so a regression
# fails at once). One target per core at a time (each is a single process): on the 2-core CI
# machine the six take 36 s instead of 72, each with the same 12 s of one core. A crash leaves its
# input in build/fuzz/artifacts/.
stage "fuzzers"
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
build/fuzz/meshbits_fuzz_seeds data "$corpus/seeds"
mkdir -p build/fuzz/artifacts
# fuzz TARGET: runs one target for 12 s, its output in $corpus/TARGET.log.
fuzz() {
  local target=$1
  local dirs=("$corpus/$target")
  mkdir -p "$corpus/$target"
  if [ -d "$corpus/seeds/$target" ]; then dirs+=("$corpus/seeds/$target"); fi
  if [ -d "fuzz/regressions/$target" ]; then dirs+=("fuzz/regressions/$target"); fi
  "build/fuzz/$target" -max_total_time=12 -max_len=4096 -timeout=10 -print_final_stats=0 \
    -artifact_prefix="build/fuzz/artifacts/$target-" "${dirs[@]}" >"$corpus/$target.log" 2>&1
}
targets=(fuzz_payload fuzz_ao_record fuzz_gltf fuzz_obj fuzz_recipe_json fuzz_fracture_record)
for ((i = 0; i < ${#targets[@]}; i += jobs)); do
  batch=("${targets[@]:i:jobs}")
  pids=()
  for target in "${batch[@]}"; do
    fuzz "$target" &
    pids+=($!)
  done
  failed=0
  for k in "${!batch[@]}"; do
    target=${batch[$k]}
    if wait "${pids[$k]}"; then
      tail -n 1 "$corpus/$target.log"
      echo "$target: no crash in 12 s"
    else
      tail -n 40 "$corpus/$target.log"
      echo "$target: FAILED (input saved in build/fuzz/artifacts/)"
      failed=1
    fi
  done
  if [ "$failed" -ne 0 ]; then exit 1; fi
done
stage "all passed"
