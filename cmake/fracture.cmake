# fracture module: cutter solids, marching cubes, booleans (CGAL), fragments (TBB).
# CGAL (GPL, header-only) is compiled in exactly one translation unit: src/boolean_cgal.cpp.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL 5.5 REQUIRED)
find_package(TBB REQUIRED)

add_library(meshbits_fracture
  src/cutter_mesh.cpp
  src/marching_cubes.cpp
  src/solid_check.cpp
  src/fragments.cpp
  src/repair_solid.cpp
  src/boolean_cgal.cpp)  # the only file that includes CGAL
add_library(meshbits::fracture ALIAS meshbits_fracture)
target_link_libraries(meshbits_fracture PUBLIC meshbits_core PRIVATE meshbits_warnings CGAL::CGAL TBB::tbb)

# Recipes end to end: the fracture record's frame, record <-> container, recipe -> cutter solids
# -> fracture(). Links both modules; its public header is std-only.
add_library(meshbits_fracture_recipe src/fracture_recipe.cpp)
add_library(meshbits::fracture_recipe ALIAS meshbits_fracture_recipe)
target_link_libraries(meshbits_fracture_recipe
  PUBLIC meshbits_core meshbits_recipe meshbits_fracture
  PRIVATE meshbits_warnings TBB::tbb)

# Writes the small generated meshes committed in data/meshes/ (run from the source root).
add_executable(meshbits_generate_meshes tools/generate_meshes.cpp)
target_link_libraries(meshbits_generate_meshes PRIVATE meshbits_core meshbits_warnings)

if(MESHBITS_BUILD_TESTS)
  meshbits_add_test(fracture_test SOURCES tests/fracture_test.cpp LIBS meshbits_fracture)
  # Recipe -> record in the mesh -> recipe -> cutters -> fragments, in the library.
  meshbits_add_test(fracture_int_test SOURCES tests/fracture_int_test.cpp
    LIBS meshbits_fracture_recipe meshbits_io)
  # The same through the meshbits binary (encode-fracture, fracture), on data/ and ../shared.
  meshbits_add_cli_test(fracture_cli_test SOURCES tests/cli/fracture_cli_test.cpp
    LIBS meshbits_fracture_recipe meshbits_io)
endif()

if(MESHBITS_BUILD_BENCH)
  add_executable(bench_fracture bench/fracture_bench.cpp)
  target_include_directories(bench_fracture PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(bench_fracture PRIVATE MESHBITS_SHARED_DIR="${MESHBITS_SHARED_DIR}")
  target_compile_definitions(bench_fracture PRIVATE MESHBITS_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
  target_link_libraries(bench_fracture PRIVATE meshbits_fracture_recipe meshbits_warnings benchmark::benchmark)
endif()

# GCC 12 reports -Wmaybe-uninitialized false positives inside CGAL/STL templates instantiated in
# this TU under the sanitizer build; CGAL's headers are not ours to change.
set_source_files_properties(src/boolean_cgal.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
