# Three programs that use meshbits as a library, the way a game or a pipeline would
# (README.md, "Use as a library"). Build them against an installed meshbits:
#   cmake -S examples -B build/examples -DCMAKE_PREFIX_PATH=<prefix>
# or with meshbits' sources added to this project (add_subdirectory):
#   cmake -S examples -B build/examples -DMESHBITS_SOURCE_DIR=<meshbits checkout>
# scripts/test_package.sh does both and checks what each program prints.
cmake_minimum_required(VERSION 3.25)
project(meshbits_examples LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(MESHBITS_SOURCE_DIR "" CACHE PATH "meshbits checkout to add_subdirectory() instead of find_package()")
# fracture_mesh needs meshbits::io and meshbits::boolean_cgal; the other two only the header-only core.
option(EXAMPLES_FRACTURE "Build fracture_mesh (meshbits::io, meshbits::boolean_cgal: GPL-3.0-or-later)" ON)

if(MESHBITS_SOURCE_DIR)
  # Only the modules these programs use (each a normal variable the subproject's option() honours).
  set(MESHBITS_WITH_AO OFF)
  set(MESHBITS_WITH_RENDER OFF)
  if(NOT EXAMPLES_FRACTURE)
    set(MESHBITS_WITH_IO OFF)
    set(MESHBITS_WITH_FRACTURE OFF)
    set(MESHBITS_WITH_CGAL OFF)
  endif()
  # CGAL checks the build type at the end of the configure, in this directory's scope.
  set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
  add_subdirectory(${MESHBITS_SOURCE_DIR} meshbits EXCLUDE_FROM_ALL)
else()
  set(_components core)
  if(EXAMPLES_FRACTURE)
    list(APPEND _components io boolean_cgal)
  endif()
  find_package(meshbits 0.3 REQUIRED COMPONENTS ${_components})
endif()

# Runtime AO from an in-memory float array: decode_ao and encode_ao are inline (core only).
add_executable(decode_ao decode_ao.cpp)
target_link_libraries(decode_ao PRIVATE meshbits::core)

# Text and blob records embedded into positions and extracted again (core only).
add_executable(embed_extract embed_extract.cpp)
target_link_libraries(embed_extract PRIVATE meshbits::core)

if(EXAMPLES_FRACTURE)
  # A mesh file's fracture record (or a recipe encoded first) cut into fragments, written as GLB.
  add_executable(fracture_mesh fracture_mesh.cpp)
  target_link_libraries(fracture_mesh PRIVATE meshbits::io meshbits::boolean_cgal)
endif()

if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  foreach(_example decode_ao embed_extract fracture_mesh)
    if(TARGET ${_example})
      target_compile_options(${_example} PRIVATE -Wall -Wextra -Wshadow -Wconversion)
    endif()
  endforeach()
endif()
