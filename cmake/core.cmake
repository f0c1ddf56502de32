# Header-only core (include/meshbits/core, include/meshbits/ao/ao_record.hpp, the inline half of
# include/meshbits/ao/encode_ao.hpp: decode_ao, plan_ao, encode_ao): standard library only.
add_library(meshbits_core INTERFACE)
add_library(meshbits::core ALIAS meshbits_core)
set_target_properties(meshbits_core PROPERTIES EXPORT_NAME core)
set_property(GLOBAL APPEND PROPERTY MESHBITS_EXPORTED_TARGETS meshbits_core)
target_include_directories(meshbits_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(meshbits_core INTERFACE cxx_std_20)

# Shared test helpers (mesh generators, shared-data lookup, CLI runner): header-only, tests only.
if(MESHBITS_BUILD_TESTS)
  add_library(meshbits_testing INTERFACE)
  target_include_directories(meshbits_testing INTERFACE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(meshbits_testing INTERFACE
    MESHBITS_SHARED_DIR="${MESHBITS_SHARED_DIR}" MESHBITS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  target_link_libraries(meshbits_testing INTERFACE meshbits_core GTest::gtest GTest::gtest_main)

  # meshbits_add_test(NAME SOURCES... [LIBS libs...]): one GoogleTest executable, tests discovered.
  function(meshbits_add_test name)
    cmake_parse_arguments(ARG "UNITY" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE meshbits_testing meshbits_warnings ${ARG_LIBS})
    if(MESHBITS_SANITIZE AND ARG_UNITY)
      # UNITY: in the sanitizer build the program's files compile as one TU, which instantiates
      # gtest's and the core's templates once (core_test: 7 TUs 47 CPU-s, one 17 CPU-s). Only
      # there: in the release build each file keeps its own TU, which ccache shares with the
      # build without CGAL. The files of a UNITY program must not clash in their anonymous
      # namespaces.
      set_target_properties(${name} PROPERTIES UNITY_BUILD ON)
    endif()
    if(MESHBITS_SANITIZE)
      # The sanitizer build compiles the test programs' own files at -O0 (the libraries and the
      # CLI keep the preset's -O1), still fully instrumented: ASan+UBSan code for every gtest
      # assertion made them half of the CI's ASan build; -O0 compiles them in 62% of the CPU
      # time (core_test + redundancy_test: 105 -> 65 CPU-s) for ~2.5x their own run time (6 s).
      target_compile_options(${name} PRIVATE -O0)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()

  # An end-to-end test of the meshbits binary (tests/cli, helpers in tests/testing/cli_run.hpp):
  # built after the binary, which it runs as MESHBITS_CLI, with the glTF validator script.
  # cmake/cli.cmake defines the meshbits target after the module files that call this: the
  # dependency and the generator expression are resolved at generate time.
  function(meshbits_add_cli_test name)
    if(NOT MESHBITS_BUILD_CLI)
      return()
    endif()
    cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
    meshbits_add_test(${name} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS} nlohmann_json::nlohmann_json)
    add_dependencies(${name} meshbits)
    target_compile_definitions(${name} PRIVATE MESHBITS_CLI="$<TARGET_FILE:meshbits>"
      MESHBITS_GLTF_VALIDATOR="${PROJECT_SOURCE_DIR}/tests/validator/validate.mjs")
  endfunction()

  meshbits_add_test(core_test UNITY SOURCES
    tests/core/bitstream_test.cpp tests/core/reservoir_test.cpp tests/core/container_test.cpp
    tests/core/float_rounding_test.cpp tests/core/slot_kernels_test.cpp
    tests/core/records_test.cpp tests/core/inspect_test.cpp)
  # Reed-Solomon and the redundant layout (core/reed_solomon.hpp, core/redundancy.hpp).
  meshbits_add_test(redundancy_test UNITY SOURCES tests/core/redundancy_rs_test.cpp
    tests/core/redundancy_test.cpp)
  # include/meshbits/meshbits.hpp compiles and works with nothing but the header-only core linked.
  meshbits_add_test(meshbits_header_test SOURCES tests/core/meshbits_header_test.cpp)
  # locate() under the 48 signed axis permutations (core/axis_permutation.hpp).
  meshbits_add_test(axis_permutation_test SOURCES tests/core/axis_permutation_test.cpp)
endif()

if(MESHBITS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench_reservoir bench/reservoir_bench.cpp)
  target_link_libraries(bench_reservoir PRIVATE meshbits_core meshbits_warnings benchmark::benchmark)
  add_executable(bench_redundancy bench/redundancy_bench.cpp)
  target_link_libraries(bench_redundancy PRIVATE meshbits_core meshbits_warnings benchmark::benchmark)
endif()

# libFuzzer targets (clang only): configure with -DMESHBITS_BUILD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++.
if(MESHBITS_BUILD_FUZZ)
  # Every target of this build (the libraries the harnesses call into, the seed generator) gets
  # coverage instrumentation and ASan+UBSan: a harness linked with an uninstrumented library would
  # see no coverage inside it and no over-read in it. Third-party shared libraries stay
  # uninstrumented (fuzz_gltf compiles tinygltf's parser into itself: fuzz/tinygltf_impl.cpp).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # A libFuzzer harness with ASan and UBSan, linked with `libs`; warnings as for every target.
  function(meshbits_add_fuzzer name source)
    add_executable(${name} ${source})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE meshbits_warnings ${ARGN})
  endfunction()
  meshbits_add_fuzzer(fuzz_payload fuzz/fuzz_payload.cpp meshbits_core)
  meshbits_add_fuzzer(fuzz_ao_record fuzz/fuzz_ao_record.cpp meshbits_core)
endif()
