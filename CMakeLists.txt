cmake_minimum_required(VERSION 3.25)
project(meshbits VERSION 0.3.0 DESCRIPTION "Data hidden in the low mantissa bits of mesh positions"
        HOMEPAGE_URL "https://github.com/meshbits/meshbits" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

# Modules (docs/api.md "Libraries"). The core is header-only and needs only the standard library;
# each other module needs its own dependencies and can be turned off. As a subproject
# (add_subdirectory) a module whose dependencies are missing is skipped with a message; in the
# top-level build they are required.
option(MESHBITS_WITH_IO "meshbits::io: exact glTF/GLB/OBJ files (tinygltf, nlohmann-json)" ON)
option(MESHBITS_WITH_AO "meshbits::ao: ambient occlusion baker (Embree 3, TBB)" ON)
option(MESHBITS_WITH_FRACTURE "meshbits::fracture: recipes, records, cutters, fragments (GLM, nlohmann-json, TBB)" ON)
option(MESHBITS_WITH_CGAL "meshbits::boolean_cgal: the CGAL boolean engine (GPL-3.0-or-later)" ON)
option(MESHBITS_BUILD_CLI "The meshbits command-line tool (needs io, ao, fracture, CGAL, CLI11)" ${PROJECT_IS_TOP_LEVEL})
option(MESHBITS_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(MESHBITS_BUILD_BENCH "Build the Google Benchmark programs in bench/" ${PROJECT_IS_TOP_LEVEL})
option(MESHBITS_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(MESHBITS_INSTALL "Generate the install rules (headers, libraries, CLI, CMake package)" ${PROJECT_IS_TOP_LEVEL})
option(MESHBITS_WERROR "Treat warnings as errors" OFF)
option(MESHBITS_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MESHBITS_CCACHE "Compile through ccache when it is installed" ${PROJECT_IS_TOP_LEVEL})
# The release build, the build without CGAL and the add_subdirectory consumer of
# scripts/test.sh compile the same files with the same flags: ccache compiles each once.
if(MESHBITS_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(MESHBITS_CCACHE_PROGRAM ccache)
  if(MESHBITS_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${MESHBITS_CCACHE_PROGRAM})
  endif()
endif()
# The CLI needs every module; decided before the module files, whose tests and benchmarks run the
# binary when it is built (a subproject whose module loses its dependencies: cmake/cli.cmake).
if(MESHBITS_BUILD_CLI AND NOT (MESHBITS_WITH_IO AND MESHBITS_WITH_AO AND MESHBITS_WITH_FRACTURE AND MESHBITS_WITH_CGAL))
  message(STATUS "meshbits: the CLI needs io, ao, fracture and CGAL: MESHBITS_BUILD_CLI turned off")
  set(MESHBITS_BUILD_CLI OFF)
endif()

# Warnings for our own targets (not for third-party headers, which come in as SYSTEM).
add_library(meshbits_warnings INTERFACE)
target_compile_options(meshbits_warnings INTERFACE
  $<BUILD_INTERFACE:-Wall -Wextra -Wshadow -Wconversion $<$<BOOL:${MESHBITS_WERROR}>:-Werror>>)

# GCC 12.2 drops float rounding of struct-of-double members under the SLP vectorizer
# (../shared/STYLE.md); tests/core/float_rounding_test.cpp guards against it as well.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fno-tree-slp-vectorize)
endif()

if(MESHBITS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(MESHBITS_SANITIZE=1)  # tests may scale down their heaviest cases
endif()

if(MESHBITS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Where the licensed shared test data lives (beside the project root); tests skip without it.
set(MESHBITS_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Shared test data (meshes/, gltf/)")

include(GNUInstallDirs)
include(cmake/dependencies.cmake)  # meshbits_find(): required at top level, optional as a subproject
include(cmake/core.cmake)      # header-only core: reservoir, bitstream, container, payload, AO record
include(cmake/io.cmake)        # exact glTF / OBJ I/O (tinygltf)
include(cmake/ao.cmake)        # ambient occlusion baker (Embree)
include(cmake/fracture.cmake)  # recipes, fracture record, cutters, fragments; CGAL engine apart
include(cmake/render.cmake)    # headless rendering, PNG, image/geometry comparison (Embree)
include(cmake/capi.cmake)      # the C API (meshbits.h) over the use-case API
include(cmake/cli.cmake)       # the meshbits command-line tool and its end-to-end tests
include(cmake/install.cmake)   # install rules, meshbitsConfig.cmake, meshbits-core.pc
