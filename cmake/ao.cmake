# ao module: per-vertex ambient occlusion baked with Embree 3 (+ TBB), issue 3.
# Public header include/meshbits/ao.hpp is standard-library only; Embree and TBB stay PRIVATE.
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)

add_library(meshbits_ao src/ao_embree.cpp)
add_library(meshbits::ao ALIAS meshbits_ao)
target_link_libraries(meshbits_ao PUBLIC meshbits_core PRIVATE embree TBB::tbb meshbits_warnings)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # Lets the per-ray direction loop (AoHemisphereSampler::directions) vectorize. Results stay
  # bit-identical to scalar code elsewhere: no reassociation or contraction, only errno and
  # trap semantics dropped (ao_test's FastPath test compares against a scalar TU).
  target_compile_options(meshbits_ao PRIVATE -fno-math-errno -fno-trapping-math)
endif()

if(MESHBITS_BUILD_TESTS)
  # The test traces a scalar reference loop with Embree directly (rtcOccluded1), hence embree.
  meshbits_add_test(ao_test SOURCES tests/ao_test.cpp LIBS meshbits_ao embree)
endif()

if(MESHBITS_BUILD_BENCH)
  add_executable(bench_ao bench/ao_bench.cpp)
  target_link_libraries(bench_ao PRIVATE meshbits_ao meshbits_warnings embree TBB::tbb
                        benchmark::benchmark)
  target_compile_definitions(bench_ao PRIVATE MESHBITS_SHARED_DIR="${MESHBITS_SHARED_DIR}")
  # BM_EncodeAoCommand runs the meshbits binary (cmake/cli.cmake) and reads its --json report.
  find_package(nlohmann_json 3 REQUIRED)
  target_link_libraries(bench_ao PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(bench_ao PRIVATE MESHBITS_CLI="$<TARGET_FILE:meshbits>")
  add_dependencies(bench_ao meshbits)
endif()

# The AO record (include/meshbits/ao_record.hpp, header-only core) and its end-to-end CLI tests
# (encode-ao, decode: tests/cli/ao_cli_test.cpp runs the real meshbits binary, defined in
# cmake/cli.cmake; the target is resolved at generate time).
if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(ao_record_test SOURCES tests/ao_record_test.cpp LIBS meshbits_ao)

  find_package(nlohmann_json 3 REQUIRED)
  meshbits_add_cli_test(ao_cli_test SOURCES tests/cli/ao_cli_test.cpp LIBS meshbits_ao meshbits_io)
endif()

# libFuzzer target for the AO record decoder (clang only, like fuzz_payload in cmake/core.cmake):
#   cmake --preset fuzz && cmake --build build/fuzz --target fuzz_ao_record
#   build/fuzz/fuzz_ao_record -max_total_time=30 -max_len=4096
if(MESHBITS_BUILD_FUZZ)
  meshbits_add_fuzzer(fuzz_ao_record fuzz/fuzz_ao_record.cpp meshbits_core)
endif()
