# io module: exact glTF 2.0 (.gltf/.glb, via tinygltf) and OBJ reading and byte-preserving writing.
# tinygltf and nlohmann-json stay private (build-time only): the public headers are std-only.
meshbits_find(MESHBITS_WITH_IO TinyGLTF)
meshbits_find(MESHBITS_WITH_IO nlohmann_json 3)
meshbits_find_optional(meshoptimizer "EXT_meshopt_compression inputs")
meshbits_find_optional(draco "KHR_draco_mesh_compression inputs")
if(NOT MESHBITS_WITH_IO)
  return()
endif()

meshbits_add_library(io
  src/io/file.cpp
  src/io/gltf_accessors.cpp
  src/io/gltf_compressed.cpp
  src/io/gltf_derived.cpp
  src/io/gltf_glb.cpp
  src/io/gltf_load.cpp
  src/io/gltf_save.cpp
  src/io/gltf_scene.cpp
  src/io/gltf_uri.cpp
  src/io/obj.cpp
  src/io/json_text.cpp
  src/io/surface.cpp
  src/io/gltf_surface.cpp
  src/io/obj_surface.cpp
  src/io/fragments_write.cpp)
target_link_libraries(meshbits_io
  PUBLIC meshbits_core
  PRIVATE TinyGLTF::TinyGLTF $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> meshbits_warnings)
# Lossless compressed inputs (src/io/gltf_compressed.cpp): EXT/KHR_meshopt_compression with
# meshoptimizer, KHR_draco_mesh_compression with Draco (cmake/dependencies.cmake finds them); both
# private. Without one, files that need it are refused with a message saying so.
if(TARGET meshoptimizer::meshoptimizer)
  target_link_libraries(meshbits_io PRIVATE meshoptimizer::meshoptimizer)
  target_compile_definitions(meshbits_io PRIVATE MESHBITS_HAVE_MESHOPT=1)
endif()
if(TARGET draco::draco)
  target_link_libraries(meshbits_io PRIVATE draco::draco)
  target_compile_definitions(meshbits_io PRIVATE MESHBITS_HAVE_DRACO=1)
endif()
# tinygltf's header pulls in stb and nlohmann: third-party headers come in as SYSTEM (no warnings).
target_include_directories(meshbits_io SYSTEM PRIVATE /usr/include/stb)

if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(io_test
    SOURCES tests/io/io_gltf_test.cpp tests/io/io_obj_test.cpp tests/io/io_file_test.cpp
      tests/io/io_load_options_test.cpp tests/io/io_safety_test.cpp
    LIBS meshbits_io nlohmann_json::nlohmann_json)
  target_include_directories(io_test PRIVATE ${PROJECT_SOURCE_DIR}/src)  # io/json_text.hpp (unit-tested)
  target_compile_definitions(io_test PRIVATE
    MESHBITS_GLTF_VALIDATOR="${PROJECT_SOURCE_DIR}/tests/validator/validate.mjs")
  # Surface attributes, materials and the fragment writer (stb_image_write makes test textures).
  meshbits_add_test(io_surface_test SOURCES tests/io/io_surface_test.cpp
    LIBS meshbits_io nlohmann_json::nlohmann_json)
  target_include_directories(io_surface_test SYSTEM PRIVATE /usr/include/stb)
  target_compile_definitions(io_surface_test PRIVATE
    MESHBITS_GLTF_VALIDATOR="${PROJECT_SOURCE_DIR}/tests/validator/validate.mjs")
  # Lossless compressed inputs and axis-relabelled files (gltf-transform from tests/validator).
  meshbits_add_test(io_compressed_test SOURCES tests/io/io_compressed_test.cpp LIBS meshbits_io)
  target_compile_definitions(io_compressed_test PRIVATE
    MESHBITS_GLTF_VALIDATOR="${PROJECT_SOURCE_DIR}/tests/validator/validate.mjs")
endif()

if(MESHBITS_BUILD_BENCH)
  add_executable(bench_embed bench/embed_bench.cpp)
  target_link_libraries(bench_embed PRIVATE meshbits_io meshbits_warnings benchmark::benchmark)
endif()

# libFuzzer targets for the glTF/GLB and OBJ readers (clang only, like fuzz_payload in
# cmake/core.cmake); seeds from meshbits_fuzz_seeds (cmake/fracture.cmake):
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
