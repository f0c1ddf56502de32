#!/usr/bin/env bash
# Builds and tests meshbits without CGAL (issue 8, "A licence fence"): MESHBITS_WITH_CGAL=OFF and
# CGAL hidden from find_package, so this configures on a machine without CGAL. Builds only the
# test programs (and the libraries they link), runs every test registered without CGAL (the
# fracture pipeline on the plane test engine of tests/testing/plane_boolean_engine.hpp among them),
# and fails if any object of the build included a CGAL header.
# Usage: scripts/test_without_cgal.sh [build dir, default build/nocgal]; MESHBITS_JOBS (default 2),
# MESHBITS_NOCGAL_ALL_TESTS=1 (also the slow io/ao tests, see below).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/nocgal}
jobs=${MESHBITS_JOBS:-2}
start=$(date +%s)
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake --preset release -B "$build" --no-warn-unused-cli "${launcher[@]}" \
  -DCMAKE_BUILD_TYPE=Release -DMESHBITS_WERROR=ON \
  -DMESHBITS_WITH_CGAL=OFF -DCMAKE_DISABLE_FIND_PACKAGE_CGAL=ON -DMESHBITS_BUILD_BENCH=OFF >/dev/null
# The test executables: every program registered with gtest_discover_tests (its link step also
# writes <name>[1]_tests.cmake). The preset's generator is Ninja.
mapfile -t tests < <(ninja -C "$build" -t targets all |
  sed -n 's/^\([A-Za-z0-9_]*\)\[1\]_tests\.cmake: .*/\1/p' | sort -u)
# Plus the programs registered with a plain add_test() (the C API tests): the executable targets
# whose names are also test names.
mapfile -t plain < <(comm -12 \
  <(ninja -C "$build" -t targets all | sed -n 's/^\([A-Za-z0-9_]*\): C[A-Z]*_EXECUTABLE_LINKER__.*/\1/p' | sort -u) \
  <(ctest --test-dir "$build" -N 2>/dev/null | sed -n 's/^ *Test *#[0-9]*: \([A-Za-z0-9_]*\)$/\1/p' | sort -u))
tests+=("${plain[@]}")
if [ "${#tests[@]}" -eq 0 ]; then
  echo "test_without_cgal: no test targets found in $build" >&2
  exit 1
fi
echo "test_without_cgal: building ${tests[*]}"
cmake --build "$build" -j "$jobs" --target "${tests[@]}"
if ninja -C "$build" -t deps 2>/dev/null | grep -q '/CGAL/'; then
  echo "test_without_cgal: an object of the build includes CGAL headers:" >&2
  ninja -C "$build" -t deps | grep -B50 '/CGAL/' | grep -m5 '\.o: ' >&2
  exit 1
fi
# The four slowest tests (20-45 s each: AO convergence bakes with Embree, glTF validator runs) are
# io and ao tests, which link nothing of fracture and are byte for byte the same as in the
# release suite (scripts/test.sh): skipped here to stay within the CI budget, unless
# MESHBITS_NOCGAL_ALL_TESTS=1.
skip=()
if [ "${MESHBITS_NOCGAL_ALL_TESTS:-0}" != 1 ]; then
  skip=(-E '^(Convergence\.(Bunny|Armadillo)WithinBoundsOfReference|GltfShared\.ValidatorReportsNoNewIssueAfterSave|GltfDerived\.VertexColorsOnSharedSamplesValidate)$')
fi
ctest --test-dir "$build" -j "$jobs" --output-on-failure "${skip[@]}"
echo "test_without_cgal: passed in $(($(date +%s) - start)) s"
