# recipe module: noise graphs, fracture recipes (JSON) and the compact fracture record.
# GLM and nlohmann-json stay private: the public headers are std-only plain structs.
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(meshbits_recipe STATIC
  src/noise.cpp
  src/recipe.cpp
  src/recipe_json.cpp
  src/fracture_record.cpp)
add_library(meshbits::recipe ALIAS meshbits_recipe)
target_link_libraries(meshbits_recipe
  PUBLIC meshbits_core
  PRIVATE meshbits_warnings glm::glm nlohmann_json::nlohmann_json)
# Third-party headers as SYSTEM so -Wconversion/-Werror apply to our code only.
get_target_property(_meshbits_glm_inc glm::glm INTERFACE_INCLUDE_DIRECTORIES)
get_target_property(_meshbits_json_inc nlohmann_json::nlohmann_json INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(meshbits_recipe SYSTEM PRIVATE ${_meshbits_glm_inc} ${_meshbits_json_inc})
set_target_properties(meshbits_recipe PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(recipe_test SOURCES
    tests/noise_test.cpp tests/recipe_test.cpp tests/fracture_record_test.cpp
    LIBS meshbits_recipe)
endif()

# libFuzzer targets for the recipe JSON parser and the fracture record decoder (clang only, like
# fuzz_payload in cmake/core.cmake), and the program that writes every fuzz target's seed corpus
# from data/ (scripts/test.sh runs it before the fuzzers):
#   build/fuzz/meshbits_fuzz_seeds data build/fuzz/seeds
#   build/fuzz/fuzz_recipe_json -max_total_time=30 -max_len=4096 CORPUS_DIR build/fuzz/seeds/fuzz_recipe_json
if(MESHBITS_BUILD_FUZZ)
  meshbits_add_fuzzer(fuzz_recipe_json fuzz/fuzz_recipe_json.cpp meshbits_recipe)
  meshbits_add_fuzzer(fuzz_fracture_record fuzz/fuzz_fracture_record.cpp meshbits_recipe)
  add_executable(meshbits_fuzz_seeds fuzz/fuzz_seeds.cpp)
  target_link_libraries(meshbits_fuzz_seeds PRIVATE meshbits_io meshbits_recipe meshbits_warnings)
endif()
