# The meshbits command-line tool (tools/meshbits: one file per command, main.cpp dispatches),
# its end-to-end tests (tests/cli) and the end-to-end embed benchmark.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(meshbits
  tools/meshbits/main.cpp
  tools/meshbits/cli.cpp
  tools/meshbits/cmd_info.cpp
  tools/meshbits/cmd_embed.cpp
  tools/meshbits/cmd_extract.cpp
  tools/meshbits/cmd_fracture.cpp)
target_link_libraries(meshbits PRIVATE meshbits_io CLI11::CLI11 nlohmann_json::nlohmann_json meshbits_warnings)
target_link_libraries(meshbits PRIVATE meshbits_fracture_recipe)  # encode-fracture, fracture (cmd_fracture.cpp)
target_sources(meshbits PRIVATE tools/meshbits/cmd_ao.cpp tools/meshbits/cmd_decode.cpp)  # encode-ao, decode
target_link_libraries(meshbits PRIVATE meshbits_ao)  # encode-ao, decode (cmd_ao.cpp, cmd_decode.cpp)
target_compile_definitions(meshbits PRIVATE MESHBITS_VERSION="${PROJECT_VERSION}")

if(MESHBITS_BUILD_TESTS)
  meshbits_add_cli_test(cli_test SOURCES tests/cli/cli_test.cpp LIBS meshbits_io)
  meshbits_add_cli_test(safety_cli_test SOURCES tests/cli/safety_cli_test.cpp LIBS meshbits_io)
endif()

if(MESHBITS_BUILD_BENCH)
  add_executable(bench_embed bench/embed_bench.cpp)
  target_link_libraries(bench_embed PRIVATE meshbits_io meshbits_warnings benchmark::benchmark)
endif()
