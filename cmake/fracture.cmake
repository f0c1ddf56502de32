# fracture module: noise graphs, fracture recipes (JSON), the compact fracture record, recipe
# cutters, marching cubes, and the fragment pipeline on the boolean interface
# (include/meshbits/fracture/boolean.hpp). GLM and nlohmann-json are build-time only (private,
# header-only); the public headers are std-only plain structs.
#
# The CGAL boolean engine is a separate target, meshbits::boolean_cgal (MESHBITS_WITH_CGAL): it is
# the only code that includes CGAL, and the only target under GPL-3.0-or-later (README, "Licence").
meshbits_find(MESHBITS_WITH_FRACTURE glm)
meshbits_find(MESHBITS_WITH_FRACTURE nlohmann_json 3)
meshbits_find(MESHBITS_WITH_FRACTURE TBB)
if(NOT MESHBITS_WITH_FRACTURE)
  set(MESHBITS_WITH_CGAL OFF)
  return()
endif()
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
meshbits_find(MESHBITS_WITH_CGAL CGAL 5.5)

# meshbits_fracture: everything but the boolean engine, which fracture() takes as a BooleanEngine
# (boolean.hpp). It links no CGAL, in the build tree or installed.
meshbits_add_library(fracture
  src/fracture/noise.cpp
  src/fracture/recipe.cpp
  src/fracture/recipe_json.cpp
  src/fracture/fracture_record.cpp
  src/fracture/fracture_recipe.cpp
  src/fracture/cutter_mesh.cpp
  src/fracture/marching_cubes.cpp
  src/fracture/solid_check.cpp
  src/fracture/proper_pairs.cpp
  src/fracture/fragments.cpp
  src/fracture/fracture_job.cpp
  src/fracture/fracture_surface.cpp
  src/fracture/prepare_mesh.cpp
  src/fracture/repair_solid.cpp
  src/fracture/encode_fracture.cpp
  src/fracture/fragment_attributes.cpp)
target_link_libraries(meshbits_fracture
  PUBLIC meshbits_core
  PRIVATE meshbits_warnings TBB::tbb $<BUILD_INTERFACE:glm::glm>
          $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# Third-party headers as SYSTEM so -Wconversion/-Werror apply to our code only.
get_target_property(_meshbits_glm_inc glm::glm INTERFACE_INCLUDE_DIRECTORIES)
get_target_property(_meshbits_json_inc nlohmann_json::nlohmann_json INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(meshbits_fracture SYSTEM PRIVATE ${_meshbits_glm_inc} ${_meshbits_json_inc})

# meshbits_boolean_cgal: cgal_boolean_engine() (boolean_cgal.hpp). CGAL is PRIVATE: no CGAL type
# is in a public header. The static library still needs CGAL's link dependencies (GMP, MPFR) in
# the consumer's link, so the installed package looks for CGAL for this component.
if(MESHBITS_WITH_CGAL)
  meshbits_add_library(boolean_cgal src/fracture/copyleft/boolean_cgal.cpp)
  target_link_libraries(meshbits_boolean_cgal PUBLIC meshbits_fracture
                        PRIVATE meshbits_warnings CGAL::CGAL TBB::tbb)  # TBB: split_self_intersections.hpp
  # GCC 12 reports -Wmaybe-uninitialized false positives inside CGAL/STL templates instantiated in
  # this TU under the sanitizer build; CGAL's headers are not ours to change.
  set(_meshbits_cgal_options -Wno-maybe-uninitialized)
  if(MESHBITS_SANITIZE)
    # This TU is CGAL's templates around ~300 lines of ours: in the sanitizer build it keeps ASan
    # (every access of its own, and the inline functions of our headers it may supply to the
    # link, stay checked) but not UBSan, which was 40% of its compile time (116 -> 69 CPU-s) and
    # 22% of the CGAL tests' run time (fracture_test 16.7 -> 13.0 CPU-s). Every other TU keeps
    # both sanitizers.
    list(APPEND _meshbits_cgal_options -fno-sanitize=undefined)
  endif()
  set_source_files_properties(src/fracture/copyleft/boolean_cgal.cpp PROPERTIES
    COMPILE_OPTIONS "${_meshbits_cgal_options}")
endif()

# Writes the small generated meshes committed in data/meshes/ (run from the source root).
if(PROJECT_IS_TOP_LEVEL)
  add_executable(meshbits_generate_meshes tools/generate_meshes.cpp)
  target_link_libraries(meshbits_generate_meshes PRIVATE meshbits_core meshbits_warnings)
  target_include_directories(meshbits_generate_meshes PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()

if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(recipe_test UNITY SOURCES
    tests/fracture/noise_test.cpp tests/fracture/recipe_test.cpp tests/fracture/fracture_record_test.cpp
    LIBS meshbits_fracture)
  # The fragment pipeline through the BooleanEngine interface, on the limited test engine of
  # tests/testing/plane_boolean_engine.hpp: runs with and without CGAL (with it, the same recipes
  # are also cut by cgal_boolean_engine() and compared).
  meshbits_add_test(fracture_pipeline_test SOURCES tests/fracture/fracture_pipeline_test.cpp
    LIBS meshbits_fracture)
  if(MESHBITS_WITH_CGAL)
    target_link_libraries(fracture_pipeline_test PRIVATE meshbits_boolean_cgal)
    target_compile_definitions(fracture_pipeline_test PRIVATE MESHBITS_TEST_WITH_CGAL=1)
  endif()
  if(MESHBITS_WITH_CGAL)
    meshbits_add_test(fracture_test SOURCES tests/fracture/fracture_test.cpp LIBS meshbits_boolean_cgal)
    # The use-case API (encode_fracture.hpp) on generated meshes, with the CGAL engine.
    meshbits_add_test(encode_fracture_test SOURCES tests/fracture/encode_fracture_test.cpp
      LIBS meshbits_boolean_cgal)
    # The input surface's attributes and materials on the fragments (issue 9 section 1).
    meshbits_add_test(fragment_attributes_test SOURCES tests/fracture/fragment_attributes_test.cpp
      LIBS meshbits_boolean_cgal)
    # Cutters cropped per piece (same fragments as uncropped) and the job API (cancel, poll, stream).
    meshbits_add_test(fracture_job_test SOURCES tests/fracture/fracture_job_test.cpp
      LIBS meshbits_boolean_cgal)
    if(MESHBITS_WITH_IO)
      # Recipe -> record in the mesh -> recipe -> cutters -> fragments, in the library.
      meshbits_add_test(fracture_int_test SOURCES tests/fracture/fracture_int_test.cpp
        LIBS meshbits_boolean_cgal meshbits_io)
      # Duplicate triangles, overlapping closed parts, surface mode (issue 9, section 4).
      meshbits_add_test(real_world_test SOURCES tests/fracture/real_world_test.cpp
        LIBS meshbits_boolean_cgal meshbits_io)
      # The same through the meshbits binary (encode-fracture, fracture), on data/ and ../shared.
      meshbits_add_cli_test(fracture_cli_test SOURCES tests/cli/fracture_cli_test.cpp
        LIBS meshbits_boolean_cgal meshbits_io)
      if(TARGET fracture_cli_test)  # stb_image_write for the textured-spot test's texture
        target_include_directories(fracture_cli_test SYSTEM PRIVATE /usr/include/stb)
      endif()
    endif()
  endif()
endif()

if(MESHBITS_BUILD_BENCH AND MESHBITS_WITH_CGAL)
  add_executable(bench_fracture bench/fracture_bench.cpp)
  # tests/ for the generators; src/fracture/copyleft for the private raw_corefine.hpp baseline.
  target_include_directories(bench_fracture PRIVATE ${PROJECT_SOURCE_DIR}/tests
                             ${PROJECT_SOURCE_DIR}/src/fracture/copyleft)
  target_compile_definitions(bench_fracture PRIVATE MESHBITS_SHARED_DIR="${MESHBITS_SHARED_DIR}"
    MESHBITS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  target_link_libraries(bench_fracture PRIVATE meshbits_boolean_cgal meshbits_warnings benchmark::benchmark)
  # The attribute step of decode_fracture() against the booleans (fragment_attributes.hpp).
  add_executable(bench_fragment_attributes bench/fragment_attributes_bench.cpp)
  target_include_directories(bench_fragment_attributes PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(bench_fragment_attributes PRIVATE
    MESHBITS_SHARED_DIR="${MESHBITS_SHARED_DIR}" MESHBITS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  target_link_libraries(bench_fragment_attributes PRIVATE meshbits_boolean_cgal meshbits_warnings
    benchmark::benchmark)
endif()

# libFuzzer targets for the recipe JSON parser and the fracture record decoder (clang only, like
# fuzz_payload in cmake/core.cmake), and the program that writes every fuzz target's seed corpus
# from data/ (scripts/test.sh runs it before the fuzzers):
#   build/fuzz/meshbits_fuzz_seeds data build/fuzz/seeds
#   build/fuzz/fuzz_recipe_json -max_total_time=30 -max_len=4096 CORPUS_DIR build/fuzz/seeds/fuzz_recipe_json
if(MESHBITS_BUILD_FUZZ)
  meshbits_add_fuzzer(fuzz_recipe_json fuzz/fuzz_recipe_json.cpp meshbits_fracture)
  meshbits_add_fuzzer(fuzz_fracture_record fuzz/fuzz_fracture_record.cpp meshbits_fracture)
  add_executable(meshbits_fuzz_seeds fuzz/fuzz_seeds.cpp)
  target_link_libraries(meshbits_fuzz_seeds PRIVATE meshbits_io meshbits_fracture meshbits_warnings)
  target_include_directories(meshbits_fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
