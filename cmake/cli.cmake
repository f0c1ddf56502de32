# The meshbits command-line tool (tools/meshbits: one file per command, main.cpp dispatches),
# its end-to-end tests (tests/cli). It needs every module, including the CGAL engine (so the
# binary is GPL-3.0-or-later: README, "Licence").
if(MESHBITS_BUILD_CLI AND NOT (MESHBITS_WITH_IO AND MESHBITS_WITH_AO AND MESHBITS_WITH_FRACTURE AND MESHBITS_WITH_CGAL
                               AND MESHBITS_WITH_RENDER))
  message(STATUS "meshbits: the CLI needs io, ao, fracture, CGAL and render: MESHBITS_BUILD_CLI turned off")
  set(MESHBITS_BUILD_CLI OFF)
endif()
if(NOT MESHBITS_BUILD_CLI)
  return()
endif()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(meshbits
  tools/meshbits/main.cpp
  tools/meshbits/cli.cpp
  tools/meshbits/cmd_info.cpp
  tools/meshbits/cmd_embed.cpp
  tools/meshbits/cmd_extract.cpp
  tools/meshbits/cmd_fracture.cpp
  tools/meshbits/cmd_ao.cpp
  tools/meshbits/cmd_decode.cpp
  tools/meshbits/cmd_render.cpp)
target_link_libraries(meshbits PRIVATE meshbits_io meshbits_ao meshbits_fracture meshbits_boolean_cgal
  meshbits_render
  CLI11::CLI11 nlohmann_json::nlohmann_json meshbits_warnings)
target_compile_definitions(meshbits PRIVATE MESHBITS_VERSION="${PROJECT_VERSION}")
# Six of these files compile as one TU, which instantiates CLI11's and nlohmann-json's templates
# once: 86 -> 24 CPU-s at -O3, 233 -> 72 CPU-s for eight of them in the ASan+UBSan build (-O1).
# cmd_ao.cpp, cmd_fracture.cpp and cmd_render.cpp compile apart (the first two both define
# ms_since()). The files of the group must not clash in their anonymous namespaces.
set_target_properties(meshbits PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(tools/meshbits/main.cpp tools/meshbits/cli.cpp tools/meshbits/cmd_info.cpp
  tools/meshbits/cmd_embed.cpp tools/meshbits/cmd_extract.cpp tools/meshbits/cmd_decode.cpp
  TARGET_DIRECTORY meshbits PROPERTIES UNITY_GROUP cli)

if(MESHBITS_BUILD_TESTS)
  meshbits_add_cli_test(cli_test SOURCES tests/cli/cli_test.cpp LIBS meshbits_io)
  meshbits_add_cli_test(safety_cli_test SOURCES tests/cli/safety_cli_test.cpp LIBS meshbits_io)
  # --redundancy end to end: gltf-transform simplify on the shared samples (tests/validator's npm).
  meshbits_add_cli_test(redundancy_cli_test SOURCES tests/cli/redundancy_cli_test.cpp)
  # render / compare end to end: --texture on a generated textured glTF and OBJ, the compare gate.
  meshbits_add_cli_test(render_cli_test SOURCES tests/render/render_cli_test.cpp LIBS meshbits_render)
endif()
