#!/usr/bin/env bash
# The package as a consumer sees it (README.md, "Use as a library"):
#  1. installs the release build into a temporary prefix and checks what is there;
#  2. builds examples/ against that prefix (find_package) and runs each program, checking its output;
#  3. a core-only consumer of the prefix: find_package(meshbits COMPONENTS core) looks for no
#     other package; a version outside 0.3.x is refused; pkg-config --cflags meshbits-core
#     compiles the two core examples with a plain compiler command;
#  4. builds examples/ again with meshbits added as a subdirectory (only the modules they use) and
#     runs them; a core-only subproject configures with every heavy module off and no find_package.
# Usage: scripts/test_package.sh [BUILD_DIR]   (default build/release, which must be built)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build/release}" && pwd)
jobs=${JOBS:-2}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/meshbits-package.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
cmake_args=(-G Ninja -DCMAKE_BUILD_TYPE=Release)
cxx=(c++)
if command -v ccache >/dev/null; then
  cmake_args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cxx=(ccache c++)
fi

step() { printf '== %s [%ds]\n' "$*" "$SECONDS"; }
fail() {
  echo "test_package: FAILED: $*" >&2
  exit 1
}
# expect FILE PATTERN...: every extended regex must match a line of FILE.
expect() {
  local file=$1
  shift
  for pattern in "$@"; do
    grep -Eq -- "$pattern" "$file" || { cat "$file"; fail "$(basename "$file"): no line matches '$pattern'"; }
  done
}
# The packages meshbits' modules depend on: a core-only consumer must look for none of them.
heavy='TBB|embree|CGAL|TinyGLTF|glm|nlohmann_json|CLI11|GTest|benchmark|Boost|GMP|MPFR'
# no_heavy_find TRACE: fails if the cmake --trace-expand output calls find_package for any of them.
no_heavy_find() {
  if grep -Eo "find_(package|dependency)\((${heavy})\b" "$1" | sort -u | grep .; then
    fail "a core-only consumer looked for the packages above"
  fi
}

# valid_glb FILE: a GLB, and free of errors for the Khronos glTF-Validator when it is installed.
valid_glb() {
  [ "$(head -c 4 "$1")" = glTF ] || fail "$1 is not a GLB"
  if command -v node >/dev/null && [ -d "$root/tests/validator/node_modules" ]; then
    node "$root/tests/validator/validate.mjs" "$1" >"$1.report" || fail "glTF-Validator could not run on $1"
    grep -q '"errors":0,' "$1.report" || { cat "$1.report"; fail "glTF-Validator: errors in $1"; }
  fi
}

# run_examples DIR: runs the programs built in DIR and checks what they print.
run_examples() {
  local dir=$1 out=$1/out
  mkdir -p "$out"
  "$dir/decode_ao" >"$out/decode_ao.txt" || { cat "$out/decode_ao.txt"; fail "decode_ao exited $?"; }
  expect "$out/decode_ao.txt" '^encoded AO into [0-9]+ vertices: 6 bits x [0-9]+ position groups' \
    '^decoded [0-9]+ AO values from the positions alone .*max \|error\| 0\.00[0-7][0-9]* '
  "$dir/embed_extract" >"$out/embed_extract.txt" || { cat "$out/embed_extract.txt"; fail "embed_extract exited $?"; }
  expect "$out/embed_extract.txt" '^embedded 2 records into 4096 vertices' \
    '^located: .provenance. \(text\), .splatmap. \(blob\)$' '^  splatmap +blob +1024 bytes$' \
    'splatmap: 1024 bytes, identical$' "^extract 'heightmap': not-found: " '^embed 1 MiB: does-not-fit: '
  [ -x "$dir/fracture_mesh" ] || return 0
  # A recipe encoded into the loaded mesh first, then decoded from its positions.
  "$dir/fracture_mesh" "$root/data/meshes/sphere.obj" "$root/data/recipes/sphere_plane.json" "$out/sphere.glb" \
    >"$out/fracture_recipe.txt" || { cat "$out/fracture_recipe.txt"; fail "fracture_mesh (recipe) exited $?"; }
  expect "$out/fracture_recipe.txt" '^encoded .*sphere_plane.json: fracture record of [0-9]+ bytes \(1 planes' \
    "^fracture record 'fracture': 2 fragments, .*\((0|[0-9.]+e-(0[6-9]|[1-9][0-9])) relative\)"
  valid_glb "$out/sphere.glb"
  # A mesh file that already carries its record (written by the installed CLI, when built).
  if [ -x "$prefix/bin/meshbits" ]; then
    "$prefix/bin/meshbits" encode-fracture "$root/data/meshes/cube.obj" "$root/data/recipes/cube_crack_flat.json" \
      -o "$out/cube.obj" >/dev/null
    "$dir/fracture_mesh" "$out/cube.obj" "$out/cube.glb" >"$out/fracture_file.txt" ||
      { cat "$out/fracture_file.txt"; fail "fracture_mesh (file) exited $?"; }
    expect "$out/fracture_file.txt" "^fracture record 'fracture': [2-9][0-9]* fragments"
    valid_glb "$out/cube.glb"
  fi
  "$dir/fracture_mesh" "$root/data/meshes/sphere.obj" "$out/none.glb" >/dev/null 2>"$out/fracture_none.txt" &&
    fail "fracture_mesh succeeded on a mesh without a fracture record"
  expect "$out/fracture_none.txt" '^fracture_mesh: error: .*sphere.obj: .*\(no-payload\)$'
  [ ! -e "$out/none.glb" ] || fail "fracture_mesh wrote a file after an error"
}

step "install $build into a temporary prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"
for f in include/meshbits/meshbits.hpp include/meshbits/core/records.hpp include/meshbits/ao/encode_ao.hpp \
  lib/cmake/meshbits/meshbitsConfig.cmake lib/cmake/meshbits/meshbitsConfigVersion.cmake \
  lib/cmake/meshbits/meshbits-core-targets.cmake share/pkgconfig/meshbits-core.pc share/doc/meshbits/LICENSE; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done

step "examples against the prefix (find_package)"
cmake -S "$root/examples" -B "$tmp/installed" "${cmake_args[@]}" -DCMAKE_PREFIX_PATH="$prefix" >"$tmp/installed.log" ||
  { cat "$tmp/installed.log"; fail "configure against the prefix"; }
cmake --build "$tmp/installed" -j "$jobs" >"$tmp/installed-build.log" ||
  { cat "$tmp/installed-build.log"; fail "build against the prefix"; }
run_examples "$tmp/installed"

step "core-only consumer of the prefix, version check, pkg-config"
cmake -S "$root/examples" -B "$tmp/core" "${cmake_args[@]}" -DCMAKE_PREFIX_PATH="$prefix" -DEXAMPLES_FRACTURE=OFF \
  --trace-expand --trace-redirect="$tmp/core.trace" >"$tmp/core.log" || { cat "$tmp/core.log"; fail "core-only configure"; }
no_heavy_find "$tmp/core.trace"
mkdir -p "$tmp/v1"
printf 'cmake_minimum_required(VERSION 3.25)\nproject(v LANGUAGES NONE)\nfind_package(meshbits 0.4 COMPONENTS core)\nif(meshbits_FOUND)\n  message(FATAL_ERROR "0.4 accepted")\nendif()\n' \
  >"$tmp/v1/CMakeLists.txt"
cmake -S "$tmp/v1" -B "$tmp/v1/b" -DCMAKE_PREFIX_PATH="$prefix" >"$tmp/v1.log" 2>&1 ||
  { cat "$tmp/v1.log"; fail "find_package(meshbits 0.4) was not refused"; }
export PKG_CONFIG_PATH=$prefix/share/pkgconfig
cflags=$(pkg-config --cflags meshbits-core)
[ "$(pkg-config --modversion meshbits-core)" = "$(sed -n 's/^Version: //p' "$prefix/share/pkgconfig/meshbits-core.pc")" ]
mkdir -p "$tmp/pc"
pids=()
for example in decode_ao embed_extract; do
  # shellcheck disable=SC2086  # $cflags is a list of flags
  "${cxx[@]}" -O2 $cflags "$root/examples/$example.cpp" -o "$tmp/pc/$example" &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid" || fail "pkg-config build of the core examples ($cflags)"; done
run_examples "$tmp/pc"

step "examples with meshbits as a subdirectory (add_subdirectory)"
# Built with the release preset's flags (Release, warnings as errors): with ccache installed
# (scripts/setup.sh installs it) the subproject's files are the release build's, compiled once.
cmake -S "$root/examples" -B "$tmp/subdir" "${cmake_args[@]}" -DMESHBITS_SOURCE_DIR="$root" \
  -DMESHBITS_WERROR=ON \
  >"$tmp/subdir.log" || { cat "$tmp/subdir.log"; fail "configure with add_subdirectory"; }
cmake --build "$tmp/subdir" -j "$jobs" >"$tmp/subdir-build.log" ||
  { tail -n 40 "$tmp/subdir-build.log"; fail "build with add_subdirectory"; }
run_examples "$tmp/subdir"

step "core-only subproject: every heavy module off, no find_package"
cmake -S "$root/examples" -B "$tmp/subcore" "${cmake_args[@]}" -DMESHBITS_SOURCE_DIR="$root" -DEXAMPLES_FRACTURE=OFF \
  --trace-expand --trace-redirect="$tmp/subcore.trace" >"$tmp/subcore.log" ||
  { cat "$tmp/subcore.log"; fail "core-only configure with add_subdirectory"; }
no_heavy_find "$tmp/subcore.trace"
if grep -Eq 'add_library\(meshbits_(io|ao|fracture|boolean_cgal) ' "$tmp/subcore.trace"; then
  fail "a core-only subproject defined a heavy module"
fi

step "package test passed"
