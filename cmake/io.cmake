# io module: exact glTF 2.0 (.gltf/.glb, via tinygltf) and OBJ reading and byte-preserving writing.
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(meshbits_io
  src/io_file.cpp
  src/io_gltf.cpp
  src/io_obj.cpp
  src/json_text.cpp)
add_library(meshbits::io ALIAS meshbits_io)
target_link_libraries(meshbits_io
  PUBLIC meshbits_core
  PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json meshbits_warnings)
# tinygltf's header pulls in stb and nlohmann: third-party headers come in as SYSTEM (no warnings).
target_include_directories(meshbits_io SYSTEM PRIVATE /usr/include/stb)
set_target_properties(meshbits_io PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(io_test
    SOURCES tests/io_gltf_test.cpp tests/io_obj_test.cpp tests/io_file_test.cpp tests/io_load_options_test.cpp
      tests/io_safety_test.cpp
    LIBS meshbits_io nlohmann_json::nlohmann_json)
  target_include_directories(io_test PRIVATE ${CMAKE_SOURCE_DIR}/src)  # json_text.hpp (unit-tested)
  target_compile_definitions(io_test PRIVATE
    MESHBITS_GLTF_VALIDATOR="${CMAKE_SOURCE_DIR}/tests/validator/validate.mjs")
endif()

# libFuzzer targets for the glTF/GLB and OBJ readers (clang only, like fuzz_payload in
# cmake/core.cmake); seeds from meshbits_fuzz_seeds (cmake/recipe.cmake):
#   cmake --preset fuzz && cmake --build --preset fuzz
#   build/fuzz/fuzz_gltf -max_total_time=30 -max_len=4096 CORPUS_DIR build/fuzz/seeds/fuzz_gltf
if(MESHBITS_BUILD_FUZZ)
  meshbits_add_fuzzer(fuzz_gltf fuzz/fuzz_gltf.cpp meshbits_io)
  # tinygltf's parser built into the harness, instrumented (fuzz/tinygltf_impl.cpp).
  find_library(MESHBITS_STB_LIBRARY stb REQUIRED)
  target_sources(fuzz_gltf PRIVATE fuzz/tinygltf_impl.cpp)
  target_include_directories(fuzz_gltf SYSTEM PRIVATE /usr/include/stb /usr/include/nlohmann)
  target_link_libraries(fuzz_gltf PRIVATE ${MESHBITS_STB_LIBRARY})
  meshbits_add_fuzzer(fuzz_obj fuzz/fuzz_obj.cpp meshbits_io)
endif()
