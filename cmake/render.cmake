# render module: headless primary-ray rendering (Embree 3 + TBB), PNG via stb, image and geometry
# comparison (include/meshbits/render/render.hpp, docs/render.md). The public header is
# standard-library only; Embree, TBB and stb stay PRIVATE.
option(MESHBITS_WITH_RENDER "meshbits::render: headless rendering and image comparison (Embree 3, TBB, stb)" ON)
meshbits_find(MESHBITS_WITH_RENDER embree 3)
meshbits_find(MESHBITS_WITH_RENDER TBB)
if(MESHBITS_WITH_RENDER AND NOT EXISTS /usr/include/stb/stb_image_write.h)
  if(PROJECT_IS_TOP_LEVEL)
    message(FATAL_ERROR "meshbits: render needs stb (Debian libstb-dev: /usr/include/stb)")
  endif()
  message(STATUS "meshbits: stb not found: MESHBITS_WITH_RENDER turned off")
  set(MESHBITS_WITH_RENDER OFF)
endif()
if(NOT MESHBITS_WITH_RENDER)
  return()
endif()

meshbits_add_library(render src/render/camera.cpp src/render/image.cpp src/render/render_embree.cpp
  src/render/textured_scene.cpp)
target_link_libraries(meshbits_render PUBLIC meshbits_core PRIVATE embree TBB::tbb meshbits_warnings)
# stb's headers are third-party: SYSTEM (no warnings from them).
target_include_directories(meshbits_render SYSTEM PRIVATE /usr/include/stb)
# The packet shading's loops over 16 lanes vectorise only when sqrt needs no errno branch and the
# selects may be if-converted (no FP traps are enabled anyway). Neither option changes a value: no
# reassociation, reciprocal or contraction (render_test and docs/render.md: the same bytes).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/render/render_embree.cpp PROPERTIES
                              COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
endif()

if(MESHBITS_BUILD_TESTS)
  # Determinism, the analytic silhouette, compare; the encode promise needs the AO module's
  # generators only through tests/testing (header-only).
  meshbits_add_test(render_test SOURCES tests/render/render_test.cpp LIBS meshbits_render)
endif()

if(MESHBITS_BUILD_BENCH)
  add_executable(bench_render bench/render_bench.cpp)
  target_link_libraries(bench_render PRIVATE meshbits_render meshbits_warnings embree TBB::tbb
                        benchmark::benchmark)
  target_include_directories(bench_render PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
