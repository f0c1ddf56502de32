# C API (include/meshbits/meshbits.h, src/capi/, docs/c_api.md): meshbits::c, a static library
# with extern "C" functions over the use-case API, for C programs and FFIs (C#, Rust, Python) and
# for the WebAssembly build (which compiles the same non-CGAL sources with Emscripten).
#
# Licence fence (LICENSE, docs/api.md "Boolean engines and the licence fence"): mb_decode_fragments()
# lives in its own translation unit. With MESHBITS_C_WITH_CGAL (default: whenever CGAL is built)
# it is src/capi/capi_fragments_cgal.cpp, which links meshbits::boolean_cgal: libmeshbits_c is
# then GPL-3.0-or-later as distributed. Without it, src/capi/capi_fragments_none.cpp returns
# MB_STATUS_UNSUPPORTED and libmeshbits_c is MIT (it links meshbits::fracture, no CGAL).
if(NOT MESHBITS_WITH_FRACTURE)
  message(STATUS "meshbits: the C API needs the fracture module: meshbits::c not built")
  return()
endif()
option(MESHBITS_C_WITH_CGAL "meshbits::c: mb_decode_fragments() with CGAL (makes meshbits::c GPL-3.0-or-later)" ON)

set(_meshbits_c_fragments src/capi/capi_fragments_none.cpp)
if(MESHBITS_WITH_CGAL AND MESHBITS_C_WITH_CGAL)
  set(_meshbits_c_fragments src/capi/capi_fragments_cgal.cpp)
endif()
meshbits_add_library(c src/capi/capi.cpp src/capi/capi_fracture.cpp ${_meshbits_c_fragments})
target_compile_definitions(meshbits_c PRIVATE
  MESHBITS_PROJECT_VERSION_MAJOR=${PROJECT_VERSION_MAJOR}
  MESHBITS_PROJECT_VERSION_MINOR=${PROJECT_VERSION_MINOR}
  MESHBITS_PROJECT_VERSION_PATCH=${PROJECT_VERSION_PATCH})
target_link_libraries(meshbits_c PUBLIC meshbits_fracture PRIVATE meshbits_warnings)
if(MESHBITS_WITH_CGAL AND MESHBITS_C_WITH_CGAL)
  target_link_libraries(meshbits_c PUBLIC meshbits_boolean_cgal)
endif()
# A C program links a C++ static library: the C++ runtime comes with it (CMake picks the C++
# linker in this build tree; the installed package names it for consumers of other linkers).
set_target_properties(meshbits_c PROPERTIES LINKER_LANGUAGE CXX)

if(MESHBITS_BUILD_TESTS)
  enable_language(C)
  # tests/capi/capi_test.c is C99 (compiled as C, warnings as errors whatever MESHBITS_WERROR):
  # every function and error path of meshbits.h. Meshes with AO and fracture records, and the C++
  # decode_ao() values to compare with, come from a small C++ fixture (capi_fixture.cpp) that uses
  # the C++ API on data/meshes; the fixture's fracture encode uses the plane test engine, so the
  # test runs with and without CGAL (without: mb_decode_fragments() must be unsupported).
  find_package(Threads REQUIRED)  # the test checks that mb_last_error() is per thread
  add_executable(capi_test tests/capi/capi_test.c tests/capi/capi_fixture.cpp)
  set_source_files_properties(tests/capi/capi_test.c PROPERTIES LANGUAGE C
    COMPILE_OPTIONS "-std=c99;-Wall;-Wextra;-Werror;-pedantic")
  target_link_libraries(capi_test PRIVATE meshbits_c meshbits_fracture meshbits_warnings
                        Threads::Threads)
  target_include_directories(capi_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(capi_test PRIVATE MESHBITS_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    MB_TEST_EXPECT_FRAGMENTS=$<IF:$<AND:$<BOOL:${MESHBITS_WITH_CGAL}>,$<BOOL:${MESHBITS_C_WITH_CGAL}>>,1,0>)
  add_test(NAME capi_test COMMAND capi_test)
  set_tests_properties(capi_test PROPERTIES TIMEOUT 300)

  # The examples of docs/c_api.md, compiled as they are written there: every ```c block is
  # extracted at configure time into one C file that tests/capi/capi_doc_main.c runs.
  # (Semicolons and backslashes would be CMake list separators and escapes: swapped out first.)
  file(READ ${PROJECT_SOURCE_DIR}/docs/c_api.md _meshbits_c_doc)
  string(REPLACE "\\" "<MB-BACKSLASH>" _meshbits_c_doc "${_meshbits_c_doc}")
  string(REPLACE ";" "<MB-SEMICOLON>" _meshbits_c_doc "${_meshbits_c_doc}")
  string(REGEX MATCHALL "```c\n[^`]*```" _meshbits_c_blocks "${_meshbits_c_doc}")
  set(_meshbits_c_examples "/* Generated from docs/c_api.md by cmake/capi.cmake: do not edit. */\n")
  foreach(_block IN LISTS _meshbits_c_blocks)
    string(REGEX REPLACE "^```c\n" "" _block "${_block}")
    string(REGEX REPLACE "```$" "" _block "${_block}")
    string(APPEND _meshbits_c_examples "${_block}\n")
  endforeach()
  string(REPLACE "<MB-SEMICOLON>" ";" _meshbits_c_examples "${_meshbits_c_examples}")
  string(REPLACE "<MB-BACKSLASH>" "\\" _meshbits_c_examples "${_meshbits_c_examples}")
  file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/capi_doc_examples.c CONTENT "${_meshbits_c_examples}" @ONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/c_api.md)
  add_executable(capi_doc_test tests/capi/capi_doc_main.c ${PROJECT_BINARY_DIR}/capi_doc_examples.c
    tests/capi/capi_fixture.cpp)
  set_source_files_properties(tests/capi/capi_doc_main.c ${PROJECT_BINARY_DIR}/capi_doc_examples.c
    PROPERTIES LANGUAGE C COMPILE_OPTIONS "-std=c99;-Wall;-Wextra;-Werror;-pedantic")
  target_link_libraries(capi_doc_test PRIVATE meshbits_c meshbits_fracture meshbits_warnings)
  target_include_directories(capi_doc_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(capi_doc_test PRIVATE MESHBITS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  add_test(NAME capi_doc_test COMMAND capi_doc_test)
  set_tests_properties(capi_doc_test PROPERTIES TIMEOUT 300)
endif()
